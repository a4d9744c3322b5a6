"""Serve the MAVLink gimbal emulator over UDP, as an autopilot or a networked gimbal streams to a GCS port."""

from __future__ import annotations

import contextlib
import socket

from lookout.errors import GimbalConnectionError
from lookout.gimbal.mavlink.emulator import MavlinkEmulator
from lookout.gimbal.pty_server import RealtimeServer


class UdpServer(RealtimeServer[MavlinkEmulator]):
    """Sends the emulator's packets, one per datagram, to `host:port` (where the driver's `udp:` address
    listens) from a port of its own, and takes the datagrams that come back to it."""

    def __init__(
        self, emulator: MavlinkEmulator, port: int, host: str = "127.0.0.1", tick_s: float = 0.001
    ) -> None:
        super().__init__(emulator, tick_s)
        self.target = (host, port)
        self._sock: socket.socket | None = None
        self.datagrams_in = 0

    @property
    def address(self) -> str:
        """The driver's address for this server: `udp:HOST:PORT`."""
        return f"udp:{self.target[0]}:{self.target[1]}"

    def start(self) -> str:
        """Open the socket, start serving and return the driver's address."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind((self.target[0], 0))
        except OSError as exc:
            sock.close()
            raise GimbalConnectionError(f"MAVLink emulator: cannot open a UDP socket: {exc}") from exc
        sock.setblocking(False)
        self._sock = sock
        self._start_thread()
        return self.address

    def stop(self) -> None:
        """Stop serving and close the socket (the gimbal falls silent)."""
        self._stop_thread()
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def inject(self, data: bytes) -> None:
        """Send `data` as one datagram toward the driver now, as noise on the network would."""
        with self.lock:
            if self._sock is not None:
                with contextlib.suppress(OSError):
                    self._sock.sendto(data, self.target)

    def _input_fd(self) -> int:
        return self._sock.fileno() if self._sock is not None else -1

    def _receive(self, fd: int) -> list[bytes]:
        assert self._sock is not None
        chunks: list[bytes] = []
        with contextlib.suppress(BlockingIOError, ConnectionRefusedError):
            while True:
                chunks.append(self._sock.recv(65535))
        self.datagrams_in += len(chunks)
        return chunks

    def _feed(self, chunks: list[bytes]) -> None:
        for data in chunks:
            self.emulator.feed(data, datagram=True)

    def _send_output(self) -> None:
        for packet in self.emulator.read_packets():
            if self._sock is not None:
                # Nobody listening yet (ECONNREFUSED from an earlier datagram): the gimbal streams on.
                with contextlib.suppress(OSError):
                    self._sock.sendto(packet, self.target)


def free_udp_port(host: str = "127.0.0.1") -> int:
    """A UDP port nobody uses on `host` right now (for an emulator the driver will listen for)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((host, 0))
        port: int = sock.getsockname()[1]
        return port
