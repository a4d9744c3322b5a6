"""The supervisor: starts named tasks, isolates crashes, runs the safe-stop path, shuts down in order."""

from __future__ import annotations

import asyncio
import contextlib
import inspect
import logging
import signal
from collections.abc import Awaitable, Callable, Coroutine, Sequence
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any, Literal

from lookout.runtime.clock import Clock, MonotonicClock
from lookout.runtime.events import OperatorEvent, Severity

log = logging.getLogger(__name__)

TaskFactory = Callable[[], Coroutine[Any, Any, None]]
"""Makes a fresh coroutine for a task each time it is (re)started."""
SafeStop = Callable[[], Awaitable[None]]
"""Brings the hardware to a safe state, e.g. the gimbal's zero speed then release of control."""
StopRequest = Callable[[], Awaitable[None] | None]
"""Asks a task to finish on its own (close its input, set a flag) before it is cancelled."""
EventSink = Callable[[OperatorEvent], None]
TaskStatus = Literal["running", "backoff", "finished", "failed", "stopped"]


@dataclass(frozen=True, slots=True)
class RestartPolicy:
    """Restart a crashed task up to `max_restarts` times after backoff_s * factor**n s (capped)."""

    max_restarts: int = 3
    backoff_s: float = 0.5
    factor: float = 2.0
    max_backoff_s: float = 10.0
    reset_after_s: float = 60.0  # a run this long forgives the earlier crashes

    def __post_init__(self) -> None:
        if self.max_restarts < 0 or self.backoff_s < 0 or self.factor < 1 or self.max_backoff_s < 0:
            raise ValueError(f"invalid restart policy {self}")

    def delay(self, attempt: int) -> float:
        """The wait before restart number `attempt` (0 for the first)."""
        return float(min(self.max_backoff_s, self.backoff_s * self.factor**attempt))


@dataclass(slots=True)
class TaskInfo:
    """What the supervisor knows of one named task."""

    name: str
    critical: bool
    restart: RestartPolicy | None
    stop: StopRequest | None
    stop_timeout_s: float
    status: TaskStatus = "running"
    restarts: int = 0
    error: Exception | None = None
    task: asyncio.Task[None] | None = field(default=None, repr=False)


