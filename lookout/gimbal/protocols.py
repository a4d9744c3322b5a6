"""The one place a gimbal protocol name becomes a driver, or an emulator served on its real transport."""

from __future__ import annotations

from pathlib import Path
from typing import Literal, get_args

from lookout.errors import ConfigError
from lookout.gimbal.dji.driver import DjiGimbal
from lookout.gimbal.dji.emulator import DjiEmulator
from lookout.gimbal.driver_config import DriverConfig
from lookout.gimbal.emulator import Emulator, EmulatorConfig
from lookout.gimbal.mavlink.driver import MavlinkGimbal
from lookout.gimbal.mavlink.emulator import MavlinkEmulator
from lookout.gimbal.mavlink.udp_server import UdpServer, free_udp_port
from lookout.gimbal.pty_server import PtyServer
from lookout.gimbal.simplebgc import SimpleBGCGimbal
from lookout.runtime.clock import Clock

ProtocolName = Literal["simplebgc", "dji", "mavlink"]
PROTOCOLS: tuple[str, ...] = get_args(ProtocolName)
AnyGimbal = SimpleBGCGimbal | DjiGimbal | MavlinkGimbal
Served = PtyServer[Emulator] | PtyServer[DjiEmulator] | PtyServer[MavlinkEmulator] | UdpServer
ADDRESSES = {
    "simplebgc": "a serial port (/dev/ttyUSB0)",
    "dji": "slcan:/dev/ttyACM0 or socketcan:can0",
    "mavlink": "udp:HOST:PORT (listen), udpout:HOST:PORT or a serial port",
}


def make_gimbal(protocol: str, address: str, config: DriverConfig, clock: Clock | None = None) -> AnyGimbal:
    """The driver for `protocol` at `address` (the protocol's own address forms)."""
    if protocol == "dji":
        return DjiGimbal(address, config, clock)
    if protocol == "mavlink":
        return MavlinkGimbal(address, config, clock)
    if protocol == "simplebgc":
        return SimpleBGCGimbal(address, config, clock)
    raise ConfigError(f"unknown gimbal protocol {protocol!r}: choose from {', '.join(PROTOCOLS)}")


class EmulatorService:
    """An emulated gimbal of one protocol on its real transport: a pty (slcan for dji) or UDP (mavlink)."""

    def __init__(
        self,
        protocol: str,
        config: EmulatorConfig | None = None,
        udp_port: int | None = None,
        pty: bool | None = None,
        link: Path | None = None,
    ) -> None:
        cfg = config or EmulatorConfig()
        self.protocol = protocol
        use_udp = protocol == "mavlink" and (udp_port is not None or not pty)
        if udp_port is not None and protocol != "mavlink":
            raise ConfigError(f"--udp is for --protocol mavlink; {protocol} is emulated on a pty")
        if link is not None and use_udp:
            raise ConfigError("--link names a pty; it does not go with --udp")
        self.server: Served
        if use_udp:
            self.server = UdpServer(MavlinkEmulator(cfg), udp_port or free_udp_port())
        elif protocol == "mavlink":
            self.server = PtyServer(MavlinkEmulator(cfg), link=link)
        elif protocol == "dji":
            self.server = PtyServer(DjiEmulator(cfg), link=link)
        elif protocol == "simplebgc":
            self.server = PtyServer(Emulator(cfg), link=link)
        else:
            raise ConfigError(f"unknown gimbal protocol {protocol!r}: choose from {', '.join(PROTOCOLS)}")

    def start(self) -> str:
        """Start serving; the address the protocol's driver opens."""
        where = self.server.start()
        return "slcan:" + where if self.protocol == "dji" else where

    def stop(self) -> None:
        """Stop serving (the driver sees the gimbal go away)."""
        self.server.stop()

    @property
    def banner(self) -> str:
        """The first line `gimbal emulate` prints: `PTY /dev/pts/N` or `UDP udp:127.0.0.1:PORT`."""
        if isinstance(self.server, UdpServer):
            return f"UDP {self.server.address}"
        return f"PTY {self.server.tty_path}"
