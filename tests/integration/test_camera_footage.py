"""The folder replay camera over real footage, paced on the fake clock."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest

from lookout.camera.base import CameraFrame
from lookout.camera.replay import FolderCamera
from lookout.runtime.clock import FakeClock


@pytest.mark.data
async def test_folder_camera_replays_a_real_sequence(tracking_root: Path) -> None:
    folder = tracking_root / "otb" / "Crossing" / "img"
    clock = FakeClock()
    camera = FolderCamera(folder, clock, fps=25.0)
    frames: list[CameraFrame] = []

    async def read() -> None:
        async for frame in camera.frames():
            frames.append(frame)
            if len(frames) == 5:
                return

    reader = asyncio.ensure_future(read())
    await clock.advance(1.0, step=0.02)
    await reader
    assert [f.t for f in frames] == pytest.approx([0.0, 0.04, 0.08, 0.12, 0.16])
    height, width, channels = frames[0].image.shape
    assert channels == 3
    assert width > height > 0
    assert len(camera.files) == len(list(folder.glob("*.jpg")))
