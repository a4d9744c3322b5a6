"""`lookout config show`: print the effective settings and where they come from."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from lookout.settings import default_config_file, load_settings


def settings_from_args(args: argparse.Namespace, **overrides: Any) -> Any:
    """The Settings a command should use, honouring the global --config flag."""
    config = getattr(args, "config", None)
    return load_settings(Path(config) if config else None, **overrides)


def _show(args: argparse.Namespace) -> int:
    settings = settings_from_args(args)
    source = args.config or default_config_file()
    print(f"# settings file: {source}{'' if Path(source).exists() else ' (absent)'}")
    print(json.dumps(settings.model_dump(mode="json"), indent=2))
    return 0


def register(subparsers: Any) -> None:
    """Add the `config` command group."""
    parser = subparsers.add_parser("config", help="show the effective settings")
    sub = parser.add_subparsers(dest="config_command", metavar="SUBCOMMAND", required=True)
    show = sub.add_parser("show", help="print the effective settings as JSON")
    show.set_defaults(func=_show)
