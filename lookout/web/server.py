"""Run the editor app on a host and port until cancelled."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable

from aiohttp import web

from lookout.errors import ConfigError
from lookout.web.app import GuiConfig, create_app

log = logging.getLogger(__name__)


async def serve(
    config: GuiConfig, host: str, port: int, on_ready: Callable[[str], None] | None = None
) -> None:
    """Serve the editor at http://host:port/ until the task is cancelled; `on_ready(url)` once listening."""
    runner = web.AppRunner(create_app(config), access_log=None)
    await runner.setup()
    try:
        site = web.TCPSite(runner, host, port)
        try:
            await site.start()
        except OSError as exc:
            raise ConfigError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from exc
        bound = runner.addresses[0]
        url = f"http://{host if ':' not in host else f'[{host}]'}:{bound[1]}/"
        log.info("script editor at %s", url)
        if on_ready is not None:
            on_ready(url)
        await asyncio.Event().wait()
    finally:
        await runner.cleanup()
