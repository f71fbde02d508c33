# The seeds of many_movers (V-A2) whose runs had a contact or a workspace exit in session 20, 6 and 8 movers, both
# plants: a 32-run campaign (about 19 min at 2 jobs) for trying a change against the misses before flying all 128
# runs. Session 25 on bf1a18a: exactly session 20's misses (docs/evaluation.md), the other seeds clean.
name: many_movers_misses
study: V-A2
description: "many_movers' seeds with a miss in session 20 (6 and 8 movers): a quick check of a change."
scenario: many_movers
seeds: [2, 4, 5, 6, 7, 8, 10, 13]
axes:
  - {name: n_o, path: random_obstacles.count, values: [6, 8]}
variants: [nominal, mismatch]
