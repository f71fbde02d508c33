# Thesis VI-B.1 (Fig. 14): one person crossing the path perpendicularly and diagonally, both plants.
name: crossing
study: VI-B.1
description: "A person crossing the path: closest approach to the person's collision ellipsoid."
scenario: crossing_perpendicular
seeds: 4
axes:
  - {name: task, path: scenario, values: [crossing_perpendicular, crossing_diagonal]}
variants: [nominal, mismatch]
