"""Benchmarks: each module with a `register(subparsers)` adds one `lookout bench NAME` command."""
