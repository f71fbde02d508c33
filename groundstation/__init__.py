"""The ground station: mocap sources, goals and commands, live views, flight-log review."""
