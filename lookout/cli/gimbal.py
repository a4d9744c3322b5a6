"""`lookout gimbal info|jog|emulate`: talk to a SimpleBGC, DJI R SDK or MAVLink gimbal, or emulate one."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import signal
import sys
import threading
from pathlib import Path
from typing import Any

from lookout.cli.config import settings_from_args
from lookout.errors import ConfigError
from lookout.gimbal.dji.driver import DjiGimbal
from lookout.gimbal.driver_config import driver_config
from lookout.gimbal.emulator import EmulatorConfig
from lookout.gimbal.interface import SpeedCommand
from lookout.gimbal.mavlink.driver import MavlinkGimbal
from lookout.gimbal.protocols import PROTOCOLS, EmulatorService, make_gimbal
from lookout.gimbal.simplebgc import SimpleBGCGimbal

PORT_HELP = "serial port; slcan:PATH / socketcan:IF for dji; udp:HOST:PORT / udpout:HOST:PORT for mavlink"


def _port(args: argparse.Namespace) -> str:
    port: str | None = args.port or settings_from_args(args).gimbal.port
    if not port:
        raise ConfigError("no gimbal port: pass --port or set gimbal.port (LOOKOUT_GIMBAL__PORT)")
    return port


def _protocol(args: argparse.Namespace) -> str:
    protocol: str = args.protocol or settings_from_args(args).gimbal.protocol
    return protocol


async def _info_dji(args: argparse.Namespace, port: str) -> int:
    gimbal = DjiGimbal(port, driver_config(settings_from_args(args).gimbal))
    await gimbal.open(start_control=False)
    try:
        attitude, joint = await gimbal.angles()
    finally:
        await gimbal.close()
    print(f"port: {port}  protocol: DJI R SDK (CAN 0x223 -> 0x222, 1 Mbit/s)")
    print(f"attitude (roll pitch yaw, deg): {attitude.roll:8.1f} {attitude.pitch:8.1f} {attitude.yaw:8.1f}")
    print(f"joint angles (roll pitch yaw, deg): {joint.roll:8.1f} {joint.pitch:8.1f} {joint.yaw:8.1f}")
    return 0


async def _info_mavlink(args: argparse.Namespace, port: str) -> int:
    gimbal = MavlinkGimbal(port, driver_config(settings_from_args(args).gimbal))
    await gimbal.open(start_control=False)
    try:
        att = await gimbal.attitude()
        device, manager, heard = gimbal.device, gimbal.manager, sorted(gimbal.heard)
    finally:
        await gimbal.close()
    print(f"port: {port}  protocol: MAVLink gimbal v2  device {device}  manager {manager}")
    print("heartbeats (sysid, compid, MAV_TYPE): " + ", ".join(str(h) for h in heard))
    print("camera (roll pitch yaw, deg): " + " ".join(f"{v:8.1f}" for v in att.camera))
    print("against the handle (roll pitch yaw, deg): " + " ".join(f"{v:8.1f}" for v in att.joint))
    return 0


async def _info(port: str, baud: int) -> int:
    gimbal = SimpleBGCGimbal(port, driver_config(baud=baud))
    await gimbal.open(start_control=False)
    try:
        board = gimbal.board
        assert board is not None
        data = await gimbal.realtime_data()
    finally:
        await gimbal.close()
    print(f"port: {port}")
    print(f"board: {board.board_str}  firmware: {board.firmware_str}  features: 0x{board.features:04x}")
    print(f"motors: {'on' if data.motors_on else 'off'}  battery: {data.battery_v:.2f} V")
    print("imu angles (roll pitch yaw, deg): " + " ".join(f"{v:8.2f}" for v in data.imu_angles))
    print("joint angles (roll pitch yaw, deg): " + " ".join(f"{v:8.2f}" for v in data.frame_cam_angles))
    return 0


async def _jog(args: argparse.Namespace, port: str) -> int:
    settings = settings_from_args(args).gimbal
    config = driver_config(settings)
    gimbal = make_gimbal(_protocol(args), port, config)
    await gimbal.open()
    try:
        start = gimbal.latest()
        command = SpeedCommand(yaw_dps=args.yaw, pitch_dps=args.pitch)
        loop = asyncio.get_running_loop()
        end = loop.time() + args.seconds
        while loop.time() < end:
            gimbal.set_speed(command)
            await asyncio.sleep(0.02)
        for _ in range(15):  # let it settle while still holding zero speed
            gimbal.set_speed(SpeedCommand())
            await asyncio.sleep(0.02)
        stop = gimbal.latest()
    finally:
        await gimbal.close()  # zero speed, then NO_CONTROL, also when cancelled by Ctrl-C
    if start is not None and stop is not None:
        moved = [b - a for a, b in zip(start.joint_angles, stop.joint_angles, strict=True)]
        print(f"moved yaw {moved[2]:+.2f} deg, pitch {moved[1]:+.2f} deg")
    return 0


def _run_main(coro: Any) -> int:
    """Run `coro`; SIGINT and SIGTERM cancel it, so its cleanup runs (SIGINT too when the shell that
    started us ignores it, as it does for background jobs)."""

    async def wrapper() -> int:
        task = asyncio.current_task()
        assert task is not None
        for sig in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(NotImplementedError, RuntimeError):
                asyncio.get_running_loop().add_signal_handler(sig, task.cancel)
        try:
            result: int = await coro
            return result
        except asyncio.CancelledError:
            print("lookout: gimbal stopped and released", file=sys.stderr)
            return 130

    return asyncio.run(wrapper())


def _cmd_info(args: argparse.Namespace) -> int:
    if _protocol(args) == "dji":
        return _run_main(_info_dji(args, _port(args)))
    if _protocol(args) == "mavlink":
        return _run_main(_info_mavlink(args, _port(args)))
    return _run_main(_info(_port(args), args.baud or settings_from_args(args).gimbal.baud))


def _cmd_jog(args: argparse.Namespace) -> int:
    if args.seconds < 0:
        raise ConfigError(f"--seconds must be >= 0, got {args.seconds}")
    return _run_main(_jog(args, _port(args)))


def _cmd_emulate(args: argparse.Namespace) -> int:
    for name in ("drop_rate", "corrupt_rate"):
        if not 0.0 <= getattr(args, name) <= 1.0:
            raise ConfigError(f"--{name.replace('_', '-')} must be within [0, 1]")
    if args.tau < 0 or args.latency_ms < 0 or args.noise < 0:
        raise ConfigError("--tau, --latency-ms and --noise must be >= 0")
    config = EmulatorConfig(
        tau_s=args.tau,
        latency_s=args.latency_ms / 1000.0,
        accel_limit_dps2=args.accel,
        noise_deg=args.noise,
        drop_rate=args.drop_rate,
        corrupt_rate=args.corrupt_rate,
        seed=args.seed,
    )
    if args.protocol != "simplebgc" and (args.drop_rate or args.corrupt_rate):
        raise ConfigError("--drop-rate and --corrupt-rate are for --protocol simplebgc only")
    link = Path(args.link) if args.link else None
    service = EmulatorService(args.protocol, config, udp_port=args.udp, pty=args.pty, link=link)
    _serve(service, args.link)
    return 0


def _serve(service: EmulatorService, link: str | None) -> None:
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    service.start()
    try:
        print(service.banner, flush=True)
        if link:
            print(f"LINK {link}", flush=True)
        while not done.wait(0.5):
            pass
    finally:
        service.stop()


def _protocol_option(parser: Any) -> None:
    parser.add_argument(
        "--protocol",
        choices=PROTOCOLS,
        default=None,
        help="gimbal protocol (default: gimbal.protocol setting)",
    )


def register(subparsers: Any) -> None:
    """Add the `gimbal` command group."""
    parser = subparsers.add_parser(
        "gimbal", help="talk to or emulate a SimpleBGC, DJI R SDK or MAVLink gimbal"
    )
    sub = parser.add_subparsers(dest="gimbal_command", metavar="SUBCOMMAND", required=True)

    info = sub.add_parser("info", help="print board, firmware and current angles")
    info.add_argument("--port", help=PORT_HELP + " (default: gimbal.port)")
    _protocol_option(info)
    info.add_argument("--baud", type=int, default=None)
    info.set_defaults(func=_cmd_info)

    jog = sub.add_parser("jog", help="turn at fixed speeds for a while, then stop and release")
    jog.add_argument("--port", help=PORT_HELP + " (default: gimbal.port)")
    _protocol_option(jog)
    jog.add_argument("--yaw", type=float, default=0.0, help="yaw speed, deg/s")
    jog.add_argument("--pitch", type=float, default=0.0, help="pitch speed, deg/s")
    jog.add_argument("--seconds", type=float, default=1.0)
    jog.set_defaults(func=_cmd_jog)

    emu = sub.add_parser(
        "emulate",
        help="serve an emulated gimbal (dji: behind slcan); prints 'PTY <path>' or 'UDP <address>' first",
    )
    emu.add_argument("--protocol", choices=PROTOCOLS, default="simplebgc", help="which gimbal to emulate")
    where = emu.add_mutually_exclusive_group(required=True)
    where.add_argument("--pty", action="store_true", help="serve on a new pseudo-terminal")
    where.add_argument(
        "--udp",
        type=int,
        metavar="PORT",
        help="mavlink: stream to 127.0.0.1:PORT (the driver's udp:127.0.0.1:PORT)",
    )
    emu.add_argument("--link", help="also make this symlink point at the pty (stable name across restarts)")
    emu.add_argument("--tau", type=float, default=0.05, help="speed response time constant, s")
    emu.add_argument("--accel", type=float, default=1500.0, help="acceleration limit, deg/s^2")
    emu.add_argument("--latency-ms", type=float, default=5.0)
    emu.add_argument("--noise", type=float, default=0.0, help="IMU angle noise std, deg")
    emu.add_argument("--drop-rate", type=float, default=0.0, help="probability of dropping a byte")
    emu.add_argument("--corrupt-rate", type=float, default=0.0, help="probability of corrupting a byte")
    emu.add_argument("--seed", type=int, default=0)
    emu.set_defaults(func=_cmd_emulate)
