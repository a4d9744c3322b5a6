"""Every constant of the LookOut tracker, with the paper's behaviour as the default.

The paper gives no numbers for the thresholds. The appearance gates depend on the embedder, whose cosine
distances have different scales: APPEARANCE_GATES holds them per embedder kind, set from distances measured
on the shared footage and chosen by recall and wrong boxes (docs/benchmarks.md, Tracker pipeline).
recovery_continuity and frozen_enrollment are LookOut's (IMPROVEMENTS), not the paper's.

Every duration is in seconds of frame time (the frames' timestamps), never a count of updates, so the
tracker behaves the same at any frame rate from 1 / independent_s (TUNED_FPS) up; below it a frame is one
look and counts as independent_s, as the constants were tuned there too (the 10 fps take). The defaults
keep the behaviour tuned on the shared footage at TUNED_FPS, the rate of 8 of the 9 shared takes: a coast
of 3 updates there is coast_s 0.1 (docs/benchmarks.md, Time base).

The dataclass defaults are the paper's tracker. IMPROVEMENTS are LookOut's measured changes to it (docs/
benchmarks.md, Tracker pipeline): every variant but "paper" has them, and for_embedder (the product
default) is "full" with the embedder's gates.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Literal, get_args

from lookout.errors import ConfigError

History = Literal["managed", "last_l"]
IouReference = Literal["last", "predicted"]

ABLATIONS = ("full", "no_recovery", "faulty_encodings", "greedy_encodings", "simple_history")
"""The tracker variants of the paper's Table 2 ("full" is LookOut's whole tracker)."""

VARIANTS = (*ABLATIONS, "paper")
"""Every named tracker variant: Table 2's, plus "paper", the paper's tracker without IMPROVEMENTS."""

TUNED_FPS = 30.0
"""The frame rate at which the durations below equal the update counts they were tuned as (the rate of
the shared footage they were tuned on: OTB and TinyTLP are 30 fps)."""

TIME_TOLERANCE_S = 1e-6
"""Durations are compared with this slack, so 3 frame intervals of 0.1 s reach 0.3 s."""

IMPROVEMENTS: dict[str, object] = {
    "coast_s": 3 / TUNED_FPS,
    "iou_reference": "predicted",
    "template_s": 30 / TUNED_FPS,
    "loose_recovery_margin": 0.05,
    "loose_after_s": 4 / TUNED_FPS,
    "tracked_first": True,
    "recovery_continuity": True,
    "frozen_enrollment": True,
    "contrast_ratio": 0.9,
    "box_width_scale": 0.7,
}
"""LookOut's changes to the paper's tracker, each kept because it measured better on the shared footage:
coast through 0.1 s of missed detections, follow a look found by the template locator for up to 1 s,
measure IoU against the Kalman prediction, recover an actor lost for more than 0.13 s whose look
has drifted a little when no look-alike is beside it (over a longer recovery), assign tracked
actors before lost ones (tuned as 3 updates, 30, 4 at TUNED_FPS), chain a recovery's matches, keep the
enrollment encodings out of the gallery's thinning, and take a detection that continues a companion's
anonymous track only when its distance to the actor's gallery is at most 0.9 times that to the
companion's looks (chosen leave-one-out on the 30 fps reading, docs/benchmarks.md "Identity by contrast"),
and report a box 0.7 times the detector's width (tiny-YOLO's person boxes are 1.2-1.5 times wider than
a tight box; chosen leave-one-out, docs/benchmarks.md "Nine single-target takes: box width")."""


APPEARANCE_GATES: dict[str, tuple[float, float]] = {
    "histogram": (0.10, 0.15),
    "cnn": (0.28, 0.33),
    "fused": (0.25, 0.30),
}
"""(max_min_appearance_cost, max_avg_appearance_cost) per embedder kind (vision embedders' `kind`).

Lowest cosine distance to earlier encodings of the same person, 5/50/95 % over the five single-target
sequences: histogram 0.01-0.02 / 0.02-0.05 / 0.06-0.11, cnn 0.08-0.18 / 0.21-0.29 / 0.29-0.43,
fused 0.06-0.11 / 0.14-0.17 / 0.19-0.25; other people 5 %: histogram 0.06-0.27, cnn 0.27-0.47,
fused 0.19-0.39.
"""


DURATIONS = (
    "gallery_interval_s",
    "short_loss_s",
    "recovery_short_s",
    "recovery_long_s",
    "recovery_wait_s",
    "loose_recovery_s",
    "loose_after_s",
    "coast_s",
    "template_s",
    "bystander_hold_s",
    "bystander_look_s",
    "independent_s",
)
"""The TrackerConfig fields that are durations in seconds."""


@dataclass(frozen=True, slots=True)
class TrackerConfig:
    """Tracker constants; costs are 1 - IoU and cosine distances (1 - cosine similarity)."""

    tau_overlap: float = 0.95
    """A detection whose IoU cost to a track's box is below this competes for it spatially (IoU > 0.05)."""
    max_iou_cost: float = 0.7
    """Gate: a tracked actor and a detection with IoU cost above this are incompatible (IoU < 0.3)."""
    max_min_appearance_cost: float = 0.10
    """Gate: incompatible when the lowest cosine distance to the gallery exceeds this."""
    max_avg_appearance_cost: float = 0.15
    """Gate: incompatible when the average of the N lowest cosine distances exceeds this."""
    isolated_max_avg_appearance_cost: float = 2.0
    """Gate for an uncrowded tracked actor, whose cost is IoU only: incompatible when the average
    appearance cost exceeds this (2.0, the largest cosine distance, is off: the paper)."""
    n_lowest: int = 5
    """N: how many of the lowest gallery distances are averaged."""
    gallery_size: int = 200
    """L_k: the live bank is randomly thinned back to this many encodings."""
    thin_margin: float = 0.10
    """Thin when the live bank is this fraction larger than L_k (the paper's 10 %)."""
    distinct_cost: float = 0.05
    """An encoding joins the gallery only if its cosine distance to every stored one exceeds this."""
    gallery_interval_s: float = 0.0
    """Offer the matched encoding to the gallery when at least this long has passed since the last offer
    (0: every uncrowded tracked update; a repeated frame's encoding is no distinct one anyway)."""
    short_loss_s: float = 4 / TUNED_FPS
    """A loss of at most this long (from the last match to the last miss) is short (4 updates)."""
    recovery_short_s: float = 1 / TUNED_FPS
    """After a short loss, the sequential matches of a recovery must span this long before the actor is
    tracked again: the paper's R = 2 matches at TUNED_FPS. A time span, not a count of matches, because
    two matches of two near-identical frames 1/60 s apart are hardly more evidence than one."""
    recovery_long_s: float = 3 / TUNED_FPS
    """The same after a long loss (R = 4 at TUNED_FPS)."""
    recovery_wait_s: float = 1 / 30
    """A lost actor is matched again only from this long after it was lost (one frame at 30 fps, so no
    change at 30 fps and below: at a higher rate the next frames show nearly the scene it was lost in)."""
    recovery_continuity: bool = False
    """True: the matches of a recovery must chain (each within the IoU gate of the previous one)."""
    frozen_enrollment: bool = False
    """True: the enrollment encodings are never thinned out of the gallery (False: they are sampled with
    the rest, the paper)."""
    contrast_ratio: float = 0.0
    """Contrast test (0: off, the paper): a detection that continues the anonymous track of a companion
    (someone seen apart from the actor while it was tracked) may be the actor only if its lowest distance
    to the actor's gallery is at most this times its lowest distance to that companion's looks."""
    bystander_count: int = 3
    """While an actor is tracked on a detection, the looks of this many companions nearest to it are
    taken (embedding budget; a companion without a look is never taken for the actor)..."""
    bystander_look_s: float = 0.5
    """...each at most once in this long (a person's look changes slowly; embeddings are not free)."""
    reachable_contests_only: bool = True
    """True: the contrast test embeds a companion's detection only for an actor that could take it (a
    lost one, or a tracked one within its IoU gate); False: for every actor it is a companion of. The
    same associations either way (a tracked actor's pair beyond its gate is gated), fewer crops."""
    batch_looks: bool = True
    """True: the encodings an update keeps (gallery offers, companions' looks) are embedded in one call;
    False: one call per actor (the same encodings up to the embedder's rounding, more calls)."""
    bystander_min_iou: float = 0.3
    """A detection continues an anonymous track when their IoU is at least this."""
    bystander_hold_s: float = 0.5
    """An anonymous track unseen for longer than this ends (set in seconds, by reason: a short occlusion)."""
    camera_motion: bool = False
    """True: predictions move with the camera (estimated from the frames) before association (False: the
    paper, boxes predicted as if the camera stood still)."""
    tracked_first: bool = False
    """True: tracked actors are assigned first, lost and recovering ones only the detections left (False:
    one assignment for all, the paper, where a lost actor's appearance-only cost can take a tracked
    actor's detection)."""
    loose_recovery_margin: float = 0.0
    """Added to both appearance gates for a lost or recovering actor (0: the strict gates only)..."""
    loose_recovery_s: float = 7 / TUNED_FPS
    """...and the span of a recovery in which any match needed that margin (R = 8 at TUNED_FPS)..."""
    loose_after_s: float = 0.0
    """...for an actor lost for more than this long (0: any lost or recovering actor)."""
    coast_s: float = 0.0
    """A tracked actor missed by the detector stays tracked on its predicted box until it has been
    unmatched for longer than this (0: lost at the first miss, the paper)."""
    template_s: float = 0.0
    """A tracked actor missed by the detector but found by its look (the pipeline's template locator)
    stays tracked on that box until it has been unmatched for longer than this (0: never)."""
    min_identity_margin: float = 0.0
    """A tracked actor matched with an identity margin below this is marked uncertain (its observation's
    `uncertain`): the tracker follows the box but control, cues and its gallery do not use it (0: never).
    The margin is the dynamic cost of the actor's next-best
    candidate detection minus its match's (costs.assignment_margins)."""
    box_width_scale: float = 1.0
    """The reported box is this times the smoothed detector box's width, about its centre (1: the
    detector's box, the paper). Association, smoothing and regions use the detector's box; control reads
    the box's centre x, top and height only, so this changes what is drawn and scored, not what is
    followed."""
    iou_reference: IouReference = "last"
    """What a tracked actor's IoU cost is measured against: its "last" detection (the paper) or its
    Kalman-"predicted" box for this update."""
    recovery: bool = True
    """False is the "No Recovery" ablation: one match of a lost actor makes it tracked (R = 1)."""
    uncrowded_encodings_only: bool = True
    """False is the "Faulty Encodings" ablation: encodings of crowded detections join the gallery."""
    distinct_encodings: bool = True
    """False is the "Greedy Encodings" ablation: every offered encoding joins the gallery."""
    history: History = "managed"
    """"last_l" is the "Simple History" ablation: the gallery keeps the last L_k encodings only."""
    smooth_process_noise: float = TUNED_FPS**3
    """Kalman process noise on box centre and size: white-acceleration density (px^2/s^3), the speed
    variance added per second, the same at any rate; 27000 is the tuned 1 px per update at TUNED_FPS
    (smoothing.py)."""
    smooth_measurement_noise: float = 16.0
    """Kalman measurement noise: the variance of one detector box's centre and size (px^2; the tuned 4 px
    std), the same at any rate up to 1 / independent_s (smoothing.py)."""
    independent_s: float = 1 / TUNED_FPS
    """Frames closer together than this are not independent looks (the person and the image barely
    changed): above that rate a box's variance grows as this over the interval and the life cycle runs on
    frame time; below it, a frame is one look, as on the 30 fps takes the constants were tuned on
    (recovery.step)."""
    roi_scale: float = 1.5
    """Side of a region of interest in box heights (as VisionSettings.roi_scale, measured by vision)."""
    roi_growth: float = 0.25 * TUNED_FPS
    """A lost actor's region widens by this fraction of its side per second lost (0.25 per update)..."""
    roi_max_growth: float = 2.0
    """...up to this factor: a wider crop is shrunk so much that small people vanish (measured)."""
    seed: int = 0
    """Seed of the random gallery thinning."""

    def __post_init__(self) -> None:
        problems: list[str] = []
        for name in ("tau_overlap", "max_iou_cost", "bystander_min_iou"):
            if not 0.0 < getattr(self, name) <= 1.0:
                problems.append(f"{name} must be in (0, 1]")
        appearance_fields = ("max_min_appearance_cost", "max_avg_appearance_cost", "distinct_cost")
        for name in (*appearance_fields, "isolated_max_avg_appearance_cost"):
            if not 0.0 <= getattr(self, name) <= 2.0:
                problems.append(f"{name} must be in [0, 2]")
        for name in ("n_lowest", "gallery_size"):
            if getattr(self, name) < 1:
                problems.append(f"{name} must be at least 1")
        for name in DURATIONS:
            if not getattr(self, name) >= 0:
                problems.append(f"{name} must be at least 0 seconds")
        if self.iou_reference not in get_args(IouReference):
            problems.append(f"iou_reference must be 'last' or 'predicted', not {self.iou_reference!r}")
        if self.bystander_count < 0:
            problems.append("bystander_count must be at least 0")
        nonnegative = (
            "thin_margin",
            "loose_recovery_margin",
            "smooth_process_noise",
            "contrast_ratio",
            "min_identity_margin",
        )
        for name in (*nonnegative, "roi_growth"):
            if getattr(self, name) < 0:
                problems.append(f"{name} must not be negative")
        if not self.smooth_measurement_noise > 0:
            problems.append("smooth_measurement_noise must be positive")
        if not 0.0 < self.box_width_scale <= 2.0:
            problems.append("box_width_scale must be in (0, 2]")
        if self.roi_scale <= 0:
            problems.append("roi_scale must be positive")
        if self.roi_max_growth < 1:
            problems.append("roi_max_growth must be at least 1")
        if self.history not in get_args(History):
            problems.append(f"history must be 'managed' or 'last_l', not {self.history!r}")
        if problems:
            raise ConfigError("invalid tracker config: " + "; ".join(problems))

    @classmethod
    def for_embedder(cls, kind: str, **overrides: object) -> TrackerConfig:
        """The default config with the appearance gates measured for embedder `kind`."""
        return cls.ablated("full", **{**appearance_gates(kind), **overrides})

    @classmethod
    def ablated(cls, name: str, **overrides: object) -> TrackerConfig:
        """LookOut's tracker with one Table 2 ablation switched on, or the paper's (`name` in VARIANTS)."""
        switches: dict[str, dict[str, object]] = {
            "full": IMPROVEMENTS,
            "paper": {},
            "no_recovery": {**IMPROVEMENTS, "recovery": False},
            "faulty_encodings": {**IMPROVEMENTS, "uncrowded_encodings_only": False},
            "greedy_encodings": {**IMPROVEMENTS, "distinct_encodings": False},
            "simple_history": {**IMPROVEMENTS, "history": "last_l"},
        }
        if name not in switches:
            raise ConfigError(f"unknown tracker variant {name!r}; choose one of {', '.join(VARIANTS)}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ConfigError(f"unknown tracker config field(s): {', '.join(unknown)}")
        return replace(cls(), **{**switches[name], **overrides})  # type: ignore[arg-type]

    def recovery_span(self, lost_s: float) -> float:
        """How long the matches of a recovery must span for an actor lost for `lost_s` seconds (0, one
        match, when recovery is off)."""
        if not self.recovery:
            return 0.0
        short = lost_s <= self.short_loss_s + TIME_TOLERANCE_S
        return self.recovery_short_s if short else self.recovery_long_s


def appearance_gates(kind: str) -> dict[str, float]:
    """The appearance gate fields of TrackerConfig for embedder `kind`; ConfigError if none is measured."""
    if kind not in APPEARANCE_GATES:
        raise ConfigError(f"no appearance gates for embedder {kind!r}; known: {', '.join(APPEARANCE_GATES)}")
    lowest, average = APPEARANCE_GATES[kind]
    return {"max_min_appearance_cost": lowest, "max_avg_appearance_cost": average}
