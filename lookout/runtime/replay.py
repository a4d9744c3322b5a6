"""Replay a take: the script runner and the controller again over the recorded inputs, in order.

The replay is open loop: the controller sees the recorded observations and telemetry (the camera moved as
it did in the take), so with nothing changed it reproduces the recorded commands exactly, and with a change
it shows what the changed controller would have commanded from the same views. With `retrack` the tracker
runs again over the recorded guide video (JPEG-compressed, so its boxes may differ a little).
"""

from __future__ import annotations

import json
import math
from collections.abc import AsyncIterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from lookout.control.config import ControllerConfig
from lookout.control.controller import Controller, ControlOutput
from lookout.control.zoom import star_frame
from lookout.errors import ConfigError, DataError
from lookout.gimbal.interface import Telemetry
from lookout.observations import ActorObservation, FrameObservation
from lookout.recording import jsonable, read_jsonl
from lookout.script.loader import parse_script
from lookout.script.model import CommandName
from lookout.script.runner import ScriptRunner

ControllerChoice = Literal["full", "standard", "binary-weights"]


@dataclass(frozen=True, slots=True)
class Take:
    """A take folder read back: take.json and the records of frames.jsonl in order."""

    folder: Path
    info: dict[str, Any]
    records: list[dict[str, Any]]

    @property
    def frames(self) -> list[dict[str, Any]]:
        """The frame records."""
        return [r for r in self.records if r.get("type") == "frame"]


@dataclass(frozen=True, slots=True)
class ReplayedFrame:
    """One frame: the recorded and the replayed command [yaw, pitch, roll] deg/s and framing errors."""

    t: float
    recorded: tuple[float, float, float]
    replayed: tuple[float, float, float]
    recorded_error: float | None
    replayed_error: float | None
    mode: str
    debug: dict[str, Any]


