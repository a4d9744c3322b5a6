"""Serve an emulated gimbal in real time from a background thread: the stepping loop, and a pty."""

from __future__ import annotations

import contextlib
import os
import select
import threading
import time
import tty
from pathlib import Path
from types import TracebackType
from typing import Generic, Protocol, Self, TypeVar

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


class RealtimeServer(Generic[D]):
    """Steps `emulator` in real time from a background thread, exchanging bytes over one file descriptor;
    subclasses say how input arrives (`_receive`) and output leaves (`_send_output`)."""

    def __init__(self, emulator: D, tick_s: float = 0.001) -> None:
        self.emulator = emulator
        self.tick_s = tick_s
        self.lock = threading.RLock()  # held while the emulator steps; take it to inspect state
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._origin = (time.perf_counter(), self.emulator.t)
        self._last = self._next_tick = self._origin[0]  # when the emulator last stepped, and is next due
        self._failed = -1  # a descriptor whose read failed

    def emulator_time(self, perf: float) -> float:
        """The emulator's time at perf_counter time `perf` (it steps in real time from start())."""
        wall, emulated = self._origin
        return emulated + perf - wall

    def start(self) -> str:
        """Start serving; the address a driver opens."""
        raise NotImplementedError

    def stop(self) -> None:
        """Stop serving."""
        raise NotImplementedError

    def __enter__(self) -> Self:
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
            fd = self._input_fd()
            chunks: list[bytes] = []
            if fd >= 0:
                try:
                    chunks = self._receive(fd)
                except BlockingIOError:
                    pass
                except OSError:
                    self._failed = fd  # the descriptor failed under us (an unplug closes it on purpose)
            self._feed(chunks)
            now = time.perf_counter()
            if now >= self._next_tick:
                self.emulator.step(now - self._last)
                self._last = now
                self._next_tick = max(self._next_tick + self.tick_s, now)
            self._send_output()

    def _start_thread(self) -> None:
        self._stop.clear()
        self._origin = (time.perf_counter(), self.emulator.t)
        self._last, self._next_tick = self._origin[0], self._origin[0] + self.tick_s
        self._thread = threading.Thread(target=self._run, name="gimbal-emulator", daemon=True)
        self._thread.start()

    def _stop_thread(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def _input_fd(self) -> int:
        """The descriptor input arrives on; -1 while unplugged."""
        raise NotImplementedError

    def _receive(self, fd: int) -> list[bytes]:
        """What is waiting on `fd` (BlockingIOError: nothing); OSError when the descriptor failed."""
        raise NotImplementedError

    def _feed(self, chunks: list[bytes]) -> None:
        for data in chunks:
            self.emulator.feed(data)

    def _send_output(self) -> None:
        """Send what the emulator wrote (called holding the lock)."""
        raise NotImplementedError

    def _wait_for_line(self, master: int, timeout: float) -> None:
        """Block until the host sent bytes on `master` or `timeout` passed (OSError: the pty failed)."""
        select.select([master], [], [], timeout)

    def _run(self) -> None:
        while not self._stop.is_set():
            timeout = max(0.0, self._next_tick - time.perf_counter())
            fd = self._input_fd()
            if fd < 0:  # unplugged: the gimbal runs on, hearing nothing
                time.sleep(timeout)
            else:
                try:
                    self._wait_for_line(fd, timeout)
                except OSError:
                    if self._input_fd() == fd:
                        return  # the descriptor failed under us, not an unplug
            self.service()
            if self._failed >= 0 and self._failed == self._input_fd():
                return


class PtyServer(RealtimeServer[D]):
    """Runs `emulator` in real time on a new pty; `path` is the device a driver opens.

    With `link`, a symlink at that path points at the pty, so a restarted server keeps the
    same port name (the pty itself gets a new number each time).
    """

    def __init__(self, emulator: D, link: Path | None = None, tick_s: float = 0.001) -> None:
        super().__init__(emulator, tick_s)
        self.link = link
        self._master = -1
        self._slave = -1
        self._tty_path = ""

    @property
    def path(self) -> str:
        """The port to open: the link when there is one, else the pty slave."""
        return str(self.link) if self.link is not None else self._tty_path

    @property
    def tty_path(self) -> str:
        """The pty slave device, e.g. /dev/pts/7."""
        return self._tty_path

    def start(self) -> str:
        """Open the pty, start serving and return the port path."""
        self._open_pty()
        self._start_thread()
        return self.path

    def stop(self) -> None:
        """Stop serving and close the pty; a connected driver sees the port go away."""
        self._stop_thread()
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

    def _input_fd(self) -> int:
        return self._master

    def _receive(self, fd: int) -> list[bytes]:
        return [os.read(fd, 4096)]

    def _send_output(self) -> None:
        out = self.emulator.read()
        if out and self._master >= 0:
            with contextlib.suppress(BlockingIOError, OSError):
                os.write(self._master, out)  # a full line (nobody reading) drops bytes, like a UART
