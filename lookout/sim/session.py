"""One `lookout sim` session: build the parts, run the loop (and the comparison run), write every output."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from lookout.observations import Box
from lookout.sim.camera import VirtualCamera
from lookout.sim.enroll import Enroller, plan_enrollment, unenrolled_error
from lookout.sim.footage import Footage, SequenceFootage, WorldFrame
from lookout.sim.loop import (
    FrameContext,
    FramePipeline,
    FramingController,
    HeardSource,
    RequestSource,
    SimGimbal,
    SimResult,
    run_loop,
)
from lookout.sim.outputs import FrameLog, TelemetryLog, metrics_document, write_json
from lookout.sim.plots import SpeedTrace, plot_leniency_curves, plot_speed_traces
from lookout.sim.render import ActorDebug, VideoRenderer
from lookout.sim.report import ProgressLog, RunReport
from lookout.sim.speech import Said
from lookout.vision.base import Detector

Ablation = Literal["full", "standard", "binary-weights"]
METRICS_EVERY = 50
"""metrics.json is rewritten (atomically) every this many frames while a run goes, and at its end."""


@dataclass(frozen=True, slots=True)
class SimOptions:
    """How to run: crop geometry, controller variant, gimbal path, enrollment, speech, and which outputs."""

    crop_size: tuple[int, int] | None = None  # None: default_crop of the footage
    world_hfov_deg: float = 90.0
    free_yaw: bool = False  # True: the gimbal may turn past the world's edge (the crop stays at it)
    enroll: Mapping[str, Box] = field(default_factory=dict)  # world boxes on the first simulated frame
    say: tuple[Said, ...] = ()
    wav: Path | None = None
    ablate: Ablation = "full"
    compare: bool = False
    realtime_pty: bool = False  # the SimpleBGC emulator on a pty in real time (as protocol="simplebgc")
    protocol: str | None = None  # this protocol's emulator on its real transport, in real time
    limit: int | None = None
    video: bool = True
    plots: bool = True


@dataclass
class Parts:
    """The real pieces a run needs, built for one controller variant."""

    pipeline: FramePipeline
    runner: RequestSource
    controller: FramingController
    gimbal: SimGimbal
    detector: Detector
    actors: tuple[tuple[str, str], ...]  # (id, kind) of every script actor
    read_debug: Callable[[Any], dict[str, ActorDebug]]
    close: Callable[[], Any] = field(default=lambda: None)
    speech: HeardSource | None = None


PartsFactory = Callable[[Ablation, tuple[float, float], VirtualCamera, SimOptions, float], Awaitable[Parts]]
"""Builds the parts for a variant at a frame rate, with the gimbal starting at (yaw, pitch) degrees."""


@dataclass
class RunOutput:
    """One run's result and where its files went."""

    label: str
    result: SimResult
    metrics: dict[str, Any]
    files: dict[str, Path]
    report: RunReport | None = None


async def simulate(
    footage: Footage,
    out_dir: Path,
    options: SimOptions,
    factory: PartsFactory,
    progress: ProgressLog | None = None,
) -> list[RunOutput]:
    """Run the requested variant (and with `compare` the other one of full/standard) and write outputs;
    `progress` is shown after every frame."""
    crop = options.crop_size if options.crop_size is not None else default_crop(footage.size)
    camera = VirtualCamera(footage.size, options.world_hfov_deg, crop)
    first = await _run_variant(
        footage, camera, options.ablate, out_dir, options, factory, options.video, progress
    )
    runs = [first]
    if options.compare:
        other: Ablation = "standard" if options.ablate != "standard" else "full"
        runs.append(
            await _run_variant(footage, camera, other, out_dir / other, options, factory, False, progress)
        )
    if options.plots:
        traces = {run.label: _speed_trace(run.result) for run in runs}
        plot = plot_speed_traces(traces, out_dir / "speed_traces.png", f"{footage.name}: commanded speeds")
        runs[0].files["speed_traces"] = plot
        runs[0].files["leniency_curves"] = plot_leniency_curves(out_dir / "leniency_curves.png")
    return runs


