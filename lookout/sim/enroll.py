"""Whom the simulator enrolls, and from what: `--enroll` boxes, the ground truth, else walking in."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from lookout.bench.metrics import iou
from lookout.errors import ConfigError
from lookout.observations import Box
from lookout.sim.camera import CropView, VirtualCamera
from lookout.sim.footage import WorldFrame
from lookout.vision.base import Detector, Frame

ENROLL_MIN_SCORE = 0.5
ENROLL_MIN_HEIGHT = 0.08
ENROLL_MARGIN = 0.02
CLAIMED_IOU = 0.3
"""A detection overlapping an enrolled actor's box this much is that actor, never a new one."""


@dataclass(frozen=True, slots=True)
class EnrollPlan:
    """Each script actor's source: a world box on the first frame, the ground truth, or walking in."""

    boxes: Mapping[str, Box]  # world pixels, on the first simulated frame
    truth_actor: str | None  # the actor the footage's annotation follows
    walk_in: tuple[tuple[str, str], ...]  # (actor, kind) enrolled when a fitting detection walks in


def plan_enrollment(
    actors: Sequence[tuple[str, str]], boxes: Mapping[str, Box], annotated: bool
) -> EnrollPlan:
    """Given boxes first; the ground truth (when annotated) for the first actor without one; the rest walk in.

    `actors` are the script's (id, kind) pairs in order; ConfigError for a box naming no script actor.
    """
    ids = [a for a, _ in actors]
    unknown = sorted(set(boxes) - set(ids))
    if unknown:
        raise ConfigError(f"--enroll names {', '.join(unknown)}, not actors of the script ({', '.join(ids)})")
    rest = [(a, kind) for a, kind in actors if a not in boxes]
    truth = rest[0][0] if annotated and rest else None
    return EnrollPlan(dict(boxes), truth, tuple((a, k) for a, k in rest if a != truth))


def unenrolled_error(missing: Sequence[str], plan: EnrollPlan) -> ConfigError:
    """The error for actors that were never enrolled over the whole footage."""
    kinds = dict(plan.walk_in)
    named = ", ".join(f"{a} ({kinds.get(a, 'given box')})" for a in missing)
    return ConfigError(
        f"never enrolled over the footage: {named}; no fitting detection walked in. "
        f"Give each a box on the first frame with --enroll ACTOR=X,Y,W,H (footage pixels)"
    )


class Enroller:
    """Per frame, the boxes (crop pixels) of actors to enroll now, by the plan."""

    def __init__(self, plan: EnrollPlan, camera: VirtualCamera, detector: Detector, first_index: int) -> None:
        self.plan = plan
        self._camera = camera
        self._detector = detector
        self._first = first_index

    def __call__(
        self, world: WorldFrame, crop: Frame, view: CropView, known: Mapping[str, Box | None]
    ) -> dict[str, Box]:
        """`known`: every actor enrolled so far with its latest tracked box (crop pixels) or None."""
        out: dict[str, Box] = {}
        if world.index == self._first:
            out.update({a: self._camera.world_to_crop(b, view) for a, b in self.plan.boxes.items()})
        truth = self.plan.truth_actor
        if truth is not None and truth not in known and world.truth is not None:
            out[truth] = self._camera.world_to_crop(world.truth, view)
        pending = [(a, k) for a, k in self.plan.walk_in if a not in known and a not in out]
        if pending:
            claimed = [b for b in (*known.values(), *out.values()) if b is not None]
            out.update(self._walk_in(pending, crop, claimed))
        return out

    def _walk_in(self, pending: Sequence[tuple[str, str]], crop: Frame, claimed: list[Box]) -> dict[str, Box]:
        """Each pending actor: the best-scoring unclaimed detection of its kind wholly inside the frame."""
        h, w = crop.shape[:2]
        found: dict[str, Box] = {}
        detections = sorted(self._detector.detect(crop), key=lambda d: -d.score)
        for actor, kind in pending:
            for det in detections:
                x, y, bw, bh = det.box
                inside = (
                    x > ENROLL_MARGIN * w
                    and y > ENROLL_MARGIN * h
                    and x + bw < (1 - ENROLL_MARGIN) * w
                    and y + bh < (1 - ENROLL_MARGIN) * h
                )
                fits = det.label == kind and det.score >= ENROLL_MIN_SCORE and bh >= ENROLL_MIN_HEIGHT * h
                if fits and inside and all(iou(det.box, b) < CLAIMED_IOU for b in claimed):
                    found[actor] = det.box
                    claimed.append(det.box)
                    break
        return found
