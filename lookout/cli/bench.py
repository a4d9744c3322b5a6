"""`lookout bench ...`: every module under lookout.bench with `register(subparsers)` adds one."""

from __future__ import annotations

import importlib
import pkgutil
from typing import Any

import lookout.bench


def register(subparsers: Any) -> None:
    """Add the `bench` command group and every benchmark found in lookout.bench."""
    parser = subparsers.add_parser("bench", help="run a benchmark and print its figures")
    sub = parser.add_subparsers(dest="bench_command", metavar="BENCHMARK", required=True)
    for info in sorted(pkgutil.iter_modules(lookout.bench.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"lookout.bench.{info.name}")
        register_bench = getattr(module, "register", None)
        if register_bench is not None:
            register_bench(sub)
