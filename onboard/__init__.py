"""The companion-computer side of the MAVP stack: model, estimation, planning, control loop."""
