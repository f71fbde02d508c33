# Planner changes for rooms shared with people (README "Beyond the thesis"): a wider collision buffer round
# people, and the refuge (the default's too since session 13; kept here so this file means the same in any
# tree). Everything else as configs/planner/default.yaml (the schema's defaults).
# Fly it: `mavp soak --planner configs/planner/people.yaml ...`, or put these keys in a scenario's planner:.
obstacles: {person_buffer_m: 0.35}
refuge: {enabled: true}
