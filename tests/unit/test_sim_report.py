"""The run report: enrolment time, the tracker's own tracked and in-ellipse shares, cues fired, drops."""

from __future__ import annotations

import numpy as np

from lookout.control.request import ControlRequest, FramingTarget
from lookout.gimbal.interface import SpeedCommand, Telemetry
from lookout.observations import ActorObservation, FrameObservation
from lookout.sim.camera import CropView
from lookout.sim.loop import FrameContext
from lookout.sim.report import ProgressLog, RunReport

IMAGE = np.zeros((100, 200, 3), np.uint8)
TARGET = FramingTarget("walker", (0.5, 0.5), (0.1, 0.1))


def _context(i: int, box: tuple[float, float, float, float] | None, behavior: str, cue: str) -> FrameContext:
    seen = {"walker": ActorObservation("walker", box, "tracked" if box else "lost")}
    return FrameContext(
        i, i / 10.0, IMAGE, CropView(0, 0), Telemetry(0.0, (0, 0, 0), (0, 0, 0)),
        FrameObservation(i / 10.0, (200, 100), seen), ControlRequest("frame", (TARGET,)), SpeedCommand(),
        None, behavior, cue, None, ("walker",) if i >= 2 else (),
    )  # fmt: skip


def test_the_report_counts_by_the_trackers_own_account() -> None:
    report = RunReport("full", total=10, fps=10.0)
    centred = (90.0, 40.0, 20.0, 50.0)  # tracked point (0.5, 0.5): inside the ellipse
    aside = (10.0, 40.0, 20.0, 50.0)  # (0.1, 0.5): outside
    frames = [centred, centred, centred, aside, None, centred]
    for i, box in enumerate(frames):
        report.frame(_context(i, box, "main 1/2: frame walker" if i < 4 else "main 2/2: hold", "2 seconds"))
    report.drop()
    summary = report.as_dict()
    walker = summary["actors"]["walker"]
    assert walker["enrolled_frame"] == 2
    assert walker["enrolled_t"] == 0.2
    assert walker["tracked_ratio"] == 3 / 4  # frames 2..5, lost on frame 4
    assert walker["in_ellipse_ratio"] == 2 / 3
    assert summary["behavior_changes"] == [{"t": 0.4, "cue": "2 seconds", "behavior": "main 2/2: hold"}]
    assert summary["dropped_frames"] == 1
    text = "\n".join(report.lines())
    assert "walker enrolled at 0.2 s (frame 2)" in text
    assert "75 %" in text
    assert "67 %" in text
    assert "the cue '2 seconds' fired: main 2/2: hold" in text
    assert "1 dropped" in text
    assert "-" not in text.replace("->", "")


def test_time_left_follows_the_rate_so_far() -> None:
    report = RunReport("full", total=100, fps=10.0)
    report.frames = 25
    assert ProgressLog.seconds_left(report, 10.0) == 30.0
    assert ProgressLog.seconds_left(RunReport("x", None, 10.0), 10.0) is None
