"""What a simulator run did, told as it goes (progress, dropped frames) and at its end in words: who was
enrolled and when, how often each actor was tracked and inside its leniency ellipse by the tracker's own
account, the behavior changes and the cues that fired."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from lookout.observations import tracked_point
from lookout.sim.loop import FrameContext
from lookout.sim.metrics import in_leniency

log = logging.getLogger(__name__)

LOG_EVERY_S = 5.0


@dataclass
class ActorAccount:
    """One actor as the tracker saw it: enrolment, frames tracked, frames framed and inside the ellipse."""

    enrolled_frame: int | None = None
    enrolled_t: float | None = None
    frames: int = 0
    tracked: int = 0
    framed: int = 0
    inside: int = 0


@dataclass
class RunReport:
    """Counts over the frames of one run; `frame` once per frame, `drop` for each frame skipped."""

    label: str
    total: int | None
    fps: float
    frames: int = 0
    dropped: int = 0
    t: float = 0.0
    actors: dict[str, ActorAccount] = field(default_factory=dict)
    changes: list[tuple[float, str, str]] = field(default_factory=list)  # (t, cue that fired, behavior)
    _behavior: str | None = None
    _cue: str = ""

    def frame(self, context: FrameContext) -> None:
        """Count one frame."""
        self.frames += 1
        self.t = context.t
        size = (context.image.shape[1], context.image.shape[0])
        targets = {tg.actor: tg for tg in context.request.targets} if context.request.kind == "frame" else {}
        for actor in context.enrolled:
            account = self.actors.setdefault(actor, ActorAccount())
            if account.enrolled_frame is None:
                account.enrolled_frame, account.enrolled_t = context.index, context.t
            account.frames += 1
            seen = context.observation.actor(actor)
            if seen.state != "tracked" or seen.box is None:
                continue
            account.tracked += 1
            target = targets.get(actor)
            if target is not None:
                account.framed += 1
                account.inside += in_leniency(tracked_point(seen.box, size), target)
        if self._behavior is not None and context.behavior != self._behavior:
            self.changes.append((context.t, self._cue, context.behavior))
        self._behavior, self._cue = context.behavior, context.cue

    def drop(self) -> None:
        """Count a frame skipped because processing fell behind real time."""
        self.dropped += 1

    def as_dict(self) -> dict[str, Any]:
        """The report as JSON data (metrics.json's `summary`)."""
        return {
            "frames": self.frames,
            "dropped_frames": self.dropped,
            "actors": {
                a: {
                    "enrolled_frame": c.enrolled_frame,
                    "enrolled_t": c.enrolled_t,
                    "tracked_ratio": _ratio(c.tracked, c.frames),
                    "in_ellipse_ratio": _ratio(c.inside, c.framed),
                }
                for a, c in self.actors.items()
            },
            "behavior_changes": [{"t": t, "cue": cue, "behavior": b} for t, cue, b in self.changes],
            "note": "tracker's own account: tracked_ratio over the frames since enrolment, in_ellipse_ratio "
            "(tracked point inside the leniency ellipse) over the tracked frames framing the actor",
        }

    def lines(self) -> list[str]:
        """The run in words."""
        done = f"{self.frames} frames ({self.t:.1f} s)"
        if self.dropped:
            done += f", {self.dropped} dropped because processing fell behind real time"
        out = [f"{self.label}: {done}"]
        if not self.actors:
            out.append("  nobody was enrolled")
        for actor, c in self.actors.items():
            out.append(
                f"  {actor} enrolled at {c.enrolled_t:.1f} s (frame {c.enrolled_frame}); by the tracker's"
            )
            out.append(
                f"    account tracked in {_percent(c.tracked, c.frames)} of the frames since, inside the"
                f" ellipse in {_percent(c.inside, c.framed)} of those framing them"
            )
        if not self.changes:
            out.append("  no cue fired: the first behavior ran throughout")
        for t, cue, behavior in self.changes:
            out.append(f"  at {t:.1f} s the cue {cue!r} fired: {behavior}")
        return out


class ProgressLog:
    """Progress of a run: `show(report)` after each frame updates a terminal bar and logs a line every
    LOG_EVERY_S seconds (frames done, time left, dropped frames)."""

    def __init__(self, bar: Callable[[RunReport, float | None], None] | None = None) -> None:
        self._bar = bar
        self._start: float | None = None
        self._logged = 0.0

    def show(self, report: RunReport) -> None:
        """Update the bar; log a line when LOG_EVERY_S have passed."""
        now = time.monotonic()
        if self._start is None or report.frames == 1:
            self._start, self._logged = now, now
        left = self.seconds_left(report, now - self._start)
        if self._bar is not None:
            self._bar(report, left)
        if now - self._logged >= LOG_EVERY_S:
            self._logged = now
            total = f"/{report.total}" if report.total else ""
            eta = f", about {left:.0f} s left" if left is not None else ""
            log.info("%s: %d%s frames%s, %d dropped", report.label, report.frames, total, eta, report.dropped)

    @staticmethod
    def seconds_left(report: RunReport, elapsed: float) -> float | None:
        """Time left at the rate so far (None without a total)."""
        done = report.frames + report.dropped
        if not report.total or done == 0:
            return None
        return max(0.0, elapsed / done * (report.total - done))


def _ratio(part: int, whole: int) -> float | None:
    return part / whole if whole else None


def _percent(part: int, whole: int) -> str:
    return f"{100.0 * part / whole:.0f} %" if whole else "none"
