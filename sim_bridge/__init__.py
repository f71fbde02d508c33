"""A SITL-style simulated MAVP vehicle: physics, people, emulated mocap and an ArduCopter-like MAVLink face."""