async def _run_variant(
    footage: Footage,
    camera: VirtualCamera,
    ablate: Ablation,
    out_dir: Path,
    options: SimOptions,
    factory: PartsFactory,
    render: bool,
    progress: ProgressLog | None = None,
) -> RunOutput:
    _make_folder(out_dir)
    start_index, start_angles = _start(footage, camera, options.enroll)
    parts = await factory(ablate, start_angles, camera, options, footage.fps)
    plan = plan_enrollment(parts.actors, options.enroll, footage.annotated)
    enroll = Enroller(plan, camera, parts.detector, start_index)
    actor = plan.truth_actor
    files: dict[str, Path] = {}
    log = FrameLog(out_dir / "frames.jsonl")
    files["frames"] = log.path
    ticks = TelemetryLog(out_dir / "telemetry.jsonl")
    files["telemetry"] = ticks.path
    renderer = VideoRenderer(out_dir / "annotated.mjpeg", camera.crop_size, footage.fps) if render else None
    result = SimResult()
    extra = {
        "footage": footage.name,
        "controller": ablate,
        "crop_size": list(camera.crop_size),
        "world_hfov_deg": options.world_hfov_deg,
        "fps": footage.fps,
        "gimbal": _gimbal_path(options),
    }
    truth_actors = (actor,) if actor is not None else ()
    total = footage.count - start_index if options.limit is None else min(options.limit, footage.count)
    report = RunReport(ablate, max(0, total) or None, footage.fps)

    def write_metrics(state: str) -> dict[str, Any]:
        heard = [{"t": round(h.t, 3), "phrase": h.phrase} for h in result.heard]
        summary = {"state": state, "summary": report.as_dict(), "heard": heard}
        document = metrics_document(result, truth_actors, {**extra, **summary})
        write_json(out_dir / "metrics.json", document)
        return document

    def on_frame(context: FrameContext) -> None:
        report.frame(context)
        if progress is not None:
            progress.show(report)
        ticks.write_new(result.ticks)  # the previous frames' ticks
        log.write(context)
        if renderer is not None:
            renderer.write(context, parts.read_debug(context.debug))
        if len(result.records) % METRICS_EVERY == 0:
            write_metrics("running")

    limit = None if options.limit is None else start_index + options.limit
    frames: Iterable[WorldFrame] = (f for f in footage.frames(limit) if f.index >= start_index)
    elapsed = getattr(parts.gimbal, "elapsed", None)
    if elapsed is not None:
        frames = _paced(frames, footage.fps, start_index, elapsed, report.drop)
    try:
        await run_loop(
            frames,
            footage.fps,
            camera,
            parts.pipeline,
            parts.runner,
            parts.controller,
            parts.gimbal,
            enroll,
            truth_actor=actor,
            on_frame=on_frame,
            result=result,
            speech=parts.speech,
        )
    except (asyncio.CancelledError, KeyboardInterrupt):
        write_metrics("interrupted")  # what was done so far, then stop
        raise
    finally:
        ticks.write_new(result.ticks)
        ticks.close()
        log.close()
        if renderer is not None:
            renderer.close()
        await _maybe_await(parts.close())
    if renderer is not None:
        files["video"] = renderer.path
    metrics = write_metrics("finished")
    files["metrics"] = out_dir / "metrics.json"
    missing = [a for a, _ in parts.actors if a not in result.enrolled]
    if missing:
        raise unenrolled_error(missing, plan)
    return RunOutput(ablate, result, metrics, files, report)


def default_crop(world: tuple[int, int]) -> tuple[int, int]:
    """The guide crop when none is given: 16:9, half the footage's width, and inside the footage."""
    ww, wh = world
    w = ww // 2
    h = round(w * 9 / 16)
    if h > wh:
        h = wh
        w = min(ww, round(h * 16 / 9))
    return max(2, w - w % 2), max(2, h - h % 2)


def _start(
    footage: Footage, camera: VirtualCamera, boxes: Mapping[str, Box]
) -> tuple[int, tuple[float, float]]:
    """First frame and starting (yaw, pitch): on the first annotated box, else on the given boxes' centre."""
    index, centres = 0, [(x + w / 2.0, y + h / 2.0) for x, y, w, h in boxes.values()]
    if isinstance(footage, SequenceFootage):
        index, (x, y, w, h) = footage.first_truth()
        centres = [(x + w / 2.0, y + h / 2.0)]
    if not centres:
        return index, (0.0, 0.0)
    (yaw_lo, yaw_hi), (pitch_lo, pitch_hi) = camera.angle_limits()
    cx = sum(c[0] for c in centres) / len(centres)
    cy = sum(c[1] for c in centres) / len(centres)
    yaw, pitch = camera.angles_for(cx, cy)
    return index, (min(max(yaw, yaw_lo), yaw_hi), min(max(pitch, pitch_lo), pitch_hi))


def _paced(
    frames: Iterable[WorldFrame],
    fps: float,
    first: int,
    elapsed: Callable[[], float],
    dropped: Callable[[], None],
) -> Iterator[WorldFrame]:
    """In real time, skip the frames whose moment passed while the previous one was processed."""
    for frame in frames:
        if (frame.index - first + 1) / fps > elapsed():
            yield frame
        else:
            dropped()


def _make_folder(path: Path) -> None:
    path.mkdir(parents=True, exist_ok=True)


def _speed_trace(result: SimResult) -> SpeedTrace:
    t = [sample.t for sample, _ in result.ticks]
    return t, [c.yaw_dps for _, c in result.ticks], [c.pitch_dps for _, c in result.ticks]


async def _maybe_await(value: Any) -> None:
    if hasattr(value, "__await__"):
        await value


def _gimbal_path(options: SimOptions) -> str:
    if options.protocol is not None:
        return f"{options.protocol} in real time" if options.protocol != "simplebgc" else "pty"
    return "pty" if options.realtime_pty else "in-process"
