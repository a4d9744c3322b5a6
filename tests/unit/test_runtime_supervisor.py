"""Supervisor: crash isolation, the safe-stop path, restarts on the fake clock, ordered shutdown, signals."""

from __future__ import annotations

import asyncio
import os
import signal

import pytest

from lookout.runtime.clock import FakeClock
from lookout.runtime.events import OperatorEvent
from lookout.runtime.supervisor import RestartPolicy, Supervisor


class Recorder:
    """Collects operator events and counts safe-stop calls."""

    def __init__(self) -> None:
        self.events: list[OperatorEvent] = []
        self.safe_stops = 0

    def __call__(self, event: OperatorEvent) -> None:
        self.events.append(event)

    async def safe_stop(self) -> None:
        self.safe_stops += 1

    def texts(self, severity: str) -> list[str]:
        return [e.text for e in self.events if e.severity == severity]


async def settle() -> None:
    for _ in range(10):
        await asyncio.sleep(0)


async def forever(clock: FakeClock) -> None:
    while True:
        await clock.sleep(1.0)


async def test_crash_of_one_task_leaves_the_others_running() -> None:
    clock, rec = FakeClock(), Recorder()
    ticks = 0

    async def ticker() -> None:
        nonlocal ticks
        while True:
            await clock.sleep(0.1)
            ticks += 1

    async def broken() -> None:
        await clock.sleep(0.25)
        raise ValueError("bad frame size")

    async with Supervisor(clock, on_event=rec, safe_stop=rec.safe_stop) as sup:
        sup.start("ticker", ticker)
        sup.start("overlay", broken)
        await clock.advance(1.0, step=0.05)
        assert sup.info("overlay").status == "failed"
        assert isinstance(sup.info("overlay").error, ValueError)
        assert sup.info("ticker").status == "running"
        assert ticks >= 9
        assert sup.shutdown_reason is None
        assert rec.safe_stops == 0
        assert rec.texts("error") == ["overlay failed: ValueError: bad frame size"]
        assert rec.events[0].source == "overlay"
        assert rec.events[0].t == pytest.approx(0.25)
    assert sup.info("ticker").status == "stopped"
    assert all(info.task is not None and info.task.done() for info in sup.tasks)


async def test_critical_crash_runs_safe_stop_once_and_requests_shutdown() -> None:
    clock, rec = FakeClock(), Recorder()

    async def fails_at(t: float) -> None:
        await clock.sleep(t)
        raise OSError("serial port vanished")

    async with Supervisor(clock, on_event=rec, safe_stop=rec.safe_stop) as sup:
        sup.start("camera", lambda: forever(clock))
        sup.start("gimbal", lambda: fails_at(0.5), critical=True)
        sup.start("control", lambda: fails_at(0.6), critical=True)
        await clock.advance(1.0, step=0.1)
        reason = await sup.wait()
        assert reason == "critical task gimbal failed: OSError: serial port vanished"
        assert sup.safe_stop_reason == reason
        await sup.shutdown()
        assert rec.safe_stops == 1
    assert sup.info("camera").status == "stopped"
    assert "safe stop: critical task gimbal failed: OSError: serial port vanished" in rec.texts("error")


async def test_restart_policy_backs_off_on_the_clock_then_gives_up() -> None:
    clock, rec = FakeClock(), Recorder()
    starts: list[float] = []

    async def flaky() -> None:
        starts.append(clock.now())
        raise ConnectionError("microphone unplugged")

    policy = RestartPolicy(max_restarts=3, backoff_s=0.5, factor=2.0, max_backoff_s=1.5)
    async with Supervisor(clock, on_event=rec, safe_stop=rec.safe_stop) as sup:
        sup.start("speech", flaky, restart=policy)
        await settle()
        assert starts == [0.0]
        assert sup.info("speech").status == "backoff"
        await clock.advance(0.4)
        assert starts == [0.0]
        await clock.advance(5.0, step=0.05)
        assert starts == pytest.approx([0.0, 0.5, 1.5, 3.0])
        assert sup.info("speech").status == "failed"
        assert sup.info("speech").restarts == 3
    assert rec.safe_stops == 0
    assert rec.texts("warning") == [
        "restarting speech in 0.5 s (try 1 of 3)",
        "restarting speech in 1.0 s (try 2 of 3)",
        "restarting speech in 1.5 s (try 3 of 3)",
    ]


