"""`lookout gui`: the browser script editor (Blockly), validating live and exporting script JSON."""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path
from typing import Any

from lookout.web.app import DEFAULT_BLOCKLY_DIR, DEFAULT_EXAMPLES_DIR, GuiConfig, read_initial_script
from lookout.web.server import serve


def _gui(args: argparse.Namespace) -> int:
    initial = read_initial_script(Path(args.script)) if args.script else None
    config = GuiConfig(
        blockly_dir=Path(args.blockly),
        examples_dir=Path(args.examples),
        initial=initial,
        initial_name=Path(args.script).name if args.script else None,
    )

    def ready(url: str) -> None:
        print(f"LookOut script editor: {url}  (Ctrl-C to stop)", flush=True)

    asyncio.run(serve(config, args.host, args.port, on_ready=ready))
    return 0


def register(subparsers: Any) -> None:
    """Add the `gui` command."""
    parser = subparsers.add_parser(
        "gui",
        help="open the script editor in a browser",
        description="Serve the Blockly script editor: build scripts from blocks, place points, "
        "leniency ellipses, paths and landing zones on the star camera's frame, validate live and "
        "export the script JSON.",
    )
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=8765, help="port (default 8765; 0 picks a free one)")
    parser.add_argument("--script", metavar="FILE", help="script JSON file to open in the editor")
    parser.add_argument(
        "--examples", default=str(DEFAULT_EXAMPLES_DIR), metavar="DIR", help="folder of example scripts"
    )
    parser.add_argument(
        "--blockly", default=str(DEFAULT_BLOCKLY_DIR), metavar="DIR", help="Blockly npm package folder"
    )
    parser.set_defaults(func=_gui)
