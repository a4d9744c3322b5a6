"""What a simulator run writes: metrics.json (atomically), telemetry.jsonl and frames.jsonl (a line at a
time, flushed), so a killed run keeps what it had done."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.recording import JsonlWriter, write_json_atomic
from lookout.sim.loop import FrameContext, SimResult
from lookout.sim.metrics import actor_metrics, camera_metrics, transition_windows

METRICS_NOTE = (
    "ratios over frames where the actor is visible in the world (in_frame) or visible and framed by the "
    "current behavior (in_leniency, framing_error); errors are fractions of the crop diagonal; "
    "camera figures "
    "are the magnitude of the (yaw, pitch) IMU angle derivatives by finite differences at the frame rate, "
    "from the telemetry sample each frame was taken with; camera_ticks are the same figures at every "
    "80 Hz gimbal tick, from the emulated camera's exact angles in process (telemetry.jsonl on the pty)"
)


def metrics_document(
    result: SimResult, actors: Sequence[str], extra: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The metrics.json content: per-actor framing (when there is ground truth) and camera motion."""
    times = [r.t for r in result.records]
    angles = [r.camera_deg for r in result.records]
    windows = transition_windows(result.records)
    camera = camera_metrics(times, angles, windows)
    if result.exact:  # the emulated camera's own angles: telemetry quantization would swamp 80 Hz jerk
        ticks = camera_metrics([e[0] for e in result.exact], [(e[1], e[2]) for e in result.exact], windows)
    else:
        ticks = camera_metrics(
            [sample.t for sample, _ in result.ticks],
            [(sample.imu_angles[2], sample.imu_angles[1]) for sample, _ in result.ticks],
            windows,
        )
    document: dict[str, Any] = {
        "actors": {actor: asdict(actor_metrics(result.records, actor)) for actor in actors},
        "camera": asdict(camera),
        "camera_ticks": asdict(ticks),
        "frames": len(result.records),
        "note": METRICS_NOTE,
    }
    document.update(extra or {})
    return document


def write_json(path: Path, document: dict[str, Any]) -> Path:
    """Write `document` as indented JSON, atomically (a temporary file renamed over `path`)."""
    return write_json_atomic(path, document)


class TelemetryLog:
    """telemetry.jsonl: one line per gimbal tick (time, IMU and joint angles, gyro, the speed held),
    flushed as written; `write_new` appends the ticks not written yet."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._writer = JsonlWriter(path)

    @property
    def written(self) -> int:
        """Ticks written so far."""
        return self._writer.lines

    def write_new(self, ticks: Sequence[tuple[Telemetry, SpeedCommand]]) -> None:
        """Append ticks[written:]."""
        for sample, command in ticks[self._writer.lines :]:
            self._writer.write(
                {
                    "t": round(sample.t, 6),
                    "imu_angles": sample.imu_angles,
                    "joint_angles": sample.joint_angles,
                    "gyro": sample.gyro,
                    "command": [command.yaw_dps, command.pitch_dps, command.roll_dps],
                }
            )

    def close(self) -> None:
        """Close the file."""
        self._writer.close()


class FrameLog:
    """frames.jsonl: one JSON line per simulated frame with the observation, request and command, flushed
    as written."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._writer = JsonlWriter(path)

    def write(self, context: FrameContext) -> None:
        """Append this frame's line."""
        self._writer.write(
            {
                "frame": context.index,
                "t": round(context.t, 6),
                "crop": [context.view.x0, context.view.y0],
                "clamped": context.view.clamped,
                "behavior": context.behavior,
                "cue": context.cue,
                "request": context.request.kind,
                "targets": [
                    {"actor": tg.actor, "at": tg.at, "leniency": tg.leniency}
                    for tg in context.request.targets
                ],
                "actors": {
                    a: {"box": o.box, "state": o.state, "visible": o.visible}
                    for a, o in context.observation.actors.items()
                },
                "truth": context.truth,
                "command": [context.command.yaw_dps, context.command.pitch_dps, context.command.roll_dps],
                "zoom": getattr(context.debug, "zoom", 1.0),
            }
        )

    def close(self) -> None:
        """Close the file."""
        self._writer.close()
