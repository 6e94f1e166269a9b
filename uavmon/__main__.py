"""`python -m uavmon` is the `uavmon` command."""

from uavmon.cli.main import main

raise SystemExit(main())
