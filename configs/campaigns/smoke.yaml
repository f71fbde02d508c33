# CI: a two-run mini campaign (the simple task, shortened), to prove mavp eval end to end.
name: smoke
study: smoke
description: "Two short runs of the simple task (CI)."
scenario: simple_task
seeds: 1
overrides: {duration_s: 6, initial_swing_max_deg: 10}
variants: [nominal, mismatch]
