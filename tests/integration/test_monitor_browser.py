"""The live monitor in a real headless Chromium, phone-sized, over a LookOut running on fakes in real
time: frames that update, state that follows a cue, a button that switches the daemon's mode; and the
token off loopback."""

from __future__ import annotations

import asyncio
import contextlib
import os
from collections.abc import AsyncIterator

import aiohttp
import numpy as np
import pytest
import pytest_asyncio

from lookout.audio.speaker import FakeSpeaker
from lookout.camera.replay import FakeCamera
from lookout.gimbal.fake import FakeGimbal
from lookout.runtime.clock import MonotonicClock
from lookout.runtime.daemon import LookOut
from lookout.runtime.lookout_state import DaemonOptions
from lookout.script.loader import parse_script
from lookout.settings import Settings
from lookout.vision.embedders import HistogramEmbedder
from lookout.web.guard import TOKEN_HEADER, AccessPolicy
from lookout.web.monitor import Monitor, parse_address
from tests.integration.browser_support import Chromium, Page, find_chromium
from tests.unit.test_daemon_loop import PERSON, SCRIPT, StandingPerson, _images

pytestmark = [pytest.mark.slow]


def _lookout(monitor: Monitor) -> LookOut:
    clock = MonotonicClock()
    return LookOut(
        Settings(), parse_script(SCRIPT), FakeCamera(_images(100_000), clock, fps=20.0), FakeGimbal(clock),
        None, FakeSpeaker(), clock, StandingPerson(), embedder=HistogramEmbedder(),
        options=DaemonOptions(camera_restarts=0, inference_deadline_s=5.0, camera_timeout_s=5.0),
        on_frame=monitor,
    )  # fmt: skip


@pytest_asyncio.fixture
async def running() -> AsyncIterator[tuple[LookOut, Monitor, str]]:
    """A running LookOut (nobody enrolled yet) and its monitor on 127.0.0.1."""
    monitor = Monitor()
    lo = _lookout(monitor)
    gimbal = lo.gimbal
    assert isinstance(gimbal, FakeGimbal)

    async def turning() -> None:  # the fake gimbal's telemetry, 50 Hz
        while True:
            await asyncio.sleep(0.02)
            gimbal.advance(0.02)

    async with lo:
        ticker = asyncio.create_task(turning())
        url = await monitor.start(lo, "127.0.0.1", 0, AccessPolicy.for_address("127.0.0.1"))
        try:
            yield lo, monitor, url
        finally:
            await monitor.stop()
            ticker.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await ticker


async def _center(page: Page, selector: str) -> tuple[float, float]:
    box = await page.js(
        f"(() => {{ const r = document.querySelector({selector!r}).getBoundingClientRect();"
        " return [r.left + r.width / 2, r.top + r.height / 2]; })()"
    )
    return box[0], box[1]


async def test_the_page_shows_live_frames_follows_a_cue_and_its_button_switches_the_mode(
    running: tuple[LookOut, Monitor, str],
) -> None:
    chromium = find_chromium()
    if chromium is None:
        message = "chromium is not installed (scripts/bootstrap installs it)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    lo, _, url = running
    async with Chromium(chromium, width=390, height=844) as browser:  # a phone's viewport
        page = await browser.new_page(url)
        await page.wait_for("window.lookout && window.lookout.frames >= 2", 30.0)
        shown = await page.js("window.lookout.frames")
        await page.wait_for(f"window.lookout.frames >= {shown + 5}", 30.0)  # the view keeps updating
        # The size of the frame last shown: the element's own naturalWidth reads 0 while the next one loads.
        assert await page.js("window.lookout.size") == [640, 360]
        assert await page.js("document.getElementById('mode').textContent") == "manual"
        assert await page.js("document.getElementById('step').textContent") == "1"

        view = await page.js(
            "(() => { const r = document.getElementById('view').getBoundingClientRect();"
            " return [r.left, r.top, r.width, r.height]; })()"
        )
        px, py, pw, ph = PERSON
        tap = (view[0] + view[2] * (px + pw / 2) / 640, view[1] + view[3] * (py + ph / 3) / 360)
        assert lo.state.enrolled == ()
        await page.click(*tap)  # tap the person on the live view: enrolled from that point
        await page.wait_for("document.getElementById('hint').textContent === 'person enrolled'", 20.0)
        assert lo.state.enrolled == ("person",)

        x, y = await _center(page, "#go")
        await page.click(x, y)  # a real mouse press on "go"
        for _ in range(300):
            if lo.state.mode == "automatic":
                break
            await asyncio.sleep(0.05)
        assert lo.state.mode == "automatic"
        await page.wait_for("document.getElementById('mode').textContent === 'automatic'", 10.0)

        lo.hear("cut to blue")  # the first step's cue
        await page.wait_for("document.getElementById('step').textContent === '2'", 10.0)
        assert await page.js("document.getElementById('behavior').textContent") == lo.state.behavior
        events = await page.js("document.getElementById('events').textContent")
        assert "cut to blue" in events.lower()
        state = await page.js("window.lookout.state")
        assert state["actors"][0]["enrolled"]
        assert state["telemetry"] is not None
        assert page.errors == []


