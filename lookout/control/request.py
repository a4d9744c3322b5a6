"""What a behavior asks of the controller at one instant: the contract between behaviors and control."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

RequestKind = Literal["frame", "pan", "bank", "hold"]


@dataclass(frozen=True, slots=True)
class FramingTarget:
    """Frame `actor` with its tracked point at required point `at`, lenient within radii `leniency`.

    Both are fractions of the star camera's frame at the request's zoom (x right, y down), as the script
    gives them; the controller maps them into the guide camera's frame with S_z. Leniency is (r_x, r_y).
    """

    actor: str
    at: tuple[float, float]
    leniency: tuple[float, float] = (0.05, 0.05)


@dataclass(frozen=True, slots=True)
class PanMotion:
    """Turn the camera by (yaw_deg, pitch_deg) from where the step began, at `speed_dps`."""

    yaw_deg: float
    pitch_deg: float
    speed_dps: float


@dataclass(frozen=True, slots=True)
class ControlRequest:
    """The controller's instruction for now: framing targets, or a pan, bank or hold motion."""

    kind: RequestKind
    targets: tuple[FramingTarget, ...] = ()
    pan: PanMotion | None = None
    bank_gain: float = 0.0
    zoom: float = 1.0
    shake: float = 0.0
    transition_s: float = 1.0
    zoom_height: float | None = None  # automatic zoom: the framed actors this tall in the star frame


def is_new_behavior(previous: ControlRequest | None, request: ControlRequest) -> bool:
    """True when `request` cannot be the same behavior as `previous` (a path only moves its points)."""
    if previous is None:
        return True
    return (
        previous.kind != request.kind
        or [t.actor for t in previous.targets] != [t.actor for t in request.targets]
        or (previous.zoom, previous.zoom_height, previous.shake, previous.bank_gain, previous.transition_s)
        != (request.zoom, request.zoom_height, request.shake, request.bank_gain, request.transition_s)
        or previous.pan != request.pan
    )
