"""`lookout gui`: the browser script editor (Blockly), validating live and exporting script JSON."""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path
from typing import Any


def _gui(args: argparse.Namespace) -> int:
    # aiohttp is imported here, not at start-up, so other commands do not pay for it.
    from lookout.web.app import DEFAULT_BLOCKLY_DIR, DEFAULT_EXAMPLES_DIR, GuiConfig, read_initial_script
    from lookout.web.guard import AccessPolicy
    from lookout.web.server import serve

    script = Path(args.script) if args.script else None
    config = GuiConfig(
        blockly_dir=Path(args.blockly) if args.blockly else DEFAULT_BLOCKLY_DIR,
        examples_dir=Path(args.examples) if args.examples else DEFAULT_EXAMPLES_DIR,
        initial=read_initial_script(script) if script else None,
        initial_name=script.name if script else None,
    )

    policy = AccessPolicy.for_address(args.host, names=args.allow_host)
    warning = policy.warning()
    if warning:
        print(f"lookout: warning: {warning}", file=sys.stderr, flush=True)

    def ready(url: str) -> None:
        print(f"LookOut script editor: {url}  (Ctrl-C to stop)", flush=True)

    asyncio.run(serve(config, args.host, args.port, on_ready=ready, policy=policy))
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
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1); any other address requires the printed token",
    )
    parser.add_argument(
        "--allow-host",
        action="append",
        default=[],
        metavar="NAME",
        help="also answer requests whose Host is NAME (besides localhost and the --host address)",
    )
    parser.add_argument("--port", type=int, default=8765, help="port (default 8765; 0 picks a free one)")
    parser.add_argument("--script", metavar="FILE", help="script JSON file to open in the editor")
    parser.add_argument("--examples", metavar="DIR", help="folder of example scripts (default examples/)")
    parser.add_argument(
        "--blockly", metavar="DIR", help="Blockly npm package (default lookout/web/node_modules/blockly)"
    )
    parser.set_defaults(func=_gui)
