"""Serve an emulated gimbal (SimpleBGC or DJI) on a pseudo-terminal in real time, from a background thread."""

from __future__ import annotations

import contextlib
import os
import select
import threading
import time
import tty
from pathlib import Path
from types import TracebackType
from typing import Generic, Protocol, TypeVar

from lookout.errors import GimbalConnectionError


class SteppedDevice(Protocol):
    """A device model advanced only by `step(dt)`: host bytes in, device bytes out, its own clock `t`."""

    @property
    def t(self) -> float:
        """The model's time (s)."""
        ...

    def feed(self, data: bytes) -> None:
        """Bytes from the host."""
        ...

    def read(self) -> bytes:
        """Every byte the device sent since the last read."""
        ...

    def step(self, dt: float) -> None:
        """Advance the model by `dt` seconds."""
        ...


D = TypeVar("D", bound=SteppedDevice)


class PtyServer(Generic[D]):
    """Runs `emulator` in real time on a new pty; `path` is the device a driver opens.

    With `link`, a symlink at that path points at the pty, so a restarted server keeps the
    same port name (the pty itself gets a new number each time).
    """

    def __init__(self, emulator: D, link: Path | None = None, tick_s: float = 0.001) -> None:
        self.emulator = emulator
        self.link = link
        self.tick_s = tick_s
        self.lock = threading.RLock()  # held while the emulator steps; take it to inspect state
        self._master = -1
        self._slave = -1
        self._tty_path = ""
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._origin = (time.perf_counter(), self.emulator.t)
        self._last = self._next_tick = self._origin[0]  # when the emulator last stepped, and is next due
        self._failed = -1  # a master descriptor whose read failed

    @property
    def path(self) -> str:
        """The port to open: the link when there is one, else the pty slave."""
        return str(self.link) if self.link is not None else self._tty_path

    @property
    def tty_path(self) -> str:
        """The pty slave device, e.g. /dev/pts/7."""
        return self._tty_path

    def emulator_time(self, perf: float) -> float:
        """The emulator's time at perf_counter time `perf` (it steps in real time from start())."""
        wall, emulated = self._origin
        return emulated + perf - wall

    def start(self) -> str:
        """Open the pty, start serving and return the port path."""
        self._open_pty()
        self._stop.clear()
        self._origin = (time.perf_counter(), self.emulator.t)
        self._last, self._next_tick = self._origin[0], self._origin[0] + self.tick_s
        self._thread = threading.Thread(target=self._run, name="gimbal-emulator", daemon=True)
        self._thread.start()
        return self.path

    def stop(self) -> None:
        """Stop serving and close the pty; a connected driver sees the port go away."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self._close_pty()

    def unplug(self) -> None:
        """Pull the cable: close the pty (the driver's port goes away) while the board runs on."""
        with self.lock:
            self._close_pty()

    def replug(self) -> str:
        """Plug the cable back in: a new pty, behind the same link when there is one; returns the port."""
        with self.lock:
            if self._master < 0:
                self._open_pty()
        return self.path

    @property
    def plugged(self) -> bool:
        """True while the pty is open."""
        return self._master >= 0

    def inject(self, data: bytes) -> None:
        """Put `data` on the line toward the host now, as line noise would."""
        with self.lock:
            if self._master >= 0:
                with contextlib.suppress(BlockingIOError, OSError):
                    os.write(self._master, data)

    def _open_pty(self) -> None:
        try:
            master, slave = os.openpty()
        except OSError as exc:
            raise GimbalConnectionError(f"cannot open a pseudo-terminal: {exc}") from exc
        tty.setraw(slave)  # no echo, no line discipline: a serial line
        os.set_blocking(master, False)
        self._tty_path = os.ttyname(slave)
        if self.link is not None:
            tmp = self.link.with_name(f".{self.link.name}.{os.getpid()}")
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
            tmp.symlink_to(self._tty_path)
            tmp.replace(self.link)
        self._master, self._slave, self._failed = master, slave, -1

    def _close_pty(self) -> None:
        if self.link is not None:
            with contextlib.suppress(OSError):
                if os.readlink(self.link) == self._tty_path:
                    self.link.unlink()
        master, slave = self._master, self._slave
        self._master = self._slave = -1
        for fd in (master, slave):
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)

    def __enter__(self) -> PtyServer[D]:
        self.start()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()

    def service(self) -> None:
        """Serve the line up to now: feed the host's bytes, step the emulator to this moment, send its reply.

        The serving thread calls this after each wait for the line; an observer calls it too, so the
        board keeps its own time (and its CONTROL timeout) even when the serving thread is starved of
        the GIL or the CPU, as a real board would.
        """
        with self.lock:
            master = self._master
            data = b""
            if master >= 0:
                try:
                    data = os.read(master, 4096)
                except BlockingIOError:
                    pass
                except OSError:
                    self._failed = master  # the pty failed under us (an unplug closes it on purpose)
            if data:
                self.emulator.feed(data)
            now = time.perf_counter()
            if now >= self._next_tick:
                self.emulator.step(now - self._last)
                self._last = now
                self._next_tick = max(self._next_tick + self.tick_s, now)
            out = self.emulator.read()
            if out and self._master >= 0:
                with contextlib.suppress(BlockingIOError, OSError):
                    os.write(self._master, out)  # a full line (nobody reading) drops bytes, like a UART

    def _wait_for_line(self, master: int, timeout: float) -> None:
        """Block until the host sent bytes on `master` or `timeout` passed (OSError: the pty failed)."""
        select.select([master], [], [], timeout)

    def _run(self) -> None:
        while not self._stop.is_set():
            timeout = max(0.0, self._next_tick - time.perf_counter())
            master = self._master
            if master < 0:  # unplugged: the board runs on, hearing nothing
                time.sleep(timeout)
            else:
                try:
                    self._wait_for_line(master, timeout)
                except OSError:
                    if self._master == master:
                        return  # the pty failed under us, not an unplug
            self.service()
            if self._failed >= 0 and self._failed == self._master:
                return
