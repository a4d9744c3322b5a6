"""Per-actor control weights that ramp, continuously, on appearance, disappearance and behavior membership."""

from __future__ import annotations


def smoothstep(s: float) -> float:
    """3 s^2 - 2 s^3 on [0, 1]: a ramp with zero slope at both ends."""
    s = min(1.0, max(0.0, s))
    return s * s * (3.0 - 2.0 * s)


class WeightRamp:
    """A weight in [0, 1] whose phase moves linearly toward its target; the weight is smoothstep(phase).

    `binary` makes the weight jump straight to its target (the binary-weights ablation).
    """

    def __init__(self, binary: bool = False, weight: float = 0.0) -> None:
        self._binary = binary
        self._phase = min(1.0, max(0.0, weight))

    @property
    def weight(self) -> float:
        """The current weight."""
        return self._phase if self._binary else smoothstep(self._phase)

    def step(self, target_on: bool, ramp_s: float, dt: float) -> float:
        """Move toward 1 (`target_on`) or 0, crossing the whole range in `ramp_s` seconds."""
        goal = 1.0 if target_on else 0.0
        if self._binary or ramp_s <= 0.0:
            self._phase = goal
        else:
            delta = dt / ramp_s
            self._phase = min(goal, self._phase + delta) if target_on else max(goal, self._phase - delta)
        return self.weight
