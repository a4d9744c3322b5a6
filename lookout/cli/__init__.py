"""The `lookout` command line: each module in this package adds one command group."""

from __future__ import annotations

import argparse
import ast
import contextlib
import importlib
import logging
import pkgutil
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from lookout import __version__
from lookout.errors import LookOutError

Handler = Callable[[argparse.Namespace], int]

EXIT_USAGE = 2
EXIT_FAILURE = 1


def command_help(name: str) -> str:
    """The `help=` of module `name`'s add_parser(name, ...) call, read from its source without importing it
    (so `lookout --help` loads no command's dependencies); its docstring's first line otherwise."""
    source = Path(__path__[0]) / f"{name}.py"
    tree = ast.parse(source.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "add_parser"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and node.args[0].value == name
        ):
            for keyword in node.keywords:
                if keyword.arg == "help" and isinstance(keyword.value, ast.Constant):
                    return str(keyword.value.value)
    return (ast.get_docstring(tree) or "").split("\n")[0]


def command_modules() -> list[str]:
    """The modules under lookout.cli; each adds the command of its own name."""
    return sorted(info.name for info in pkgutil.iter_modules(__path__))


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; every module under lookout.cli with a `register(subparsers)` adds its command. With
    `only`, just that module is imported and the others get a placeholder with their help text."""
    parser = argparse.ArgumentParser(
        prog="lookout",
        description="LookOut: scripted, tracker-driven control of a handheld camera gimbal.",
    )
    parser.add_argument("--version", action="version", version=f"lookout {__version__}")
    parser.add_argument("--config", type=str, default=None, help="settings TOML file")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in command_modules():
        if only is not None and name != only:
            subparsers.add_parser(name, help=command_help(name))
            continue
        module = importlib.import_module(f"{__name__}.{name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
    _verbose_anywhere(subparsers)
    return parser


def _verbose_anywhere(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """-v after a command (or subcommand) too; a command with its own -v keeps it."""
    for sub in subparsers.choices.values():
        with contextlib.suppress(argparse.ArgumentError):
            sub.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                             help="log debug messages")  # fmt: skip
        for action in sub._actions:
            if isinstance(action, argparse._SubParsersAction):
                _verbose_anywhere(action)


def _command_in(argv: Sequence[str]) -> str | None:
    """The command named in `argv` (the first word that is not an option or --config's value)."""
    words = iter(argv)
    for word in words:
        if word == "--config":
            next(words, None)
        elif not word.startswith("-"):
            return word if word in command_modules() else None
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit status."""
    words = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(only=_command_in(words) or "")
    args = parser.parse_args(words)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    handler: Handler | None = getattr(args, "func", None)
    if handler is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        return handler(args)
    except LookOutError as exc:
        print(f"lookout: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("lookout: interrupted", file=sys.stderr)
        return 130
