"""The live monitor: a phone-sized page served while `lookout run` runs (aiohttp, nothing from the internet).

GET / is the page; GET /ws a WebSocket sending the annotated guide view as binary JPEG messages (at most
`fps` a second) and the state as JSON text messages whenever it changes; GET /api/state the state once;
POST /api/command {"name": "automatic"|"manual"|"next"|"restart"}; POST /api/enroll {"actor", "x", "y"}
with x, y fractions of the frame (the detection holding that point is enrolled). Every request passes
lookout.web.guard: Host and Origin checked, the printed token required when bound off loopback.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from pathlib import Path
from typing import Any

from aiohttp import WSMsgType, web

from lookout.camera.base import CameraFrame
from lookout.control.controller import ControlOutput
from lookout.errors import ConfigError, LookOutError
from lookout.observations import FrameObservation
from lookout.runtime.daemon import LookOut
from lookout.script.model import COMMAND_NAMES
from lookout.script.runner import RunnerOutput
from lookout.web.guard import AccessPolicy, protect

log = logging.getLogger(__name__)

PAGE = Path(__file__).resolve().parent / "static" / "monitor.html"
LatestFrame = tuple[int, CameraFrame, FrameObservation, RunnerOutput, ControlOutput]


def parse_address(text: str) -> tuple[str, int]:
    """'8080' -> ('127.0.0.1', 8080); 'HOST:PORT' and '[::1]:PORT' as given; ConfigError otherwise."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = "127.0.0.1", text
    host = host.strip("[]") or "127.0.0.1"
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ConfigError(f"--monitor {text!r}: expected [HOST:]PORT, e.g. 8080 or 0.0.0.0:8080")
    return host, int(port)


