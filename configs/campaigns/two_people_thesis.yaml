# Thesis VI-B.2, the thesis' own case over more seeds: walkers who notice the vehicle (keep_away_m 1.0, as the
# thesis' people, who saw it), the thesis' planner and the default one, both plants.
# configs/campaigns/two_people.yaml flies every walker/planner combination on one seed. The moving goal moves
# on the onboard clock (since session 8), so a seed repeats in lock-step. Results per session: README "Against the thesis' numbers".
name: two_people_thesis
study: VI-B.2
description: "Two people, the thesis' case (walkers who notice the vehicle), the thesis' planner and ours, 4 seeds."
scenario: two_people
seeds: 4
axes:
  - name: walkers
    values: [aware]
    sets: [{obstacles.0.keep_away_m: 1.0, obstacles.1.keep_away_m: 1.0}]
  - name: planner                 # thesis: the refuge and the scout off (on by default since sessions 13, 26)
    values: [thesis, default]
    sets: [{planner.refuge.enabled: false, planner.scout.enabled: false}, {}]
variants: [nominal, mismatch]
