"""`python -m sitl_mock` runs the mock vehicle alone."""

from sitl_mock.cli import main

raise SystemExit(main())
