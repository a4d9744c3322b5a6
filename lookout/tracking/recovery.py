"""The track life cycle: tracked -> lost -> recovering -> tracked, with a dynamic recovery length R."""

from __future__ import annotations

from dataclasses import dataclass

from lookout.observations import TrackState
from lookout.tracking.config import TrackerConfig


@dataclass(frozen=True, slots=True)
class TrackStatus:
    """Where one actor's track stands after an update."""

    state: TrackState = "tracked"
    lost_updates: int = 0
    """Updates since the actor was last tracked (0 while tracked)."""
    hits: int = 0
    """Sequential matches in the current recovery."""
    needed: int = 0
    """R of the current recovery (0 outside recovery)."""
    missed: int = 0
    """Updates in a row without a match while still tracked (coasting on the motion prior)."""
    loose: bool = False
    """Whether a match of the current recovery passed only the loose appearance gates."""


def step(
    status: TrackStatus, matched: bool, config: TrackerConfig, held: bool = False, loose: bool = False
) -> TrackStatus:
    """The status after one update in which the actor was (or was not) matched to a detection.

    A miss while tracked loses the actor once it has coasted coast_updates misses in a row, or
    template_updates when every miss was `held` (found by its look). A match while lost starts a
    recovery whose R is fixed then: recovery_short when lost for at most short_loss_updates updates,
    else recovery_long. A miss in recovery loses the actor again; R sequential matches make it tracked.
    """
    if status.state == "tracked":
        if matched:
            return TrackStatus("tracked")
        if status.missed < (config.template_updates if held else config.coast_updates):
            return TrackStatus("tracked", missed=status.missed + 1)
        return TrackStatus("lost", lost_updates=status.missed + 1)
    lost = status.lost_updates + 1
    if not matched:
        return TrackStatus("lost", lost_updates=lost)
    if status.state == "lost":
        needed, hits = config.recovery_length(status.lost_updates), 1
    else:
        needed, hits, loose = status.needed, status.hits + 1, loose or status.loose
    if loose and config.recovery:
        needed = max(needed, config.loose_recovery_length)
    if hits >= needed:
        return TrackStatus("tracked")
    return TrackStatus("recovering", lost_updates=lost, hits=hits, needed=needed, loose=loose)