async def test_off_loopback_every_request_needs_the_token() -> None:
    monitor = Monitor()
    lo = _lookout(monitor)  # not started: the state reads as before the first frame
    policy = AccessPolicy.for_address("0.0.0.0")
    url = await monitor.start(lo, "0.0.0.0", 0, policy)
    try:
        assert url.endswith(f"?token={policy.token}")
        base = url.split("?")[0].replace("0.0.0.0", "127.0.0.1")
        async with aiohttp.ClientSession() as session:
            for path in ("", "api/state", "ws"):
                async with session.get(base + path) as response:
                    assert response.status == 401, path
            async with session.post(base + "api/command", json={"name": "automatic"}) as response:
                assert response.status == 401
            async with session.get(base + "api/state", headers={TOKEN_HEADER: policy.token}) as response:
                assert response.status == 200
                assert (await response.json())["mode"] == "manual"
            headers = {TOKEN_HEADER: policy.token, "Origin": "http://attacker.example"}
            async with session.post(base + "api/command", json={"name": "next"}, headers=headers) as response:
                assert response.status == 403
    finally:
        await monitor.stop()


def test_monitor_addresses() -> None:
    assert parse_address("8080") == ("127.0.0.1", 8080)
    assert parse_address("0.0.0.0:8080") == ("0.0.0.0", 8080)
    assert parse_address("[::1]:9000") == ("::1", 9000)
    with pytest.raises(Exception, match=r"\[HOST:\]PORT"):
        parse_address("host:port")


def test_the_view_has_the_overlays() -> None:
    import cv2

    from lookout.control.controller import Controller
    from lookout.script.runner import ScriptRunner

    monitor = Monitor()
    lo = _lookout(monitor)
    monitor.lookout = lo
    runner = ScriptRunner(lo.script)
    runner.start(0.0)
    out = runner.command(0.0, "automatic")
    from lookout.camera.base import CameraFrame
    from lookout.observations import ActorObservation, FrameObservation

    image = _images(1)[0]
    observation = FrameObservation(0.0, (640, 360), {"person": ActorObservation("person", PERSON)})
    output = Controller().update(0.0, out.request, observation)
    monitor(CameraFrame(0.0, image), observation, out, output)
    assert monitor._latest is not None
    jpeg = monitor.jpeg(monitor._latest)
    view = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
    assert view.shape == image.shape
    assert np.abs(view.astype(int) - image.astype(int)).sum(axis=2).max() > 200  # boxes, text drawn


async def test_viewers_share_one_encoding_per_frame() -> None:
    monitor = Monitor()
    monitor.lookout = _lookout(monitor)
    encoded: list[int] = []

    def counting(latest: tuple) -> bytes:  # type: ignore[type-arg]
        encoded.append(latest[0])
        return b"jpeg-%d" % latest[0]

    monitor.jpeg = counting  # type: ignore[method-assign]
    first = (1, None, None, None, None)
    second = (2, None, None, None, None)
    views = await asyncio.gather(*(monitor.frame_jpeg(first) for _ in range(3)))  # type: ignore[arg-type]
    assert views == [b"jpeg-1"] * 3
    assert await monitor.frame_jpeg(second) == b"jpeg-2"  # type: ignore[arg-type]
    assert encoded == [1, 2]
