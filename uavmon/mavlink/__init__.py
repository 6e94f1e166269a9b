"""The ground-station side of MAVLink: connect, detect the autopilot, missions, commands."""
