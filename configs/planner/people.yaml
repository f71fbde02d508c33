# Planner changes for rooms shared with people (README "Beyond the thesis"): a wider collision buffer round
# people, the refuge (the default's too since session 13; kept here so this file means the same in any tree) with
# the people's potential field scaled down only near a side wall, and the scout off (the default's is on since
# session 26). Everything else as configs/planner/default.yaml.
# The scout off: in the 30-minute soak among four people who notice the vehicle (SAFETY.md, Soak; session 31, seed 2
# flown both ways) 42 % of the control periods overran their 50 ms with it (0 % without), so among people it does
# not keep real time here. Contacts: with it 1 incident (seed 2), without it none (seed 2) and 1 (seed 0).
# The field scaled only within 0.6 m of a side wall (session 32; the default scales it wherever a refuge is flown):
# seed 0's contact was flown on a refuge in the middle of the room with the field at a tenth; replayed with the
# field at full weight there it keeps 0.56-0.61 m from S_o (tests/eval/test_people_refuge.py), and flown again for
# 30 minutes, seeds 0-3 touch nobody (the least clearance 0.26 m); one breach episode (seed 3, the payload 1.9 cm
# past a wall for 0.24 s), the price of the field's full weight in the open.
# Fly it: `mavp soak --planner configs/planner/people.yaml ...`, or put these keys in a scenario's planner:.
obstacles: {person_buffer_m: 0.35}
refuge: {enabled: true, field_scale_wall_m: 0.6}
scout: {enabled: false}
