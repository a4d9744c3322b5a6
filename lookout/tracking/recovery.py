"""The track life cycle: tracked -> lost -> recovering -> tracked, with a dynamic recovery span."""

from __future__ import annotations

from dataclasses import dataclass

from lookout.observations import TrackState
from lookout.tracking.config import TIME_TOLERANCE_S, TrackerConfig


@dataclass(frozen=True, slots=True)
class TrackStatus:
    """Where one actor's track stands after an update; times are seconds of frame time, a frame farther
    than independent_s from the last counting as independent_s (`step`)."""

    state: TrackState = "tracked"
    unseen_s: float = 0.0
    """Time since the actor was last matched while tracked (0 while it is): how long it has coasted
    while still tracked, how long it has been gone while lost or recovering."""
    lost_s: float = 0.0
    """Time since the actor was last declared lost (0 in the update that lost it)."""
    span_s: float = 0.0
    """Time from the first to the latest match of the current recovery."""
    needed_s: float = 0.0
    """The span the current recovery needs (0 outside recovery)."""
    loose: bool = False
    """Whether a match of the current recovery passed only the loose appearance gates."""

    @property
    def coasting(self) -> bool:
        """Tracked, but not matched to a detection this update (held on a prediction or a look)."""
        return self.state == "tracked" and self.unseen_s > 0


def step(
    status: TrackStatus,
    matched: bool,
    config: TrackerConfig,
    dt: float,
    held: bool = False,
    loose: bool = False,
) -> TrackStatus:
    """The status after an update `dt` seconds after the previous one, in which the actor was (or was
    not) matched to a detection.

    A tracked actor missed by the detector stays tracked until it has been unmatched for longer than
    coast_s, or template_s while every miss is `held` (found by its look). A match while lost starts a
    recovery whose span is fixed then: recovery_short_s when lost for at most short_loss_s, else
    recovery_long_s. A miss in recovery loses the actor again; sequential matches spanning the needed
    time make it tracked.

    The life cycle weighs evidence: how long the detector has missed or matched the actor. Updates closer
    together than independent_s are not independent looks, so time counts there; farther apart, an update
    is one look and counts as independent_s (at 10 fps a coast of 3 looks lasts 3 frames, as tuned).
    """
    dt = min(dt, config.independent_s)
    if status.state == "tracked":
        if matched:
            return TrackStatus("tracked")
        unseen = status.unseen_s + dt
        if unseen <= (config.template_s if held else config.coast_s) + TIME_TOLERANCE_S:
            return TrackStatus("tracked", unseen_s=unseen)
        return TrackStatus("lost", unseen_s=unseen)
    unseen = status.unseen_s + dt
    if not matched:
        lost = status.lost_s + dt if status.state == "lost" else 0.0
        return TrackStatus("lost", unseen_s=unseen, lost_s=lost)
    if status.state == "lost":
        needed, span = config.recovery_span(status.unseen_s), 0.0
    else:
        needed, span = status.needed_s, status.span_s + dt
        loose = loose or status.loose
    if loose and config.recovery:
        needed = max(needed, config.loose_recovery_s)
    if span >= needed - TIME_TOLERANCE_S:
        return TrackStatus("tracked")
    return TrackStatus("recovering", unseen_s=unseen, span_s=span, needed_s=needed, loose=loose)