def load_take(folder: Path) -> Take:
    """Read a take folder; DataError naming what is missing or malformed."""
    info_path = folder / "take.json"
    if not info_path.is_file():
        raise DataError(f"{folder}: not a take folder (no take.json)")
    try:
        info = json.loads(info_path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise DataError(f"{info_path}: not JSON: {exc}") from exc
    for key in ("script", "controller"):
        if key not in info:
            raise DataError(f"{info_path}: no {key!r} recorded")
    frames = folder / "frames.jsonl"
    if not frames.is_file():
        raise DataError(f"{folder}: no frames.jsonl")
    return Take(folder, info, list(read_jsonl(frames)))


def parse_value(text: str) -> Any:
    """A --set value: JSON when it parses (numbers, true, lists), else the text itself."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def apply_sets(
    controller: dict[str, Any], settings: dict[str, Any], sets: Sequence[str]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Apply `SECTION.KEY=VALUE` changes: section `control` changes the controller config (`eta_x`,
    `eta_y` name the two leniency caps), any other section the settings; ConfigError for a bad one."""
    controller, settings = json.loads(json.dumps(controller)), json.loads(json.dumps(settings))
    for item in sets:
        path, sep, raw = item.partition("=")
        keys = path.strip().split(".")
        if not sep or len(keys) < 2 or not all(keys):
            raise ConfigError(f"--set {item!r}: expected SECTION.KEY=VALUE, e.g. control.eta_x=0.1")
        value = parse_value(raw)
        if keys[0] == "control":
            target, keys = controller, keys[1:]
            if keys in (["eta_x"], ["eta_y"]):
                keys, index = ["eta"], 0 if keys == ["eta_x"] else 1
                eta = list(controller["eta"])
                eta[index] = value
                value = eta
        else:
            target = settings
        node = target
        for key in keys[:-1]:
            child = node.get(key) if isinstance(node, dict) else None
            if not isinstance(child, dict):
                raise ConfigError(f"--set {item!r}: {key!r} is not a settings section")
            node = child
        if keys[-1] not in node:
            known = ", ".join(sorted(node))
            raise ConfigError(f"--set {item!r}: no setting {keys[-1]!r} here (known: {known})")
        node[keys[-1]] = value
    return controller, settings


def controller_config(recorded: dict[str, Any], choice: ControllerChoice | None) -> ControllerConfig:
    """The controller config to replay: the recorded one, with the ablation of `choice` when given."""
    data = dict(recorded)
    if choice is not None:
        data["ablation"] = "none" if choice == "full" else choice
    try:
        return ControllerConfig.model_validate(data)
    except ValueError as exc:
        raise ConfigError(f"controller settings: {exc}") from exc


def observation_from(record: Mapping[str, Any]) -> FrameObservation:
    """The FrameObservation a frame record holds."""
    w, h = record["frame_size"]
    actors = {
        a: ActorObservation(a, _tuple(o["box"]), o["state"], o.get("measured", True))
        for a, o in record["actors"].items()
    }
    return FrameObservation(record["t"], (int(w), int(h)), actors)


def telemetry_from(record: Mapping[str, Any] | None) -> Telemetry | None:
    """The Telemetry a frame record holds (None when the gimbal had sent none)."""
    if record is None:
        return None
    return Telemetry(
        record["t"],
        _triple(record["imu_angles"]),
        _triple(record["joint_angles"]),
        _triple(record["gyro"]),
        _triple(record["acc"]),
    )


def replay(
    take: Take, config: ControllerConfig, records: Sequence[dict[str, Any]] | None = None
) -> list[ReplayedFrame]:
    """Run a fresh script runner and controller over the take's inputs in order (or over `records`, e.g.
    retracked ones) and pair each frame's recorded command with the replayed one."""
    controller = Controller(config)
    frame_of_reference = star_frame(controller)
    runner = ScriptRunner(
        parse_script(take.info["script"], f"{take.folder}/take.json: script"), frame_of_reference
    )
    frames: list[ReplayedFrame] = []
    for record in records if records is not None else take.records:
        kind = record.get("type")
        if kind == "input":
            t, value = record["t"], record.get("value")
            if record["kind"] == "start":
                runner.start(t)
            elif record["kind"] == "command":
                runner.command(t, _command(value))
            elif record["kind"] == "hear":
                runner.hear(t, str(value))
            elif record["kind"] == "reload":
                runner = ScriptRunner(
                    parse_script(record["script"], f"{take.folder}: reloaded script"), frame_of_reference
                )
                runner.start(t)
        elif kind == "frame":
            observation = observation_from(record)
            out = runner.observe(observation)
            output = controller.update(
                observation.t,
                out.request,
                observation,
                telemetry_from(record["telemetry"]),
                behavior_changed=bool(out.transitions),
                now=record.get("clock"),
            )
            frames.append(_paired(record, output, out.mode))
        elif kind == "tick":  # the control law between frames, as the daemon's control task ran it
            controller.tick(record["t"], telemetry_from(record["telemetry"]))
    return frames


def replay_metrics(frames: Sequence[ReplayedFrame]) -> dict[str, Any]:
    """How far the replayed commands and framing are from the recorded ones."""
    diffs = [max(abs(a - b) for a, b in zip(f.recorded, f.replayed, strict=True)) for f in frames]

    def rms(values: Sequence[float]) -> float:
        return math.sqrt(sum(v * v for v in values) / len(values)) if values else 0.0

    def mean(values: Sequence[float | None]) -> float | None:
        kept = [v for v in values if v is not None]
        return sum(kept) / len(kept) if kept else None

    return {
        "frames": len(frames),
        "automatic_frames": sum(f.mode == "automatic" for f in frames),
        "max_command_diff_dps": max(diffs, default=0.0),
        "rms_command_diff_dps": rms(diffs),
        "frames_with_changed_command": sum(d > 1e-9 for d in diffs),
        "recorded_speed_rms_dps": rms([math.hypot(f.recorded[0], f.recorded[1]) for f in frames]),
        "replayed_speed_rms_dps": rms([math.hypot(f.replayed[0], f.replayed[1]) for f in frames]),
        "recorded_framing_error_mean": mean([f.recorded_error for f in frames]),
        "replayed_framing_error_mean": mean([f.replayed_error for f in frames]),
        "note": "open loop: the replayed controller sees the recorded observations and telemetry; the "
        "framing error is the controller's own |augmented - required| (screen fractions), weighted mean "
        "over framed actors",
    }


def framing_error(debug: Mapping[str, Any]) -> float | None:
    """The weighted mean distance between each actor's augmented and required point, or None."""
    weights: Mapping[str, float] = debug.get("weights") or {}
    augmented, required = debug.get("augmented") or {}, debug.get("required") or {}
    total = sum(w for a, w in weights.items() if a in augmented and a in required)
    if total <= 0.0:
        return None
    return (
        sum(
            w * math.hypot(augmented[a][0] - required[a][0], augmented[a][1] - required[a][1])
            for a, w in weights.items()
            if a in augmented and a in required
        )
        / total
    )


def _paired(record: Mapping[str, Any], output: ControlOutput, mode: str) -> ReplayedFrame:
    speed = output.speed
    debug = jsonable(output.debug)
    recorded = record["command"]
    return ReplayedFrame(
        t=record["t"],
        recorded=(recorded[0], recorded[1], recorded[2]),
        replayed=(speed.yaw_dps, speed.pitch_dps, speed.roll_dps),
        recorded_error=framing_error(record.get("controller") or {}),
        replayed_error=framing_error(debug),
        mode=mode,
        debug=debug,
    )


def _command(value: Any) -> CommandName:
    if value not in ("automatic", "manual", "next", "restart"):
        raise DataError(f"take: unknown recorded command {value!r}")
    return value  # type: ignore[no-any-return]


def _tuple(box: Any) -> tuple[float, float, float, float] | None:
    return None if box is None else (box[0], box[1], box[2], box[3])


def _triple(values: Any) -> tuple[float, float, float]:
    return (values[0], values[1], values[2])


async def retracked(take: Take, settings: Any) -> list[dict[str, Any]]:
    """The take's records with every frame's actors tracked again over the guide video by the configured
    detector, embedder and LookOut's tracker, pipelined as in the daemon, each actor enrolled on the
    frame it was enrolled on (so only the video's JPEG compression differs from the take)."""
    from lookout.recording import read_mjpeg
    from lookout.runtime.perception import load_detector, load_embedder
    from lookout.tracking.async_pipeline import AsyncTrackingPipeline
    from lookout.tracking.config import TrackerConfig
    from lookout.tracking.pipeline import TrackingPipeline, embedder_kind
    from lookout.tracking.tracker import Tracker
    from lookout.vision.base import Frame
    from lookout.vision.roi import pass_budget

    video = take.info.get("guide_video")
    if not video or not (take.folder / video).is_file():
        raise DataError(f"{take.folder}: no guide video recorded; --retrack needs take.guide_video on")
    detector = load_detector(settings)
    embedder = load_embedder(settings, take.info.get("options", {}).get("embedder"))
    gates = TrackerConfig.for_embedder(embedder_kind(embedder), roi_scale=settings.vision.roi_scale)
    pipeline = TrackingPipeline(detector, embedder, Tracker(gates), budget=pass_budget(settings.vision))  # type: ignore[arg-type]
    kinds = {a["id"]: a.get("kind", "person") for a in take.info["script"].get("actors", [])}
    frames = [r for r in take.records if r.get("type") == "frame"]
    enrolls = [r for r in take.records if r.get("type") == "enroll"]

    async with AsyncTrackingPipeline(pipeline, overlap=settings.vision.overlap) as tracking:

        async def images() -> AsyncIterator[tuple[float, Frame]]:
            stream = read_mjpeg(take.folder / str(video))
            index = 0
            for record in frames:
                wanted = record.get("video_frame")
                if wanted is None:
                    raise DataError(f"{take.folder}: frame at t={record['t']} has no guide video frame")
                image: Frame | None = None
                while index <= wanted:
                    image = next(stream, None)
                    if image is None:
                        raise DataError(f"{take.folder / str(video)}: ends before frame {wanted}")
                    index += 1
                assert image is not None
                for enroll in [e for e in enrolls if e.get("frame_t") is None or e["frame_t"] <= record["t"]]:
                    kind = kinds.get(enroll["actor"], "person")
                    box = _tuple(enroll["box"])
                    await tracking.enroll(image, enroll["actor"], box=box, kind=kind, t=record["t"])
                    enrolls.remove(enroll)
                yield record["t"], image

        tracked = [actors async for actors in tracking.track(images())]
    again = iter(tracked)
    out: list[dict[str, Any]] = []
    for record in take.records:
        if record.get("type") == "frame":
            actors = next(again)
            record = {**record, "actors": {a: {"box": o.box, "state": o.state, "measured": o.measured}
                                           for a, o in actors.items()}}  # fmt: skip
        out.append(record)
    return out
