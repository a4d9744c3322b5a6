"""The star camera's zoom as LookOut drives it: a small async interface, a fake and a logging implementation.

No real camera protocol is implemented: the paper's rig had three sensor-zoom levels (1.0x, 1.5x, 2.0x)
behind its own camera interface; a real implementation provides `set_level` for its camera.
"""

from __future__ import annotations

import asyncio
import logging
from typing import Protocol

log = logging.getLogger(__name__)


class ZoomControl(Protocol):
    """Sets the star camera's zoom level."""

    @property
    def level(self) -> float:
        """The level last set (1.0 before any)."""
        ...

    async def set_level(self, level: float) -> None:
        """Zoom to `level` (one of the attainable levels)."""
        ...


class FakeZoom:
    """Records every level set, for tests."""

    def __init__(self) -> None:
        self.levels: list[float] = []

    @property
    def level(self) -> float:
        """The level last set."""
        return self.levels[-1] if self.levels else 1.0

    async def set_level(self, level: float) -> None:
        """Record `level`."""
        self.levels.append(level)


class LoggingZoom:
    """Logs each level change: the default when no zoom camera is connected."""

    def __init__(self) -> None:
        self._level = 1.0

    @property
    def level(self) -> float:
        """The level last set."""
        return self._level

    async def set_level(self, level: float) -> None:
        """Log the change to `level`."""
        if level != self._level:
            log.info("star camera zoom %.1fx -> %.1fx", self._level, level)
        self._level = level


class ZoomFollower:
    """Zooms to the newest level wanted, in a task of its own, so a slow lens never delays control."""

    def __init__(self, zoom: ZoomControl) -> None:
        self.zoom = zoom
        self._wanted: asyncio.Queue[float] = asyncio.Queue()

    def want(self, level: float) -> None:
        """Ask for `level` unless it is the level already set."""
        if level != self.zoom.level:
            self._wanted.put_nowait(level)

    async def run(self) -> None:
        """The zoom task: set the newest level wanted, skipping those superseded while the lens moved."""
        while True:
            level = await self._wanted.get()
            while not self._wanted.empty():  # only the newest level matters
                level = self._wanted.get_nowait()
            if level != self.zoom.level:
                await self.zoom.set_level(level)
