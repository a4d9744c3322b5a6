"""Run the command line as `python -m lookout`."""

from lookout.cli import main

raise SystemExit(main())
