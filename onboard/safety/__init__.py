"""Flight state machine and failsafes of the onboard process (thesis Figure 12-3 and beyond)."""
