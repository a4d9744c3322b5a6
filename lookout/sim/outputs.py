"""What a simulator run writes: metrics.json, telemetry.jsonl, frames.jsonl."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import IO, Any

from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.sim.loop import FrameContext, SimResult
from lookout.sim.metrics import actor_metrics, camera_metrics, transition_windows

METRICS_NOTE = (
    "ratios over frames where the actor is visible in the world (in_frame) or visible and framed by the "
    "current behavior (in_leniency, framing_error); errors are fractions of the crop diagonal; "
    "camera figures "
    "are the magnitude of the (yaw, pitch) IMU angle derivatives by finite differences at the frame rate, "
    "from the telemetry sample each frame was taken with; telemetry.jsonl has every 80 Hz gimbal tick"
)


def metrics_document(
    result: SimResult, actors: Sequence[str], extra: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The metrics.json content: per-actor framing (when there is ground truth) and camera motion."""
    times = [r.t for r in result.records]
    angles = [r.camera_deg for r in result.records]
    camera = camera_metrics(times, angles, transition_windows(result.records))
    document: dict[str, Any] = {
        "actors": {actor: asdict(actor_metrics(result.records, actor)) for actor in actors},
        "camera": asdict(camera),
        "frames": len(result.records),
        "note": METRICS_NOTE,
    }
    document.update(extra or {})
    return document


def write_json(path: Path, document: dict[str, Any]) -> Path:
    """Write `document` as indented JSON."""
    path.write_text(json.dumps(document, indent=2, sort_keys=False) + "\n")
    return path


def write_telemetry(path: Path, ticks: Sequence[tuple[Telemetry, SpeedCommand]]) -> Path:
    """One JSON line per gimbal tick: time, IMU and joint angles, gyro, and the speed held."""
    with path.open("w") as handle:
        for sample, command in ticks:
            line = {
                "t": round(sample.t, 6),
                "imu_angles": sample.imu_angles,
                "joint_angles": sample.joint_angles,
                "gyro": sample.gyro,
                "command": [command.yaw_dps, command.pitch_dps, command.roll_dps],
            }
            handle.write(json.dumps(line) + "\n")
    return path


class FrameLog:
    """frames.jsonl: one JSON line per simulated frame with the observation, request and command."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._handle: IO[str] = path.open("w")

    def write(self, context: FrameContext) -> None:
        """Append this frame's line."""
        line = {
            "frame": context.index,
            "t": round(context.t, 6),
            "crop": [context.view.x0, context.view.y0],
            "clamped": context.view.clamped,
            "behavior": context.behavior,
            "cue": context.cue,
            "request": context.request.kind,
            "targets": [
                {"actor": tg.actor, "at": tg.at, "leniency": tg.leniency} for tg in context.request.targets
            ],
            "actors": {a: {"box": o.box, "state": o.state} for a, o in context.observation.actors.items()},
            "truth": context.truth,
            "command": [context.command.yaw_dps, context.command.pitch_dps, context.command.roll_dps],
        }
        self._handle.write(json.dumps(line) + "\n")

    def close(self) -> None:
        """Flush and close the file."""
        self._handle.close()
