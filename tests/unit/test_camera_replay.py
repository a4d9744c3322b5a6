"""Guide cameras: pacing on the fake clock, folder and video replay, OpenCV open and loss errors."""

from __future__ import annotations

import asyncio
from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.camera.base import CameraFrame, GuideCamera
from lookout.camera.opencv import OpenCVCamera
from lookout.camera.replay import FakeCamera, FolderCamera, VideoFileCamera, open_camera
from lookout.errors import CameraError, DataError
from lookout.runtime.clock import FakeClock
from lookout.runtime.events import OperatorEvent
from lookout.runtime.supervisor import Supervisor


def image(value: int) -> np.ndarray:
    return np.full((48, 64, 3), value, np.uint8)


async def collect(
    camera: GuideCamera, clock: FakeClock, seconds: float, limit: int = 100
) -> list[CameraFrame]:
    """Frames delivered while the fake clock runs for `seconds`."""
    got: list[CameraFrame] = []

    async def read() -> None:
        async for frame in camera.frames():
            got.append(frame)
            if len(got) >= limit:
                return

    reader = asyncio.ensure_future(read())
    await clock.advance(seconds, step=0.01)
    if not reader.done():
        reader.cancel()
    await asyncio.gather(reader, return_exceptions=True)
    error = None if reader.cancelled() else reader.exception()
    if error is not None:
        raise error
    return got


def write_video(path: Path, frames: int, fps: float = 10.0) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (64, 48))
    for i in range(frames):
        writer.write(image(40 * i))
    writer.release()
    return path


async def test_fake_camera_paces_frames_on_the_clock_then_raises() -> None:
    clock = FakeClock(start=10.0)
    camera = FakeCamera([image(i) for i in range(3)], clock, fps=5.0, error=CameraError("camera lost: test"))
    with pytest.raises(CameraError, match="camera lost"):
        await collect(camera, clock, 1.0)
    clock = FakeClock(start=10.0)
    frames = await collect(FakeCamera([image(i) for i in range(3)], clock, fps=5.0), clock, 0.3)
    assert [f.t for f in frames] == pytest.approx([10.0, 10.2])


async def test_folder_camera_replays_images_in_name_order(tmp_path: Path) -> None:
    for i in (2, 0, 1):
        cv2.imwrite(str(tmp_path / f"{i:04d}.png"), image(50 * i))
    (tmp_path / "notes.txt").write_text("not an image")
    clock = FakeClock()
    frames = await collect(FolderCamera(tmp_path, clock, fps=10.0), clock, 1.0)
    assert [int(f.image[0, 0, 0]) for f in frames] == [0, 50, 100]
    assert [f.t for f in frames] == pytest.approx([0.0, 0.1, 0.2])
    assert frames[0].image.shape == (48, 64, 3)


async def test_a_looping_folder_camera_starts_over(tmp_path: Path) -> None:
    for i in range(2):
        cv2.imwrite(str(tmp_path / f"{i:04d}.png"), image(50 * i))
    clock = FakeClock()
    frames = await collect(FolderCamera(tmp_path, clock, fps=10.0, loop=True), clock, 0.55)
    assert [int(f.image[0, 0, 0]) for f in frames] == [0, 50, 0, 50, 0, 50]


async def test_folder_camera_errors_name_the_folder_or_file(tmp_path: Path) -> None:
    with pytest.raises(CameraError, match="not a folder"):
        FolderCamera(tmp_path / "missing")
    with pytest.raises(CameraError, match="holds no"):
        FolderCamera(tmp_path)
    (tmp_path / "0001.jpg").write_bytes(b"garbage")
    clock = FakeClock()
    with pytest.raises(DataError, match=r"0001\.jpg: not a readable image"):
        await collect(FolderCamera(tmp_path, clock), clock, 0.1)


async def test_video_file_camera_uses_the_file_rate_and_loops(tmp_path: Path) -> None:
    video = write_video(tmp_path / "clip.avi", 5, fps=10.0)
    clock = FakeClock()
    camera = VideoFileCamera(video, clock)
    assert camera.fps == pytest.approx(10.0)
    frames = await collect(camera, clock, 2.0)
    assert len(frames) == 5
    assert frames[-1].t == pytest.approx(0.4)
    clock = FakeClock()
    looped = await collect(VideoFileCamera(video, clock, fps=20.0, loop=True), clock, 5.0, limit=12)
    assert len(looped) == 12
    with pytest.raises(CameraError, match="no such file"):
        VideoFileCamera(tmp_path / "none.avi")


async def test_opencv_camera_names_the_device_it_cannot_open() -> None:
    with pytest.raises(CameraError, match="cannot open camera 97"):
        await OpenCVCamera(97).frames().__anext__()


async def test_opencv_camera_reports_a_lost_stream(tmp_path: Path) -> None:
    video = write_video(tmp_path / "short.avi", 4)
    camera = OpenCVCamera(str(video))
    shapes: list[tuple[int, ...]] = []

    async def read() -> None:
        async for frame in camera.frames():
            shapes.append(frame.image.shape)

    with pytest.raises(CameraError, match=r"camera lost: camera '.*short\.avi' stopped delivering frames"):
        await read()
    assert shapes == [(48, 64, 3)] * 4


async def test_camera_loss_under_the_supervisor_becomes_an_operator_event() -> None:
    clock = FakeClock()
    events: list[OperatorEvent] = []
    camera = FakeCamera(
        [image(0)], clock, error=CameraError("camera lost: camera 0 stopped delivering frames")
    )

    async def capture() -> None:
        async for _ in camera.frames():
            pass

    async def released() -> None:
        events.append(OperatorEvent(t=clock.now(), text="gimbal released"))

    async with Supervisor(clock, on_event=events.append, safe_stop=released) as sup:
        sup.start("camera", capture, critical=True)
        await clock.advance(0.5, step=0.05)
        await sup.wait()
    texts = [e.text for e in events]
    assert "camera failed: CameraError: camera lost: camera 0 stopped delivering frames" in texts
    assert "gimbal released" in texts


def test_open_camera_picks_the_kind_from_the_source(tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / "a.png"), image(1))
    video = write_video(tmp_path / "v.avi", 2)
    assert isinstance(open_camera(str(tmp_path)), FolderCamera)
    assert isinstance(open_camera(str(video)), VideoFileCamera)
    device = open_camera("0")
    assert isinstance(device, OpenCVCamera)
    assert device.source == 0
    url = open_camera("rtsp://camera.local/stream")
    assert isinstance(url, OpenCVCamera)
    assert url.source == "rtsp://camera.local/stream"
