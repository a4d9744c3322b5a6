"""Benchmarks: each module with a `register(subparsers)` adds one `lookout bench NAME` command."""

from __future__ import annotations

import sys

from rich.console import Console


def table_console() -> Console:
    """A console for result tables: as wide as needed when stdout is a file or pipe, never truncated."""
    return Console() if sys.stdout.isatty() else Console(width=240)
