"""Command-line entry points: `uavmon` (subcommands) and `uavmon-fly`."""
