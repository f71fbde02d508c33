"""``mavp sim``: fly a scenario with the whole stack (bridge, onboard, ground) as separate processes."""