async def test_a_long_run_forgives_earlier_crashes() -> None:
    clock = FakeClock()
    runs = 0

    async def crashes_later() -> None:
        nonlocal runs
        runs += 1
        await clock.sleep(100.0 if runs == 2 else 0.0)
        raise RuntimeError("boom")

    policy = RestartPolicy(max_restarts=1, backoff_s=1.0, reset_after_s=60.0)
    async with Supervisor(clock) as sup:
        sup.start("web", crashes_later, restart=policy)
        await clock.advance(110.0, step=1.0)
        assert runs == 3  # the second run lasted 100 s, so its crash earned a fresh restart
        assert sup.info("web").status == "failed"


async def test_critical_task_with_restarts_safe_stops_only_when_they_run_out() -> None:
    clock, rec = FakeClock(), Recorder()

    async def broken() -> None:
        raise RuntimeError("no frames")

    async with Supervisor(clock, on_event=rec, safe_stop=rec.safe_stop) as sup:
        sup.start("camera", broken, critical=True, restart=RestartPolicy(max_restarts=2, backoff_s=1.0))
        await clock.advance(1.5, step=0.1)
        assert rec.safe_stops == 0
        await clock.advance(5.0, step=0.1)
        assert rec.safe_stops == 1
        assert sup.info("camera").restarts == 2


async def test_shutdown_stops_tasks_in_reverse_start_order() -> None:
    clock = FakeClock()
    stopped: list[str] = []

    async def worker(name: str) -> None:
        try:
            await forever(clock)
        finally:
            stopped.append(name)

    async with Supervisor(clock) as sup:
        for name in ("gimbal", "camera", "tracker", "controller"):
            sup.start(name, lambda name=name: worker(name))
        await settle()
    assert stopped == ["controller", "tracker", "camera", "gimbal"]
    assert [info.status for info in sup.tasks] == ["stopped"] * 4


async def test_stop_request_lets_a_task_finish_by_itself() -> None:
    clock = FakeClock()
    done = asyncio.Event()
    finished_cleanly = False

    async def consumer() -> None:
        nonlocal finished_cleanly
        await done.wait()
        finished_cleanly = True

    async with Supervisor(clock) as sup:
        sup.start("consumer", consumer, stop=done.set)
        await settle()
    assert finished_cleanly
    assert sup.info("consumer").status == "finished"


async def test_a_task_that_ignores_its_stop_request_is_cancelled_after_the_timeout() -> None:
    clock = FakeClock()
    sup = Supervisor(clock, stop_timeout_s=2.0)
    sup.start("stubborn", lambda: forever(clock), stop=lambda: None)
    await settle()
    shutting = asyncio.ensure_future(sup.shutdown())
    await clock.advance(1.9, step=0.1)
    assert not shutting.done()
    assert sup.info("stubborn").status == "running"
    await clock.advance(0.2, step=0.1)
    await shutting
    assert sup.info("stubborn").status == "stopped"


async def test_a_task_that_survives_one_cancel_gets_a_second() -> None:
    clock = FakeClock()
    cancels = 0

    async def shrugs_once() -> None:
        nonlocal cancels
        try:
            await forever(clock)
        except asyncio.CancelledError:
            cancels += 1
        await forever(clock)

    sup = Supervisor(clock, stop_timeout_s=1.0)
    sup.start("shrugger", shrugs_once)
    await settle()
    shutting = asyncio.ensure_future(sup.shutdown())
    await clock.advance(1.5, step=0.1)
    await shutting
    assert cancels == 1
    assert sup.info("shrugger").status == "stopped"


