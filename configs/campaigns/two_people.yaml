# Thesis VI-B.2 (Fig. 15): two people walking at random for 150 s around an elliptical moving goal.
name: two_people
study: VI-B.2
description: "Two people walking at random for 150 s: closest approach and loop time."
scenario: two_people
seeds: 1
variants: [nominal, mismatch]
