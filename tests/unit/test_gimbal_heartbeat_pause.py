"""The host's heartbeat check does not blame the control loop for a pause it slept through (fake clock)."""

from __future__ import annotations

import asyncio
import math
import types

import pytest

from lookout.gimbal import control_runner
from lookout.gimbal.control_runner import ControlRunner
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.failsafe import AwakeSilence
from lookout.runtime.clock import MonotonicClock

BEAT_S = 0.0125  # the control loop's tick at 80 Hz
START = 100.0


class World:
    """Fake time for the monitor: whole-process pauses, a control loop that beats on its grid or hangs."""

    def __init__(
        self, runner: ControlRunner, pauses: list[tuple[float, float]], hang_at: float, end: float, lag: float
    ) -> None:
        self.runner, self.pauses, self.hang_at, self.end, self.lag = runner, pauses, hang_at, end, lag
        self.t = START
        runner._beat = START

    def monotonic(self) -> float:
        return self.t

    def _paused(self, t: float) -> bool:
        # The control loop gets going only 5 ms after a pause: the checker looks first.
        return any(a <= t < b + 0.005 for a, b in self.pauses)

    async def sleep(self, seconds: float) -> None:
        target = self.t + seconds + self.lag
        for a, b in self.pauses:
            if a <= target < b:
                target = b  # the checker was paused too: it wakes when the pause ends
        k = math.floor(self.t / BEAT_S) + 1
        while k * BEAT_S < target:  # the control loop's beats until the checker looks again
            at = k * BEAT_S
            if at < self.hang_at and not self._paused(at):
                self.runner._beat = at
            k += 1
        self.t = target
        if self.t >= self.end:
            self.runner.stopping = True


def run_monitor(
    monkeypatch: pytest.MonkeyPatch,
    pauses: list[tuple[float, float]],
    hang_at: float = math.inf,
    end: float = START + 3.0,
    lag: float = 0.0,
) -> tuple[list[tuple[str, str, bool]], World]:
    events: list[tuple[str, str, bool]] = []
    runner = ControlRunner(
        "unused",
        DriverConfig(loop="thread", rt_priority=None),
        MonotonicClock(),
        lambda cmd, payload: True,
        lambda kind, message, fatal: events.append((kind, message, fatal)),
        lambda: None,
    )
    world = World(runner, pauses, hang_at, end, lag)
    monkeypatch.setattr(control_runner, "time", types.SimpleNamespace(monotonic=world.monotonic))
    monkeypatch.setattr(control_runner, "asyncio", types.SimpleNamespace(sleep=world.sleep))
    asyncio.run(runner._monitor())
    return events, world


@pytest.mark.parametrize(
    "pauses",
    [
        [(START + 1.0, START + 1.3)],  # one 0.3 s pause of the whole process
        [(START + 1.0, START + 1.19)],  # a pause just under the timeout, so not seen as the checker's own
        [(START + 1.0, START + 1.15), (START + 1.151, START + 1.301)],  # two pauses; the loop missed the gap
    ],
)
def test_a_pause_of_the_whole_process_is_not_called_a_control_stall(
    monkeypatch: pytest.MonkeyPatch, pauses: list[tuple[float, float]]
) -> None:
    events, world = run_monitor(monkeypatch, pauses)
    assert not [e for e in events if e[0] == "fatal"], "the checker slept through the pause too"
    assert world.t >= world.end, "the monitor ran to the end"


@pytest.mark.parametrize("lag", [0.0, 0.06])  # an on-time checker, and one whose event loop lags 60 ms
def test_a_control_loop_silent_while_the_checker_runs_is_declared_stalled(
    monkeypatch: pytest.MonkeyPatch, lag: float
) -> None:
    hang = START + 1.0
    events, world = run_monitor(monkeypatch, [], hang_at=hang, end=START + 5.0, lag=lag)
    fatal = [e for e in events if e[0] == "fatal"]
    assert len(fatal) == 1
    assert "control thread stalled" in fatal[0][1]
    timeout = DriverConfig().control_timeout_s
    silent = world.t - world.runner._beat
    assert silent > timeout, "not before the timeout"
    # Each check charges at most two heartbeat periods, so a lagging checker takes a few more checks.
    assert silent < timeout * max(1.0, (0.02 + lag) / 0.04) + 2 * (0.02 + lag)


def test_a_control_loop_silent_after_a_pause_is_still_declared_stalled(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    events, world = run_monitor(monkeypatch, [(START + 1.0, START + 1.3)], hang_at=START + 1.0)
    assert [e[0] for e in events if e[2]] == ["fatal"]
    # The pause charged 40 ms: the loop gets most of a fresh timeout once both run again.
    assert START + 1.3 + 0.1 < world.t < START + 1.3 + 0.2


def test_awake_silence_charges_at_most_the_allowance_per_check_and_restarts_at_each_beat() -> None:
    watch = AwakeSilence(0.0, 0.025)  # the control process's check of the host: ticks of 12.5 ms
    assert watch.check(0.0125, 0.0) == pytest.approx(0.0125)
    assert watch.check(0.0250, 0.02) == pytest.approx(0.005)  # the host beat at 0.02
    assert watch.check(0.5250, 0.02) == pytest.approx(0.030)  # this process paused 0.5 s: 25 ms charged
    assert watch.check(0.5375, 0.53) == pytest.approx(0.0075)
    for k in range(1, 21):
        silent = watch.check(0.5375 + k * 0.0125, 0.53)  # the host hung: all awake time is charged
    assert silent == pytest.approx(0.0075 + 0.25)
