"""`lookout run`: LookOut live: guide camera, gimbal, speech, guided startup, then the script."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lookout.audio.microphone import Microphone, SoundDeviceMicrophone, WavMicrophone
from lookout.audio.speaker import EspeakSpeaker, Speaker
from lookout.camera.base import GuideCamera
from lookout.camera.replay import FolderCamera, VideoFileCamera, open_camera
from lookout.cli.config import settings_from_args
from lookout.errors import ScriptError
from lookout.gimbal.driver_config import driver_config
from lookout.gimbal.protocols import ADDRESSES, PROTOCOLS, EmulatorService, make_gimbal
from lookout.runtime.clock import MonotonicClock
from lookout.runtime.daemon import LookOut
from lookout.runtime.debug_video import DebugVideo
from lookout.runtime.lookout_state import DaemonOptions
from lookout.runtime.startup import StartupPlan, guided_startup, parse_enroll
from lookout.runtime.take import TakeRecorder, default_take_folder
from lookout.script.loader import load_script
from lookout.settings import Settings

if TYPE_CHECKING:
    from lookout.web.monitor import Monitor

TYPED_COMMANDS = {"go": "automatic", "stop": "manual", "next": "next", "again": "restart"}


async def read_line() -> str:
    """The next line of standard input, read on the event loop (no thread left blocked at exit)."""
    loop = asyncio.get_running_loop()
    ready: asyncio.Future[str] = loop.create_future()
    fd = sys.stdin.fileno()

    def on_readable() -> None:
        if not ready.done():
            ready.set_result(sys.stdin.readline())

    loop.add_reader(fd, on_readable)
    try:
        return await ready
    finally:
        loop.remove_reader(fd)


class TerminalOperator:
    """Startup answers from the terminal: Enter is the enrolment button (the prompt itself is printed and
    said as an operator event)."""

    async def ask(self, prompt: str) -> str:
        """Read a line."""
        print("> ", end="", flush=True)
        return (await read_line()).strip()


def _camera(args: argparse.Namespace, settings: Settings, clock: MonotonicClock) -> GuideCamera:
    fps = args.fps or settings.camera.fps
    if args.video:
        return VideoFileCamera(Path(args.video), clock, fps)
    if args.frames:
        return FolderCamera(Path(args.frames), clock, fps or 30.0)
    return open_camera(args.camera if args.camera is not None else settings.camera.source, clock, fps)


def _take(args: argparse.Namespace, settings: Settings) -> TakeRecorder | None:
    if args.no_take:
        return None
    folder = Path(args.take) if args.take else default_take_folder(settings.take.folder)
    take = TakeRecorder(folder, settings.take.guide_video, settings.take.guide_quality)
    print(f"take: {folder}", flush=True)
    return take


def _monitor(args: argparse.Namespace) -> Monitor | None:
    if args.monitor is None:
        return None
    from lookout.web.monitor import Monitor, parse_address

    parse_address(args.monitor)  # a bad address fails before anything starts
    return Monitor()


async def _start_monitor(monitor: Monitor, lo: LookOut, address: str) -> None:
    from lookout.web.guard import AccessPolicy
    from lookout.web.monitor import parse_address

    host, port = parse_address(address)
    policy = AccessPolicy.for_address(host)
    url = await monitor.start(lo, host, port, policy)
    warning = policy.warning()
    if warning:
        print(f"lookout: warning: {warning}", file=sys.stderr, flush=True)
    print(f"monitor: {url}", flush=True)


def _device(value: str | None) -> int | str | None:
    return int(value) if value is not None and value.isdigit() else value


async def _run(args: argparse.Namespace, settings: Settings) -> int:
    try:
        script = load_script(Path(args.script))
    except ScriptError as exc:
        print(str(exc), file=sys.stderr)  # every issue, one line each; nothing has moved
        return 2
    boxes = parse_enroll(args.enroll)
    clock = MonotonicClock()
    camera = _camera(args, settings, clock)
    replay = bool(args.video or args.frames)
    microphone: Microphone | None = None
    if args.wav:
        microphone = WavMicrophone(Path(args.wav), clock, realtime=True)
    elif not args.no_speech:
        microphone = SoundDeviceMicrophone(_device(settings.audio.input_device), clock)
    speaker: Speaker | None = None
    if not args.no_speech:
        a = settings.audio
        speaker = EspeakSpeaker(a.voice, a.words_per_minute, _device(a.output_device))
    protocol = args.protocol or settings.gimbal.protocol
    server = EmulatorService(protocol) if args.emulate else None
    port = server.start() if server is not None else args.port
    video = (
        DebugVideo(Path(args.debug_video), script, getattr(camera, "fps", None) or 30.0)
        if args.debug_video
        else None
    )
    options = DaemonOptions(end_of_footage="stop" if replay else "lost", camera_restarts=0 if replay else 3)
    config = driver_config(settings.gimbal)
    gimbal = make_gimbal(protocol, port, config, clock)
    take = _take(args, settings)
    monitor = _monitor(args)
    hooks = [hook for hook in (video, monitor) if hook is not None]
    lo = LookOut(
        settings,
        script,
        camera,
        gimbal,
        microphone,
        speaker,
        clock,
        options=options,
        on_frame=hooks,
        take=take,
    )
    printer = asyncio.ensure_future(_print_events(lo))
    typed: asyncio.Future[None] | None = None
    try:
        await lo.start()
        lo.supervisor.install_signal_handlers()
        if monitor is not None:
            await _start_monitor(monitor, lo, args.monitor)
        operator = TerminalOperator() if sys.stdin.isatty() else None
        plan = StartupPlan(boxes, rehearse=args.rehearse, automatic=args.automatic)
        startup = guided_startup(lo, plan, operator, lambda text: None)  # printed and said as events
        if not await lo.supervisor.unless_shutdown(startup):
            return 1 if lo.supervisor.safe_stop_reason else 0  # a signal or a failure during startup
        if operator is not None:
            typed = asyncio.ensure_future(_typed_commands(lo))
        if args.duration is not None:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(lo.wait(), args.duration)
        else:
            await lo.wait()
    finally:
        if typed is not None:
            typed.cancel()
        if monitor is not None:
            await monitor.stop()
        await lo.stop()
        if video is not None:
            video.close()
        if server is not None:
            server.stop()
        with contextlib.suppress(asyncio.CancelledError):
            await printer
    return 1 if lo.supervisor.safe_stop_reason else 0


async def _print_events(lo: LookOut) -> None:
    start = lo.clock.now()
    async for event in lo.events():
        print(f"{event.t - start:8.2f} {event.severity:7s} {event.text}", flush=True)


async def _typed_commands(lo: LookOut) -> None:
    print("type go, stop, next, again or quit", flush=True)
    while True:
        raw = await read_line()
        line = raw.strip().lower()
        if line in ("quit", "q") or not raw:  # "" is the end of input
            lo.supervisor.request_shutdown("operator quit")
            return
        if line in TYPED_COMMANDS:
            lo.command(TYPED_COMMANDS[line])  # type: ignore[arg-type]
        elif line:
            print(f"unknown command {line!r}; type go, stop, next, again or quit", flush=True)


def run_settings(args: argparse.Namespace) -> Settings:
    """The settings for `run`: the file and environment, with --controller over control.controller."""
    settings: Settings = settings_from_args(args)
    if args.controller is not None:
        settings = settings.model_copy(
            update={"control": settings.control.model_copy(update={"controller": args.controller})}
        )
    return settings


def _run_cmd(args: argparse.Namespace) -> int:
    return asyncio.run(_run(args, run_settings(args)))


def register(subparsers: Any) -> None:
    """Add the `run` command."""
    p = subparsers.add_parser("run", help="run LookOut live: camera, gimbal, speech, a script")
    p.add_argument("--script", required=True, help="script file (JSON)")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--camera", help="guide camera: device index, device path or stream URL")
    source.add_argument("--video", help="replay a video file as the guide camera")
    source.add_argument("--frames", help="replay a folder of images as the guide camera")
    p.add_argument("--fps", type=float, help="camera rate (replays: default 30 or the file's)")
    gimbal = p.add_mutually_exclusive_group(required=True)
    gimbal.add_argument(
        "--port", help="where the gimbal is: " + "; ".join(f"{k}: {v}" for k, v in ADDRESSES.items())
    )
    gimbal.add_argument(
        "--emulate", action="store_true", help="an emulated gimbal of that protocol (a pty; mavlink: UDP)"
    )
    p.add_argument(
        "--protocol",
        choices=PROTOCOLS,
        default=None,
        help="gimbal protocol (default: gimbal.protocol)",
    )
    p.add_argument("--wav", help="replay this 16 kHz mono WAV file as the microphone")
    p.add_argument("--enroll", action="append", default=[], metavar="ACTOR=X,Y,W,H",
                   help="enroll an actor from this box on the first frame (repeatable)")  # fmt: skip
    p.add_argument("--no-speech", action="store_true", help="no spoken feedback, no sound-card microphone")
    p.add_argument("--rehearse", action="store_true", help="say each trigger once at startup to check it")
    p.add_argument("--automatic", action="store_true", help="go automatic right after startup")
    p.add_argument("--duration", type=float, help="stop after this many seconds")
    p.add_argument("--debug-video", metavar="OUT", help="write the annotated debug video (MJPEG) here")
    take = p.add_mutually_exclusive_group()
    take.add_argument("--take", metavar="DIR", help="write the take log here (default: a new folder under"
                      " the settings' take.folder)")  # fmt: skip
    take.add_argument("--no-take", action="store_true", help="write no take log")
    p.add_argument("--monitor", metavar="[HOST:]PORT", help="serve the live monitor page here (default host"
                   " 127.0.0.1; any other host needs the token printed at start)")  # fmt: skip
    p.add_argument("--controller", choices=["full", "standard", "binary-weights"], default=None,
                   help="controller or ablation (default: setting control.controller)")  # fmt: skip
    p.set_defaults(func=_run_cmd)
