# Thesis VI-A (Fig. 13): the high bar and the window, three passes each way, both plants.
name: agile
study: VI-A
description: "Agile passes over a high bar and through a window: pass success and clearance."
scenario: agile_bar
seeds: 4
axes:
  - {name: task, path: scenario, values: [agile_bar, agile_window]}
variants: [nominal, mismatch]