class Supervisor:
    """Runs named tasks; a crash is logged and told to the operator; a critical one triggers the safe stop."""

    def __init__(
        self,
        clock: Clock | None = None,
        *,
        safe_stop: SafeStop | None = None,
        on_event: EventSink | None = None,
        stop_timeout_s: float = 2.0,
        safe_stop_timeout_s: float = 2.0,
    ) -> None:
        self._clock: Clock = clock or MonotonicClock()
        self._safe_stop = safe_stop
        self._on_event = on_event
        self._stop_timeout_s = stop_timeout_s
        self._safe_stop_timeout_s = safe_stop_timeout_s
        self._tasks: dict[str, TaskInfo] = {}
        self._order: list[TaskInfo] = []
        self._shutdown_requested = asyncio.Event()
        self._reason: str | None = None
        self._stopping = False
        self._closed = False
        self._closed_event = asyncio.Event()
        self._safe_stop_task: asyncio.Task[None] | None = None
        self._safe_stop_reason: str | None = None
        self._signals: list[tuple[signal.Signals, Any]] = []

    @property
    def tasks(self) -> list[TaskInfo]:
        """Every task started, in start order."""
        return list(self._order)

    def info(self, name: str) -> TaskInfo:
        """The task named `name`; KeyError when there is none."""
        return self._tasks[name]

    @property
    def shutdown_reason(self) -> str | None:
        """Why shutdown was requested, or None while running."""
        return self._reason

    @property
    def safe_stop_reason(self) -> str | None:
        """Why the safe-stop path ran, or None when it has not."""
        return self._safe_stop_reason

    def start(
        self,
        name: str,
        factory: TaskFactory,
        *,
        critical: bool = False,
        restart: RestartPolicy | None = None,
        stop: StopRequest | None = None,
        stop_timeout_s: float | None = None,
    ) -> TaskInfo:
        """Start `factory()` as the task `name`; it is stopped in reverse start order at shutdown."""
        if self._stopping or self._closed:
            raise RuntimeError(f"cannot start task {name!r}: the supervisor is shutting down")
        old = self._tasks.get(name)
        if old is not None and old.task is not None and not old.task.done():
            raise ValueError(f"a task named {name!r} is already running")
        if old is not None:
            self._order.remove(old)
        info = TaskInfo(name, critical, restart, stop, stop_timeout_s or self._stop_timeout_s)
        info.task = asyncio.get_running_loop().create_task(self._run(info, factory), name=name)
        self._tasks[name] = info
        self._order.append(info)
        return info

    def request_shutdown(self, reason: str = "requested") -> None:
        """Ask for an orderly shutdown: `wait` returns, and the owner calls `shutdown`."""
        if self._reason is not None:
            log.info("shutdown already requested (%s); ignoring: %s", self._reason, reason)
            return
        self._reason = reason
        self._emit("info", f"shutting down: {reason}", "supervisor")
        self._shutdown_requested.set()

    def emergency_stop(self, reason: str) -> None:
        """Run the safe-stop callback (once, whatever the number of calls) and request shutdown."""
        if self._safe_stop_task is None:
            self._safe_stop_reason = reason
            self._emit("error", f"safe stop: {reason}", "supervisor")
            self._safe_stop_task = asyncio.get_running_loop().create_task(self._run_safe_stop())
        self.request_shutdown(reason)

    async def wait(self) -> str:
        """Wait until shutdown is requested (signal, critical failure, a call); returns the reason."""
        await self._shutdown_requested.wait()
        return self._reason or "requested"

    async def unless_shutdown(self, work: Coroutine[Any, Any, None]) -> bool:
        """Run `work` to its end (True), or cancel it when shutdown is requested first (False), e.g. a
        signal while a startup prompt waits for the operator."""
        task = asyncio.ensure_future(work)
        stop = asyncio.ensure_future(self._shutdown_requested.wait())
        try:
            await asyncio.wait({task, stop}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            stop.cancel()
            if not task.done():
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task
        if task.cancelled():
            return False
        task.result()  # its exception, if it failed
        return True

    async def shutdown(self) -> None:
        """Finish the safe stop if one runs, then stop every task in reverse start order; idempotent."""
        if self._stopping:
            await self._closed_event.wait()  # a second caller waits for the first to finish
            return
        self._stopping = True
        if self._reason is None:
            self.request_shutdown("shutdown")
        try:
            if self._safe_stop_task is not None:
                await self._safe_stop_task
            for info in reversed(self._order):
                await self._stop_task(info)
            if self._safe_stop_task is not None:  # a task may have failed while stopping
                await self._safe_stop_task
        finally:
            self._remove_signal_handlers()
            self._closed = True
            self._closed_event.set()

    def install_signal_handlers(
        self, signals: Sequence[signal.Signals] = (signal.SIGINT, signal.SIGTERM)
    ) -> None:
        """Make these signals request shutdown; the previous handlers come back at shutdown."""
        loop = asyncio.get_running_loop()
        for sig in signals:
            previous = signal.getsignal(sig)
            try:
                loop.add_signal_handler(sig, self.request_shutdown, f"signal {sig.name}")
            except (NotImplementedError, RuntimeError, ValueError) as exc:
                log.warning("cannot handle %s here (%s); stop with the API instead", sig.name, exc)
                continue
            self._signals.append((sig, previous))

    async def __aenter__(self) -> Supervisor:
        return self

    async def __aexit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        await self.shutdown()

    async def _run(self, info: TaskInfo, factory: TaskFactory) -> None:
        attempt = 0
        while True:
            info.status = "running"
            started = self._clock.now()
            try:
                await factory()
            except asyncio.CancelledError:
                info.status = "stopped"
                raise
            except Exception as exc:
                info.error = exc
                log.error("task %s crashed", info.name, exc_info=exc)
                self._emit("error", f"{info.name} failed: {_describe(exc)}", info.name)
                policy = info.restart
                if policy is not None and self._clock.now() - started >= policy.reset_after_s:
                    attempt = 0
                if policy is not None and attempt < policy.max_restarts and not self._stopping:
                    delay = policy.delay(attempt)
                    attempt += 1
                    info.restarts += 1
                    info.status = "backoff"
                    self._emit(
                        "warning",
                        f"restarting {info.name} in {delay:.1f} s (try {attempt} of {policy.max_restarts})",
                        info.name,
                    )
                    await self._clock.sleep(delay)
                    continue
                info.status = "failed"
                if info.critical:
                    self.emergency_stop(f"critical task {info.name} failed: {_describe(exc)}")
                return
            info.status = "finished"
            log.info("task %s finished", info.name)
            if info.critical:
                self.request_shutdown(f"critical task {info.name} finished")
            return

    async def _run_safe_stop(self) -> None:
        if self._safe_stop is None:
            log.warning("no safe-stop callback configured")
            return
        try:
            if not await self._bounded(self._safe_stop(), self._safe_stop_timeout_s):
                limit = self._safe_stop_timeout_s
                self._emit("error", f"safe stop did not finish within {limit} s", "supervisor")
        except Exception as exc:
            log.error("safe stop failed", exc_info=exc)
            self._emit("error", f"safe stop failed: {_describe(exc)}", "supervisor")

    async def _stop_task(self, info: TaskInfo) -> None:
        task = info.task
        if task is None or task.done():
            return
        if info.stop is not None:
            try:
                result = info.stop()
                if inspect.isawaitable(result):
                    await self._bounded(result, info.stop_timeout_s)
            except Exception as exc:
                log.error("stop request of %s failed", info.name, exc_info=exc)
            if await self._wait_done(task, info.stop_timeout_s):
                return
            log.warning("task %s did not stop within %.1f s; cancelling it", info.name, info.stop_timeout_s)
        for _ in range(2):
            task.cancel()
            if await self._wait_done(task, info.stop_timeout_s):
                if task.cancelled():
                    info.status = "stopped"  # also when cancelled before its first step
                return
        self._emit("error", f"{info.name} ignores cancellation and is left running", info.name)

    async def _bounded(self, work: Awaitable[Any], timeout_s: float) -> bool:
        """Run `work` for at most `timeout_s` on the clock, cancelling it after; True when it finished."""
        fut = asyncio.ensure_future(work)
        if not await self._wait_done(fut, timeout_s):
            fut.cancel()
            await self._wait_done(fut, timeout_s)
            return False
        exc = None if fut.cancelled() else fut.exception()
        if exc is not None:
            raise exc
        return True

    async def _wait_done(self, fut: asyncio.Future[Any], timeout_s: float) -> bool:
        """Wait for `fut` up to `timeout_s` on the clock; True when it is done (its outcome is collected)."""
        if not fut.done():
            timer = asyncio.ensure_future(self._clock.sleep(timeout_s))
            try:
                await asyncio.wait({fut, timer}, return_when=asyncio.FIRST_COMPLETED)
            finally:
                timer.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await timer
        if fut.done() and not fut.cancelled():
            fut.exception()  # mark retrieved; _run never lets an exception out
        return fut.done()

    def _remove_signal_handlers(self) -> None:
        if not self._signals:
            return
        loop = asyncio.get_running_loop()
        for sig, previous in self._signals:
            loop.remove_signal_handler(sig)
            with contextlib.suppress(TypeError, ValueError):
                signal.signal(sig, previous)
        self._signals.clear()

    def _emit(self, severity: Severity, text: str, source: str) -> None:
        level = {"info": logging.INFO, "warning": logging.WARNING, "error": logging.ERROR}[severity]
        log.log(level, "%s: %s", source, text)
        if self._on_event is not None:
            try:
                event = OperatorEvent(t=self._clock.now(), severity=severity, text=text, source=source)
                self._on_event(event)
            except Exception as exc:
                log.error("operator event sink failed", exc_info=exc)


def _describe(exc: BaseException | None) -> str:
    """`Type: message` for an operator; just the type when the message is empty."""
    if exc is None:
        return "unknown error"
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