async def test_safe_stop_failure_and_hang_are_reported_and_shutdown_goes_on() -> None:
    clock, rec = FakeClock(), Recorder()

    async def bad_safe_stop() -> None:
        raise TimeoutError("gimbal does not answer")

    async def crash() -> None:
        raise RuntimeError("controller bug")

    async with Supervisor(clock, on_event=rec, safe_stop=bad_safe_stop) as sup:
        sup.start("controller", crash, critical=True)
        await sup.wait()
    assert "safe stop failed: TimeoutError: gimbal does not answer" in rec.texts("error")

    async def hanging_safe_stop() -> None:
        await clock.sleep(60.0)

    rec = Recorder()
    sup = Supervisor(clock, on_event=rec, safe_stop=hanging_safe_stop, safe_stop_timeout_s=3.0)
    sup.start("controller", crash, critical=True)
    await sup.wait()
    shutting = asyncio.ensure_future(sup.shutdown())
    await clock.advance(4.0, step=0.5)
    await shutting
    assert "safe stop did not finish within 3.0 s" in rec.texts("error")


async def test_critical_task_that_crashes_while_stopping_still_gets_the_safe_stop() -> None:
    clock, rec = FakeClock(), Recorder()

    async def gimbal() -> None:
        try:
            await forever(clock)
        finally:
            raise OSError("release failed")

    async with Supervisor(clock, on_event=rec, safe_stop=rec.safe_stop) as sup:
        sup.start("gimbal", gimbal, critical=True)
        await settle()
    assert rec.safe_stops == 1
    assert sup.info("gimbal").status == "failed"


async def test_critical_task_finishing_requests_shutdown_without_safe_stop() -> None:
    clock, rec = FakeClock(), Recorder()

    async def replay() -> None:
        await clock.sleep(3.0)

    async with Supervisor(clock, on_event=rec, safe_stop=rec.safe_stop) as sup:
        sup.start("camera", replay, critical=True)
        sup.start("ui", lambda: forever(clock))
        await clock.advance(3.0, step=0.5)
        assert await sup.wait() == "critical task camera finished"
    assert rec.safe_stops == 0


async def test_body_exception_still_stops_every_task() -> None:
    clock = FakeClock()
    sup = Supervisor(clock)

    async def body() -> None:
        async with sup:
            sup.start("a", lambda: forever(clock))
            raise KeyError("script")

    with pytest.raises(KeyError):
        await body()
    assert sup.info("a").status == "stopped"


async def test_start_rules() -> None:
    clock = FakeClock()
    async with Supervisor(clock) as sup:
        sup.start("a", lambda: forever(clock))
        with pytest.raises(ValueError, match="already running"):
            sup.start("a", lambda: forever(clock))
    with pytest.raises(RuntimeError, match="shutting down"):
        sup.start("b", lambda: forever(clock))
    with pytest.raises(ValueError, match="restart policy"):
        RestartPolicy(max_restarts=-1)


async def test_sigterm_and_sigint_request_shutdown_and_handlers_are_restored() -> None:
    clock = FakeClock()
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGINT)}
    for sig in (signal.SIGTERM, signal.SIGINT):
        async with Supervisor(clock) as sup:
            sup.install_signal_handlers()
            sup.start("a", lambda: forever(clock))
            os.kill(os.getpid(), sig)
            assert await asyncio.wait_for(sup.wait(), timeout=5.0) == f"signal {sig.name}"
        assert sup.info("a").status == "stopped"
    assert {sig: signal.getsignal(sig) for sig in previous} == previous


async def test_concurrent_shutdowns_both_wait_for_the_end() -> None:
    clock = FakeClock()
    sup = Supervisor(clock, stop_timeout_s=1.0)
    sup.start("stubborn", lambda: forever(clock), stop=lambda: None)
    await settle()
    first, second = asyncio.ensure_future(sup.shutdown()), asyncio.ensure_future(sup.shutdown())
    await settle()
    assert not second.done()
    await clock.advance(1.5, step=0.1)
    await asyncio.gather(first, second)
    assert sup.info("stubborn").status == "stopped"
