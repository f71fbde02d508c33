# Thesis VI-B.2 (Fig. 15): two people walking at random for 150 s around an elliptical moving goal.
name: two_people
study: VI-B.2
description: "Two people walking at random for 150 s: closest approach and loop time."
scenario: two_people
seeds: 1
# walkers: "oblivious" never notice the vehicle (ours, the hardest case); "aware" turn away from it and slow down
# nearer than 1 m from their centre (sim_bridge.world keep_away_m), as the thesis' people, who saw it, would
axes:
  - name: walkers
    values: [oblivious, aware]
    sets: [{}, {obstacles.0.keep_away_m: 1.0, obstacles.1.keep_away_m: 1.0}]
# planner: "thesis" = the defaults; "people" = configs/planner/people.yaml (beta_o 0.35 m round people, the
# refuge). Separation is always measured from the thesis' S_o (beta_o = 0.2 m).
  - name: planner
    values: [thesis, people]
    sets: [{planner.refuge.enabled: false, planner.scout.enabled: false}, {planner.obstacles.person_buffer_m: 0.35}]
variants: [nominal, mismatch]
