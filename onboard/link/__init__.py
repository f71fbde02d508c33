"""The onboard side's link to the autopilot: URIs, MAVLink session, setpoint mapping."""
