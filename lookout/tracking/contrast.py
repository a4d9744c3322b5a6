"""Identity by contrast: anonymous tracks of the people beside an actor, and what they look like.

Every person detection no actor takes continues or starts an anonymous track (IoU with its predicted
box, as SORT and ByteTrack keep tracks). While an actor is tracked on a detector box, the people seen
apart from it are certainly not it: their tracks are marked as its companions, and the nearest ones'
looks are kept. A detection that continues a companion's track is that companion unless its look says
otherwise, so an actor takes it only when it passes the contrast test: its distance to the actor's
gallery at most the config's ratio times its distance to the companion's own looks. A switch between
two boxes then needs evidence, where IoU alone (a companion walking into a hidden actor's place) or an
absolute appearance gate (a look-alike within it) would give none.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lookout.observations import Box
from lookout.tracking import costs
from lookout.tracking.config import TIME_TOLERANCE_S
from lookout.tracking.motion import warp_box, warp_vector

Encodings = npt.NDArray[np.float32]

LOOKS = 10
"""Encodings kept per anonymous track: its look over the last few seconds, not its whole history."""


@dataclass(slots=True)
class Bystander:
    """One anonymous track: its last box and when it was seen, its velocity (px/s), whom it was beside."""

    box: Box
    seen_at: float
    velocity: tuple[float, float] = (0.0, 0.0)
    beside: set[str] = field(default_factory=set)
    detection: int | None = None
    """Index of this update's detection it was matched to (None while unseen)."""
    looks: Encodings | None = None
    """Its latest encodings, taken while it was near a tracked actor (newest last)..."""
    looked_at: float | None = None
    """...the latest at this time."""

    def predicted(self, t: float) -> Box:
        """Where its box should be at time `t` (constant velocity)."""
        x, y, w, h = self.box
        dt = t - self.seen_at
        return (x + self.velocity[0] * dt, y + self.velocity[1] * dt, w, h)

    def remember(self, row: Encodings, t: float) -> None:
        """Add this person's encoding at time `t`, keeping the latest LOOKS."""
        self.looked_at = t
        rows = row[None, :] if self.looks is None else np.concatenate([self.looks, row[None, :]])
        self.looks = rows[-LOOKS:]


class Bystanders:
    """The anonymous tracks of one tracker, matched to the person detections no actor took."""

    def __init__(self, min_iou: float, hold_s: float) -> None:
        self.min_iou = min_iou
        self.hold_s = hold_s
        self.tracks: list[Bystander] = []

    def claims(
        self, boxes: npt.NDArray[np.float64], people: npt.NDArray[np.bool_], t: float
    ) -> dict[int, int]:
        """Detection index -> the anonymous track its box continues at time `t` (Hungarian on IoU above
        min_iou), among the `people` (detections of an actor's kind)."""
        if not self.tracks or not people.any():
            return {}
        iou = costs.iou_matrix([b.predicted(t) for b in self.tracks], boxes)
        cost = np.where((iou >= self.min_iou) & people[None, :], 1.0 - iou, costs.INCOMPATIBLE)
        return {j: i for i, j in costs.assign(cost)}

    def update(
        self,
        boxes: npt.NDArray[np.float64],
        people: npt.NDArray[np.bool_],
        claims: dict[int, int],
        taken: dict[int, str],
        t: float,
    ) -> None:
        """Move each track to the detection it claimed; a track whose detection an actor took (`taken`:
        detection -> actor) is that actor (dropped) unless it is that actor's companion: seen apart from
        it, so someone else, whose box the actor's now covers (held, unseen, so that the actor's next
        take of it needs the contrast test again); the `people` no track claimed and no actor took start
        tracks; a track unseen for longer than hold_s ends."""
        by_track = {i: j for j, i in claims.items()}
        kept: list[Bystander] = []
        for i, track in enumerate(self.tracks):
            j = by_track.get(i)
            if j is not None and j in taken:
                if taken[j] not in track.beside:
                    continue
                j = None
            if j is None:
                track.detection = None
                if t - track.seen_at <= self.hold_s + TIME_TOLERANCE_S:
                    kept.append(track)
                continue
            box = _box(boxes[j])
            dt = t - track.seen_at
            if dt > 0:
                x, y, w, h = track.box
                track.velocity = (
                    (box[0] + box[2] / 2.0 - x - w / 2.0) / dt,
                    (box[1] + box[3] / 2.0 - y - h / 2.0) / dt,
                )
            track.box, track.seen_at, track.detection = box, t, j
            kept.append(track)
        claimed = set(claims)
        kept += [
            Bystander(_box(boxes[j]), t, detection=j)
            for j in np.flatnonzero(people).tolist()
            if j not in claimed and j not in taken
        ]
        self.tracks = kept

    def warp(self, motion: npt.NDArray[np.float64]) -> None:
        """Move every track with the camera (`motion`: 2 x 3 affine from the last frame to this one)."""
        for track in self.tracks:
            track.box = warp_box(track.box, motion)
            track.velocity = warp_vector(track.velocity, motion)

    def seen(self) -> list[Bystander]:
        """The tracks matched to a detection this update (their `detection` set), in track order."""
        return [t for t in self.tracks if t.detection is not None]


def nearest(boxes: npt.NDArray[np.float64], box: Box, count: int) -> list[int]:
    """Indices of the `count` boxes whose centres are nearest to `box`'s centre."""
    if not len(boxes) or count <= 0:
        return []
    cx, cy = box[0] + box[2] / 2.0, box[1] + box[3] / 2.0
    d = np.hypot(boxes[:, 0] + boxes[:, 2] / 2.0 - cx, boxes[:, 1] + boxes[:, 3] / 2.0 - cy)
    return [int(k) for k in np.argsort(d, kind="stable")[:count]]


def _box(row: npt.NDArray[np.float64]) -> Box:
    return (float(row[0]), float(row[1]), float(row[2]), float(row[3]))
