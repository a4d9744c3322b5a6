"""A tiny closed-loop harness for controller tests: an ideal camera and a noisy walking actor."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from lookout.control.config import CameraIntrinsics, ControllerConfig
from lookout.control.controller import Controller
from lookout.control.request import ControlRequest, FramingTarget
from lookout.gimbal.interface import Telemetry
from lookout.observations import ActorObservation, FrameObservation

FRAME = (640, 360)
GUIDE = CameraIntrinsics(hfov_deg=53.0, vfov_deg=31.4)
ABLATIONS = ("none", "binary-weights", "standard")


@dataclass(frozen=True)
class LoopResult:
    """Per-frame truth and camera angles of one closed-loop run, and its summary figures."""

    screen: np.ndarray  # (n, 2) true screen position of the actor's tracked point
    visible: np.ndarray  # (n,) bool: tracker saw the actor
    angles: np.ndarray  # (n, 2) camera yaw, pitch at each frame (deg)
    speeds: np.ndarray  # (n, 2) commanded yaw, pitch speeds (deg/s)
    dt: float

    @property
    def in_frame_ratio(self) -> float:
        """Share of frames where the actor's tracked point lies inside the frame."""
        inside = np.all((self.screen >= 0.0) & (self.screen <= 1.0), axis=1)
        return float(inside.mean())

    @property
    def jerk_rms(self) -> float:
        """RMS of the camera's angular jerk (deg/s^3), third difference of the per-frame angles."""
        jerk = np.diff(self.angles, n=3, axis=0) / self.dt**3
        return float(np.sqrt((jerk**2).sum(axis=1).mean()))

    def framing_error_p95(self, at: tuple[float, float]) -> float:
        """95th percentile of the actor's distance from its required point, as a fraction of the diagonal."""
        dx = (self.screen[:, 0] - at[0]) * FRAME[0]
        dy = (self.screen[:, 1] - at[1]) * FRAME[1]
        return float(np.percentile(np.hypot(dx, dy), 95) / math.hypot(*FRAME))


def actor_world(t: float) -> tuple[float, float]:
    """Where the walking actor is (yaw, pitch in deg): strolls, stops, turns back, with a little sway."""
    yaw = 12.0 * math.sin(0.22 * t) + 1.5 * t
    pitch = 1.2 * math.sin(0.45 * t) + 0.3 * math.sin(1.7 * t)
    return yaw, pitch


def run_loop(
    ablation: str = "none",
    seed: int = 7,
    fps: float = 10.0,
    duration_s: float = 30.0,
    dropout: tuple[float, float] = (12.0, 14.5),
    noise: float = 0.006,
    at: tuple[float, float] = (0.5, 0.45),
    leniency: tuple[float, float] = (0.05, 0.05),
    walk: Callable[[float], tuple[float, float]] = actor_world,
    config: Mapping[str, object] | None = None,
) -> LoopResult:
    """Frame one actor with the given controller ablation (and `config` settings); the camera follows the
    command ideally."""
    rng = np.random.default_rng(seed)
    settings = {"ablation": ablation, "guide": GUIDE, **(config or {})}
    controller = Controller(ControllerConfig.model_validate(settings), seed=seed)
    request = ControlRequest(kind="frame", targets=(FramingTarget("a", at, leniency),), transition_s=1.0)
    dt = 1.0 / fps
    yaw, pitch = walk(0.0)
    yaw -= (at[0] - 0.5) * GUIDE.hfov_deg
    pitch -= (at[1] - 0.5) * GUIDE.vfov_deg
    screens, visibles, angles, speeds = [], [], [], []
    command = (0.0, 0.0)
    for k in range(int(duration_s * fps)):
        t = k * dt
        wy, wp = walk(t)
        sx = 0.5 + (wy - yaw) / GUIDE.hfov_deg
        sy = 0.5 + (wp - pitch) / GUIDE.vfov_deg
        visible = not dropout[0] <= t < dropout[1]
        actors = {}
        if visible:
            nx, ny = sx + rng.normal(0.0, noise), sy + rng.normal(0.0, noise)
            w, h = 0.03 * FRAME[0], 0.25 * FRAME[1]
            box = (nx * FRAME[0] - w / 2.0, ny * FRAME[1] - 0.2 * h, w, h)
            actors["a"] = ActorObservation("a", box, "tracked")
        else:
            actors["a"] = ActorObservation("a", None, "lost")
        telemetry = Telemetry(t, (0.0, pitch, yaw), (0.0, pitch, yaw))
        out = controller.update(t, request, FrameObservation(t, FRAME, actors), telemetry)
        command = (out.speed.yaw_dps, out.speed.pitch_dps)
        screens.append((sx, sy))
        visibles.append(visible)
        angles.append((yaw, pitch))
        speeds.append(command)
        yaw += command[0] * dt
        pitch += command[1] * dt
    return LoopResult(np.array(screens), np.array(visibles), np.array(angles), np.array(speeds), dt)


def main() -> None:
    """Print the harness figures (full, binary-weights and standard control) for docs/benchmarks.md."""
    at = (0.5, 0.45)
    for fps in (10.0, 30.0):
        for leniency in ((0.05, 0.05), (0.03, 0.03)):
            runs = {ab: run_loop(ab, fps=fps, leniency=leniency) for ab in ABLATIONS}
            std = runs["standard"]
            for ab, r in runs.items():
                p95 = r.framing_error_p95(at)
                print(
                    f"fps {fps:4.0f} leniency {leniency[0]:.2f} {ab:15s} jerk_rms {r.jerk_rms:8.1f} deg/s^3 "
                    f"({r.jerk_rms / std.jerk_rms:5.3f} x standard)  in_frame {r.in_frame_ratio:.3f}  "
                    f"framing_p95 {p95:.4f} ({p95 / std.framing_error_p95(at):.2f} x standard)"
                )


if __name__ == "__main__":
    main()
