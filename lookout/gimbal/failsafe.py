"""The fail-safe's bounds: what no setting may switch off (board timeout, heartbeats between processes)."""

from __future__ import annotations

BOARD_TIMEOUT_MIN_MS = 50
"""The shortest board-side CONTROL timeout: a few control periods, so jitter does not stop the gimbal."""
BOARD_TIMEOUT_MAX_MS = 250
"""The longest: with the host and its control process both gone, the board stops itself within this."""
BOARD_TIMEOUT_PERIODS = 3.0
"""The board timeout must span at least this many control periods."""
HEARTBEAT_MAX_S = 0.25
"""The longest either process may go without the other's heartbeat before it stops the gimbal."""
CHECK_ALLOWANCE_PERIODS = 2.0
"""A heartbeat check charges the watched loop at most this many of the checker's own periods per check."""


def board_timeout_problem(timeout_ms: int, control_hz: float) -> str | None:
    """Why `timeout_ms` cannot be the board's CONTROL timeout at `control_hz`, or None when it can."""
    if timeout_ms <= 0:
        return (
            f"{timeout_ms} would switch off the board's own CONTROL timeout; it cannot be switched off: it is"
            " the last fail-safe, the only thing that stops the gimbal when LookOut and its control process"
            f" are both gone (killed or hung); use {BOARD_TIMEOUT_MIN_MS}-{BOARD_TIMEOUT_MAX_MS} ms"
        )
    if timeout_ms > BOARD_TIMEOUT_MAX_MS:
        return (
            f"{timeout_ms} ms would leave the gimbal turning that long after LookOut and its control process"
            f" are gone; at most {BOARD_TIMEOUT_MAX_MS} ms"
        )
    if timeout_ms < BOARD_TIMEOUT_MIN_MS:
        least = BOARD_TIMEOUT_MIN_MS
        return f"{timeout_ms} ms is too short for the control loop to keep to; at least {least} ms"
    shortest = BOARD_TIMEOUT_PERIODS * 1000.0 / control_hz
    if timeout_ms < shortest:
        return (
            f"{timeout_ms} ms is under {BOARD_TIMEOUT_PERIODS:g} control periods at {control_hz:g} Hz"
            f" ({shortest:.0f} ms): raise it or control_hz"
        )
    return None


def heartbeat_problem(name: str, timeout_s: float) -> str | None:
    """Why `timeout_s` cannot be the heartbeat timeout `name`, or None when it can."""
    if not 0.0 < timeout_s <= HEARTBEAT_MAX_S:
        return f"{name} must be in (0, {HEARTBEAT_MAX_S:g}] s (it cannot be switched off), got {timeout_s:g}"
    return None


class AwakeSilence:
    """How long a watched loop has gone without a heartbeat, counted only over time its checker was awake.

    A check that comes more than `allowance_s` after the previous one means the checker itself was not
    running for the excess (the whole process paused, or the machine starved it), so the watched loop
    probably was not either: that excess is not charged to it, which gives it a fresh chance once both
    run again. A loop that stays silent while the checker runs is charged in full.
    """

    def __init__(self, start: float, allowance_s: float) -> None:
        self.allowance_s = allowance_s
        self._checked = start
        self._beat = 0.0
        self.silent_s = 0.0

    def check(self, now: float, beat: float) -> float:
        """The charged silence at `now`, given the watched loop's latest beat time (0 = never beat)."""
        awake = min(max(now - self._checked, 0.0), self.allowance_s)
        self._checked = now
        if beat > self._beat:  # it beat since the last check: only the awake time after that beat counts
            self._beat = beat
            self.silent_s = min(max(now - beat, 0.0), awake)
        else:
            self.silent_s += awake
        return self.silent_s
