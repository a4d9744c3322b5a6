"""The LookOut tracker: enrolled actors only, dynamic cost, Hungarian assignment, recovery, galleries."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from lookout.errors import DataError
from lookout.observations import ActorObservation, Box, Detection, clip_box
from lookout.tracking import costs
from lookout.tracking.config import TIME_TOLERANCE_S, TrackerConfig
from lookout.tracking.contrast import Bystander, Bystanders, nearest
from lookout.tracking.embeddings import EmbeddingSource, LazyEmbeddings
from lookout.tracking.gallery import Gallery
from lookout.tracking.motion import Affine, warp_box
from lookout.tracking.recovery import TrackStatus, step
from lookout.tracking.smoothing import BoxSmoother
from lookout.vision.roi import plan_rois

LocateFn = Callable[[str, Box], Box | None]
"""Where an actor the detector missed is, found by its look near its predicted box, or None."""


@dataclass(slots=True)
class _Track:
    actor: str
    kind: str
    gallery: Gallery
    status: TrackStatus
    last_box: Box
    smoother: BoxSmoother
    t: float
    """The time of the track's latest update (its enrollment time before any)."""
    extending: bool = False
    offered_at: float | None = None
    margin: float | None = None
    """Contrast of the last match that continued a companion's track: 1 - own distance / companion's."""


