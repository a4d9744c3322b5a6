"""`lookout script check FILE...` and `lookout script schema`: validate scripts, print the schema."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from lookout.errors import ScriptError
from lookout.script.loader import load_script
from lookout.script.schema import script_json_schema

EXIT_INVALID = 2


def _check(args: argparse.Namespace) -> int:
    status = 0
    for name in args.files:
        try:
            load_script(Path(name), name=name)
        except ScriptError as exc:
            status = EXIT_INVALID
            for path, message in exc.issues:
                print(f"{name}: {path}: {message}", flush=True)
        else:
            print(f"{name}: ok", flush=True)
    return status


def _schema(args: argparse.Namespace) -> int:
    print(json.dumps(script_json_schema(), indent=args.indent))
    return 0


def register(subparsers: Any) -> None:
    """Add the `script` command group."""
    parser = subparsers.add_parser(
        "script",
        help="validate script files, print the script JSON Schema",
        description="Work with LookOut script files (version 1).",
    )
    sub = parser.add_subparsers(dest="script_command", metavar="SUBCOMMAND", required=True)
    check = sub.add_parser(
        "check",
        help="validate script files",
        description="Validate each script file. Prints 'FILE: ok' for a valid file, otherwise one line "
        "per problem as 'FILE: json.path: message'. Exit status 0 when all are valid, 2 otherwise.",
    )
    check.add_argument("files", nargs="+", metavar="FILE", help="script JSON file")
    check.set_defaults(func=_check)
    schema = sub.add_parser(
        "schema",
        help="print the script JSON Schema",
        description="Print the JSON Schema (draft 2020-12) of the version-1 script file.",
    )
    schema.add_argument("--indent", type=int, default=2, help="JSON indentation (default 2)")
    schema.set_defaults(func=_schema)
