"""Run the editor app on a host and port until cancelled."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable

from aiohttp import web

from lookout.errors import ConfigError
from lookout.web.app import GuiConfig, create_app
from lookout.web.guard import AccessPolicy

log = logging.getLogger(__name__)


async def serve(
    config: GuiConfig,
    host: str,
    port: int,
    on_ready: Callable[[str], None] | None = None,
    policy: AccessPolicy | None = None,
) -> None:
    """Serve the editor at http://host:port/ until the task is cancelled; `on_ready(url)` once listening.

    `policy` defaults to AccessPolicy.for_address(host); the url given to `on_ready` carries its token
    when the token is required.
    """
    policy = policy or AccessPolicy.for_address(host)
    runner = web.AppRunner(create_app(config, policy), access_log=None)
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
            on_ready(policy.url(url))
        await asyncio.Event().wait()
    finally:
        await runner.cleanup()