class Monitor:
    """A LookOut frame hook keeping the latest frame, and the web app that shows it and the state."""

    name = "monitor"

    def __init__(self, fps: float = 15.0, quality: int = 70) -> None:
        self.fps = fps
        self.quality = quality
        self.lookout: LookOut | None = None
        self._latest: LatestFrame | None = None
        self._count = 0
        self._t0: float | None = None
        self._runner: web.AppRunner | None = None
        self._encoded: tuple[int, asyncio.Task[bytes]] | None = None

    def __call__(
        self, frame: CameraFrame, observation: FrameObservation, out: RunnerOutput, output: ControlOutput
    ) -> None:
        """Keep this frame as the latest (drawn and encoded only when a viewer wants it)."""
        if self._t0 is None:
            self._t0 = frame.t
        self._count += 1
        self._latest = (self._count, frame, observation, out, output)

    def state(self) -> dict[str, Any]:
        """The running LookOut's state as JSON data for the page."""
        lo = self._lo
        s = lo.state
        script = lo.script
        current = script.script(s.script_id) if s.script_id else script.scripts[0]
        cue = current.steps[s.step].until if s.step < len(current.steps) else None
        telemetry = s.telemetry
        return {
            "name": script.name,
            "script_id": current.id,
            "steps": [
                {"behavior": st.behavior.describe(), "cue": st.until.describe() if st.until else "a command"}
                for st in current.steps
            ],
            "step": s.step,
            "behavior": s.behavior,
            "cue": cue.describe() if cue is not None else "until a command",
            "mode": s.mode,
            "holds": list(s.holds),
            "released": s.released,
            "actors": [
                {
                    "id": a.id,
                    "enrolled": a.id in s.enrolled,
                    "state": s.observation.actor(a.id).state if s.observation else "lost",
                }
                for a in script.actors
            ],
            "telemetry": None
            if telemetry is None
            else {"imu": telemetry.imu_angles, "joints": telemetry.joint_angles, "gyro": telemetry.gyro},
            "command": [s.command.yaw_dps, s.command.pitch_dps, s.command.roll_dps],
            "frames": s.frames,
            "results": s.results,
            "events": [f"{e.severity}: {e.text}" for e in lo.shared.events[-8:]],
        }

    def app(self, policy: AccessPolicy) -> web.Application:
        """The monitor's aiohttp app, guarded by `policy`."""
        app = web.Application(client_max_size=16 * 1024)
        app.router.add_get("/", self._page)
        app.router.add_get("/api/state", self._state)
        app.router.add_post("/api/command", self._command)
        app.router.add_post("/api/enroll", self._enroll)
        app.router.add_get("/ws", self._ws)
        protect(app, policy)
        return app

    async def start(self, lo: LookOut, host: str, port: int, policy: AccessPolicy) -> str:
        """Serve the monitor for `lo` on host:port; returns its URL (with the token when required)."""
        self.lookout = lo
        self._runner = web.AppRunner(self.app(policy), access_log=None)
        await self._runner.setup()
        try:
            await web.TCPSite(self._runner, host, port).start()
        except OSError as exc:
            await self.stop()
            raise ConfigError(f"--monitor: cannot listen on {host}:{port}: {exc.strerror or exc}") from exc
        bound = self._runner.addresses[0][1]
        return policy.url(f"http://{host if ':' not in host else f'[{host}]'}:{bound}/")

    async def stop(self) -> None:
        """Close every connection and stop serving; idempotent."""
        if self._runner is not None:
            runner, self._runner = self._runner, None
            await runner.cleanup()

    @property
    def _lo(self) -> LookOut:
        if self.lookout is None:
            raise web.HTTPServiceUnavailable(text="LookOut is not running\n")
        return self.lookout

    def jpeg(self, latest: LatestFrame) -> bytes:
        """The latest frame with the debug overlays, as JPEG (run in a worker thread)."""
        import cv2

        from lookout.runtime.debug_video import overlay_context
        from lookout.sim.parts import read_debug
        from lookout.sim.render import annotate

        index, frame, observation, out, output = latest
        t = frame.t - (self._t0 if self._t0 is not None else frame.t)
        context = overlay_context(self._lo.script, index, t, frame, observation, out, output)
        image = annotate(context, read_debug(output.debug))
        ok, buffer = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.quality])
        if not ok:
            raise LookOutError("cannot encode the guide view")
        return bytes(buffer.tobytes())

    async def frame_jpeg(self, latest: LatestFrame) -> bytes:
        """`jpeg(latest)`, encoded once per frame however many viewers ask for it."""
        if self._encoded is None or self._encoded[0] != latest[0]:
            self._encoded = (latest[0], asyncio.ensure_future(asyncio.to_thread(self.jpeg, latest)))
        return await asyncio.shield(self._encoded[1])

    async def _page(self, request: web.Request) -> web.FileResponse:
        return web.FileResponse(PAGE, headers={"Cache-Control": "no-store"})

    async def _state(self, request: web.Request) -> web.Response:
        return web.json_response(self.state())

    async def _command(self, request: web.Request) -> web.Response:
        body = await _json_body(request)
        name = body.get("name")
        if name not in COMMAND_NAMES:
            raise web.HTTPBadRequest(
                text=f"unknown command {name!r}; use one of {', '.join(COMMAND_NAMES)}\n"
            )
        self._lo.command(name)
        return web.json_response(self.state())

    async def _enroll(self, request: web.Request) -> web.Response:
        body = await _json_body(request)
        actor, x, y = body.get("actor"), body.get("x"), body.get("y")
        latest = self._latest
        if not isinstance(actor, str) or not isinstance(x, int | float) or not isinstance(y, int | float):
            raise web.HTTPBadRequest(text='expected {"actor": ID, "x": 0..1, "y": 0..1}\n')
        if latest is None:
            raise web.HTTPConflict(text="no guide frame yet\n")
        w, h = latest[2].frame_size
        try:
            box = await self._lo.enroll(actor, point=(float(x) * w, float(y) * h))
        except LookOutError as exc:
            return web.json_response({"ok": False, "error": str(exc)}, status=422)
        return web.json_response({"ok": True, "box": box})

    async def _ws(self, request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(heartbeat=10.0)
        await ws.prepare(request)
        sender = asyncio.ensure_future(self._send_loop(ws))
        try:
            async for msg in ws:  # the page sends nothing; this ends when it goes
                if msg.type == WSMsgType.ERROR:
                    break
        finally:
            sender.cancel()
            with contextlib.suppress(asyncio.CancelledError, ConnectionError):
                await sender
        return ws

    async def _send_loop(self, ws: web.WebSocketResponse) -> None:
        sent_frame, sent_state = 0, None
        period = 1.0 / self.fps
        loop = asyncio.get_running_loop()
        due = loop.time()
        while not ws.closed:
            state = self.state()
            if state != sent_state:
                await ws.send_json(state)
                sent_state = state
            latest = self._latest
            if latest is not None and latest[0] != sent_frame:
                await ws.send_bytes(await self.frame_jpeg(latest))
                sent_frame = latest[0]
            due = max(due + period, loop.time())  # a fixed rate, the encoding time included
            await asyncio.sleep(due - loop.time())


async def _json_body(request: web.Request) -> dict[str, Any]:
    try:
        body = await request.json()
    except ValueError as exc:
        raise web.HTTPBadRequest(text=f"not JSON: {exc}\n") from exc
    if not isinstance(body, dict):
        raise web.HTTPBadRequest(text="expected a JSON object\n")
    return body