class Tracker:
    """Tracks enrolled actors through per-frame detections; everything else is a distractor."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        self._rng = np.random.default_rng(self.config.seed)
        self._tracks: dict[str, _Track] = {}
        self._now: float | None = None
        self._interval = 0.0
        self._bystanders = Bystanders(self.config.bystander_min_iou, self.config.bystander_hold_s)
        self.embedded_last_update = 0
        """How many detections the last update embedded (for benchmarks)."""

    @property
    def actors(self) -> tuple[str, ...]:
        """Enrolled actor ids, in enrollment order."""
        return tuple(self._tracks)

    @property
    def now(self) -> float | None:
        """The frame time (seconds) of the latest update, None before any."""
        return self._now

    def enroll(
        self, actor: str, box: Box, encodings: npt.ArrayLike, kind: str = "person", t: float | None = None
    ) -> None:
        """Enroll `actor` at `box` with one or more appearance encodings of it; it is tracked at once.

        `t` is the time of the frame it was enrolled from (default: the latest update's, else 0); an
        update of an earlier frame (one still in the pipeline) leaves its track as it is."""
        if actor in self._tracks:
            raise DataError(f"actor {actor!r} is already enrolled")
        if box[2] <= 0 or box[3] <= 0:
            raise DataError(f"enrollment box of {actor!r} has no area: {box}")
        cfg = self.config
        if t is not None and not np.isfinite(t):
            raise DataError(f"enrollment time must be a finite number of seconds, got {t}")
        now = t if t is not None else (self._now if self._now is not None else 0.0)
        self._tracks[actor] = _Track(
            actor=actor,
            kind=kind,
            gallery=Gallery(encodings, cfg, self._rng),
            status=TrackStatus(),
            last_box=box,
            smoother=BoxSmoother.from_config(box, now, cfg),
            t=now,
        )

    def set_extended_enrollment(self, actor: str, on: bool) -> None:
        """While on, distinct encodings of the tracked actor join its frozen enrollment set."""
        self._track(actor).extending = on

    def status(self, actor: str) -> TrackStatus:
        """The life-cycle status of `actor`."""
        return self._track(actor).status

    def last_detection(self, actor: str) -> Box:
        """The box of the last detection matched to `actor` (its enrollment box before any)."""
        return self._track(actor).last_box

    def gallery(self, actor: str) -> Gallery:
        """The appearance gallery of `actor`."""
        return self._track(actor).gallery

    def margin(self, actor: str) -> float | None:
        """How clearly the last detection matched to `actor` was it rather than the companion whose track
        that detection continued: 1 - (distance to its gallery) / (distance to the companion's looks);
        None when its last match continued no companion's track (or the contrast test is off)."""
        return self._track(actor).margin

    def update(
        self,
        detections: Sequence[Detection],
        embeddings: EmbeddingSource,
        frame_size: tuple[int, int],
        locate: LocateFn | None = None,
        *,
        t: float,
        motion: Affine | None = None,
    ) -> dict[str, ActorObservation]:
        """Associate the detections of the frame taken at time `t` (seconds, after the previous update's)
        with the enrolled actors; one observation per actor.

        A tracked actor left unmatched coasts on its predicted box, or on the box `locate` finds.
        `motion` (2 x 3, the camera's from the last frame to this one) moves every prediction first."""
        if not np.isfinite(t):
            raise DataError(f"frame time must be a finite number of seconds, got {t}")
        if self._now is not None and t <= self._now:
            raise DataError(f"frame time {t} s is not after the previous update's {self._now} s")
        enrolled = max((k.t for k in self._tracks.values()), default=t)
        previous = self._now if self._now is not None else enrolled
        if previous < t:
            self._interval = t - previous
        self._now = t
        if motion is not None:
            self._follow_camera(motion)
        tracks = list(self._tracks.values())
        m = len(detections)
        lazy = LazyEmbeddings(embeddings, m)
        boxes = np.array([d.box for d in detections], dtype=np.float64).reshape(-1, 4)
        kinds = {t.kind for t in tracks}
        people = np.array([d.label in kinds for d in detections], dtype=np.bool_)
        claims = self._bystanders.claims(boxes, people, t) if self.config.contrast_ratio > 0 else {}
        matches: dict[int, int] = {}
        crowded = np.zeros(len(tracks), dtype=np.bool_)
        loose: set[int] = set()
        doubtful: set[int] = set()
        if tracks and m:
            matches, crowded, loose, doubtful = self._associate(tracks, detections, lazy, t, claims)
        cfg = self.config
        out: dict[str, ActorObservation] = {}
        offers: list[tuple[_Track, int]] = []
        for i, track in enumerate(tracks):
            j = matches.get(i)
            before = track.status
            found = None
            if j is None and before.state == "tracked" and locate is not None and cfg.template_s:
                found = locate(track.actor, track.smoother.predicted(t))
            dt = max(t - track.t, 0.0)
            track.t = max(track.t, t)
            track.status = step(before, j is not None, cfg, dt, held=found is not None, loose=i in loose)
            if j is None:
                if track.status.state != "tracked":
                    out[track.actor] = ActorObservation(track.actor, None, track.status.state)
                    continue
                # Held by its predicted box or by its look: the identity carries on, but control and
                # cues see only detector boxes (template and coasting boxes made the camera jerk).
                box = track.smoother.update(found, t) if found is not None else track.smoother.coast(t)
                out[track.actor] = ActorObservation(
                    track.actor, self._reported(box, frame_size), "tracked", measured=False
                )
                continue
            det_box = detections[j].box
            if before.state == "lost":
                track.smoother = BoxSmoother.from_config(det_box, t, cfg)
                smoothed = track.smoother.box
            else:
                smoothed = track.smoother.update(det_box, t)
            track.last_box = det_box
            unsure = i in doubtful
            normal = before.state == "tracked" and track.status.state == "tracked" and not unsure
            if normal and (not crowded[i] or not cfg.uncrowded_encodings_only) and self._offer_due(track, t):
                offers.append((track, j))
            if track.status.state == "tracked":
                box = self._reported(smoothed, frame_size)
                out[track.actor] = ActorObservation(track.actor, box, "tracked", uncertain=unsure)
            else:
                out[track.actor] = ActorObservation(track.actor, None, track.status.state)
        looks: list[list[tuple[Bystander, int]]] = []
        if cfg.contrast_ratio > 0:
            taken = {j: tracks[i].actor for i, j in matches.items()}
            self._bystanders.update(boxes, people, claims, taken, t)
            looks = self._learn_companions(tracks, matches, boxes, t)
        self._keep_looks(offers, looks, lazy, t)
        self.embedded_last_update = lazy.computed
        return out

    def _keep_looks(
        self,
        offers: list[tuple[_Track, int]],
        looks: list[list[tuple[Bystander, int]]],
        lazy: LazyEmbeddings,
        now: float,
    ) -> None:
        """Offer each (actor, detection)'s encoding to its gallery, and remember each group of companions'
        looks; with batch_looks all of them are embedded in one call."""
        if self.config.batch_looks:
            lazy.get([j for _, j in offers] + [j for companions in looks for _, j in companions])
        for track, j in offers:
            if track.extending:
                track.gallery.extend_enrollment(lazy.get([j])[0])
            else:
                track.gallery.offer(lazy.get([j])[0])
        for companions in looks:
            rows = lazy.get([j for _, j in companions])
            for (bystander, _), row in zip(companions, rows, strict=True):
                bystander.remember(row, now)

    def _follow_camera(self, motion: Affine) -> None:
        for track in self._tracks.values():
            track.smoother.warp(motion)
            track.last_box = warp_box(track.last_box, motion)
        self._bystanders.warp(motion)

    def _learn_companions(
        self,
        tracks: list[_Track],
        matches: dict[int, int],
        boxes: npt.NDArray[np.float64],
        now: float,
    ) -> list[list[tuple[Bystander, int]]]:
        """Everyone seen apart from an actor tracked on a detection this update is its companion (not it);
        per such actor, the nearest bystander_count whose look is due, with their detections (the looks
        to keep). A box overlapping the actor's may hold a part of it (a split detection), so only boxes
        apart from it count."""
        cfg = self.config
        seen = self._bystanders.seen()
        out: list[list[tuple[Bystander, int]]] = []
        for i, track in enumerate(tracks):
            j = matches.get(i)
            if j is None or track.status.state != "tracked" or not seen:
                continue
            others = np.array([b.box for b in seen], dtype=np.float64)
            apart = costs.iou_matrix([boxes[j]], others)[0] <= 0.0
            everyone = [seen[k] for k in nearest(others, track.last_box, len(others)) if apart[k]]
            for bystander in everyone:
                bystander.beside.add(track.actor)
            due = [
                (b, b.detection)
                for b in everyone[: cfg.bystander_count]
                if b.detection is not None and self._due(b, now)
            ]
            for bystander, _ in due:
                bystander.looked_at = now  # taken for this actor: not again for the next one
            if due:
                out.append(due)
        return out

    def _due(self, bystander: Bystander, now: float) -> bool:
        """Whether a companion's look is to be taken again (never taken, or bystander_look_s ago)."""
        last = bystander.looked_at
        return last is None or now - last >= self.config.bystander_look_s - TIME_TOLERANCE_S

    def predicted_boxes(self) -> dict[str, Box]:
        """Where to look for each actor in the next frame (expected one frame interval after the latest):
        its predicted box while tracked, else its last box, enlarged by roi_growth per second lost."""
        out: dict[str, Box] = {}
        cfg = self.config
        for actor, track in self._tracks.items():
            status = track.status
            if status.state == "tracked":
                x, y, w, h = track.smoother.predicted(track.smoother.t + self._interval)
            else:
                x, y, w, h = track.last_box
            lost_s = status.unseen_s if status.state != "tracked" else 0.0
            grow = min(1.0 + cfg.roi_growth * lost_s, cfg.roi_max_growth)
            out[actor] = (x + w / 2 * (1 - grow), y + h / 2 * (1 - grow), w * grow, h * grow)
        return out

    def regions_of_interest(self, frame_size: tuple[int, int]) -> list[Box]:
        """Square detector regions around each actor's predicted box, overlapping ones merged."""
        return plan_rois(list(self.predicted_boxes().values()), frame_size, self.config.roi_scale)

    def _associate(
        self,
        tracks: list[_Track],
        detections: Sequence[Detection],
        lazy: LazyEmbeddings,
        now: float,
        claims: dict[int, int],
    ) -> tuple[dict[int, int], npt.NDArray[np.bool_], set[int], set[int]]:
        """(track -> detection, crowded tracks, tracks matched only within the loose gates, tracked
        tracks matched with an identity margin below min_identity_margin)."""
        cfg = self.config
        n, m = len(tracks), len(detections)
        det_boxes = np.array([d.box for d in detections], dtype=np.float64)
        iou_cost = 1.0 - costs.iou_matrix([self._reference_box(t, now) for t in tracks], det_boxes)
        tracked = np.array([t.status.state == "tracked" for t in tracks], dtype=np.bool_)
        labels = np.array([d.label for d in detections])
        allowed = np.stack([labels == t.kind for t in tracks])
        wait = cfg.recovery_wait_s - TIME_TOLERANCE_S
        waiting = [k.status.state == "lost" and k.status.lost_s + now - k.t < wait for k in tracks]
        allowed &= ~np.array(waiting, dtype=np.bool_)[:, None]  # just lost: no new evidence yet
        contested = self._contested(tracks, claims, m) & allowed
        if cfg.reachable_contests_only:  # a tracked actor's pair beyond the IoU gate is gated anyway
            contested &= ~tracked[:, None] | (iou_cost <= cfg.max_iou_cost)
        need = np.flatnonzero(costs.needs_embedding(iou_cost, tracked, allowed, cfg) | contested.any(axis=0))
        rows = costs.needs_costs(iou_cost, tracked, cfg) | contested.any(axis=1)
        min_cost = np.full((n, m), 2.0)
        avg_cost = np.full((n, m), 2.0)
        if need.size:
            queries = lazy.get([int(j) for j in need])
            for i in np.flatnonzero(rows).tolist():
                lo, avg = costs.appearance_costs(tracks[i].gallery.encodings, queries, cfg.n_lowest)
                min_cost[i, need], avg_cost[i, need] = lo, avg
        contrast = self._contrast(contested, claims, min_cost, lazy)
        floor = 1.0 - cfg.contrast_ratio if cfg.contrast_ratio > 0 else -np.inf
        recovering = np.array([t.status.state == "recovering" for t in tracks], dtype=np.bool_)
        lost_for = np.array([t.status.unseen_s for t in tracks])
        loose_ok = ~tracked & (lost_for > cfg.loose_after_s + TIME_TOLERANCE_S)
        inputs = costs.CostInputs(iou_cost, min_cost, avg_cost, tracked, recovering, allowed, loose_ok)

        def cost_among(free: npt.NDArray[np.bool_]) -> npt.NDArray[np.float64]:
            # A detection a tracked actor took is not a look-alike beside a lost actor's candidate.
            cost = costs.dynamic_cost(replace(inputs, allowed=allowed & free), cfg)
            return np.where(contrast < floor, costs.INCOMPATIBLE, cost)

        stages = [tracked, ~tracked] if cfg.tracked_first else [np.ones_like(tracked)]
        pairs = costs.assign_in_stages(cost_among, stages, m)
        for i, j in pairs:
            tracks[i].margin = float(contrast[i, j]) if contested[i, j] else None
        strict = costs.within_gates(min_cost, avg_cost, cfg)
        loose = {i for i, j in pairs if not tracked[i] and not strict[i, j]}
        doubtful: set[int] = set()
        if cfg.min_identity_margin > 0:
            margins = costs.assignment_margins(cost_among(np.ones(m, dtype=np.bool_)), pairs)
            doubtful = {i for i, j in pairs if tracked[i] and margins[i] < cfg.min_identity_margin}
        return dict(pairs), costs.crowded(iou_cost, cfg.tau_overlap), loose, doubtful

    def _contested(self, tracks: list[_Track], claims: dict[int, int], m: int) -> npt.NDArray[np.bool_]:
        """n x m: the detection continues the anonymous track of a companion of the actor."""
        out = np.zeros((len(tracks), m), dtype=np.bool_)
        for j, b in claims.items():
            beside = self._bystanders.tracks[b].beside
            for i, track in enumerate(tracks):
                out[i, j] = track.actor in beside
        return out

    def _contrast(
        self,
        contested: npt.NDArray[np.bool_],
        claims: dict[int, int],
        min_cost: npt.NDArray[np.float64],
        lazy: LazyEmbeddings,
    ) -> npt.NDArray[np.float64]:
        """n x m margins where a detection continues a companion's track: 1 - (lowest distance to the
        actor's gallery) / (lowest distance to the companion's looks), -inf for a companion whose look
        was never taken (seen beside the actor, so not it); +inf where no companion is involved."""
        out = np.full(contested.shape, np.inf)
        for i, j in zip(*np.nonzero(contested), strict=True):
            looks = self._bystanders.tracks[claims[int(j)]].looks
            if looks is None:
                out[i, j] = -np.inf
                continue
            companion = float(costs.appearance_costs(looks, lazy.get([int(j)]), 1)[0][0])
            out[i, j] = 1.0 - min_cost[i, j] / companion if companion > 0 else -np.inf
        return out

    def _reference_box(self, track: _Track, now: float) -> Box:
        """The box a track's IoU cost is measured against in the update at time `now`."""
        if track.status.state == "tracked" and (
            track.status.coasting or self.config.iou_reference == "predicted"
        ):
            return track.smoother.predicted(now)
        return track.last_box

    def _reported(self, box: Box, frame_size: tuple[int, int]) -> Box:
        """The box an observation reports for a smoothed detector box: box_width_scale of its width
        about its centre, clipped to the frame."""
        x, y, w, h = box
        narrowed = w * self.config.box_width_scale
        return clip_box((x + (w - narrowed) / 2.0, y, narrowed, h), frame_size)

    def _offer_due(self, track: _Track, now: float) -> bool:
        """Whether the actor's matched encoding is offered to its gallery now (always while extending its
        enrollment, else gallery_interval_s after the last offer); records the offer."""
        if track.extending:
            return True
        last = track.offered_at
        if last is None or now - last >= self.config.gallery_interval_s - TIME_TOLERANCE_S:
            track.offered_at = now
            return True
        return False

    def _track(self, actor: str) -> _Track:
        try:
            return self._tracks[actor]
        except KeyError:
            raise DataError(f"actor {actor!r} is not enrolled") from None
