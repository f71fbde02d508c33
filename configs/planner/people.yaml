# Planner changes for rooms shared with people (README "Beyond the thesis"): a wider collision buffer round
# people, the refuge (the default's too since session 13; kept here so this file means the same in any tree),
# and the scout off (the default's is on since session 26). Everything else as configs/planner/default.yaml.
# The scout off: the 30-minute soak among four people who notice the vehicle (seed 2, SAFETY.md, Soak; session 31,
# the same seed flown both ways) had 1 contact incident and 2 breach episodes with it, none without; and with it
# 42 % of the control periods overran their 50 ms (0 % without), so among people it does not keep real time here.
# Fly it: `mavp soak --planner configs/planner/people.yaml ...`, or put these keys in a scenario's planner:.
obstacles: {person_buffer_m: 0.35}
refuge: {enabled: true}
scout: {enabled: false}
