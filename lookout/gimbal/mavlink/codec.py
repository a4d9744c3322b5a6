"""MAVLink gimbal protocol v2 on pymavlink's common dialect (MAVLink 2): messages, units, LookOut's axes.

LookOut's convention is positive yaw = view right, positive pitch = view down; MAVLink's is positive yaw
to the right and positive pitch up (common.xml), so pitch changes sign here, before `axis_signs`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, cast

from pymavlink.dialects.v20 import common as mav
from scipy.spatial.transform import Rotation

from lookout.gimbal.commands import Vec3

OWN_SYSTEM = 1  # MAVLink's usual system id for the vehicle and everything on it
OWN_COMPONENT = int(mav.MAV_COMP_ID_ONBOARD_COMPUTER)  # 191: LookOut runs as a companion computer
GIMBAL_COMPONENT = int(mav.MAV_COMP_ID_GIMBAL)  # 154
HEARTBEAT_PERIOD_S = 1.0
ATTITUDE_STATUS = "GIMBAL_DEVICE_ATTITUDE_STATUS"
ATTITUDE_STATUS_ID = int(mav.MAVLINK_MSG_ID_GIMBAL_DEVICE_ATTITUDE_STATUS)  # 285
CONFIGURE = int(mav.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE)  # 1001
SET_MESSAGE_INTERVAL = int(mav.MAV_CMD_SET_MESSAGE_INTERVAL)  # 511
RELEASE_CONTROL = -3.0  # CONFIGURE param: "remove control if currently in control"
LEAVE_UNCHANGED = -1.0
# Roll and pitch held to the horizon, yaw following the handle: the gimbal's usual handheld mode.
RATE_FLAGS = int(
    mav.GIMBAL_MANAGER_FLAGS_ROLL_LOCK
    | mav.GIMBAL_MANAGER_FLAGS_PITCH_LOCK
    | mav.GIMBAL_MANAGER_FLAGS_YAW_IN_VEHICLE_FRAME
)
YAW_IN_VEHICLE_FRAME = int(mav.GIMBAL_DEVICE_FLAGS_YAW_IN_VEHICLE_FRAME)
YAW_IN_EARTH_FRAME = int(mav.GIMBAL_DEVICE_FLAGS_YAW_IN_EARTH_FRAME)

Message = Any  # a pymavlink message (untyped library)


class _Collect:
    def __init__(self) -> None:
        self.out: list[bytes] = []

    def write(self, data: bytes) -> None:
        self.out.append(bytes(data))


class MavCodec:
    """Packs messages as one MAVLink 2 sender (its own sequence numbers) and parses what arrives."""

    def __init__(self, system: int = OWN_SYSTEM, component: int = OWN_COMPONENT) -> None:
        self._sink = _Collect()
        self.mav = mav.MAVLink(self._sink, srcSystem=system, srcComponent=component)
        self.rx = self._parser()
        self.bad_data = 0  # bytes or packets that were not MAVLink 2 (noise, CRC errors, other dialects)

    def pack(self, msg: Message) -> bytes:
        """The wire bytes of `msg`."""
        self.mav.send(msg)
        return self._sink.out.pop()

    def parse(self, data: bytes, datagram: bool = False) -> list[Message]:
        """Every message complete in `data`; a datagram is parsed on its own (noise cannot hold a
        half-read packet into the next one), a byte stream continues the last call's."""
        rx = self._parser() if datagram else self.rx
        try:
            found = rx.parse_buffer(data) or []
        except mav.MAVError:
            self.bad_data += 1
            return []
        good = [m for m in found if m.get_type() != "BAD_DATA"]
        self.bad_data += len(found) - len(good)
        return good

    @staticmethod
    def _parser() -> Any:
        rx = mav.MAVLink(None)
        rx.robust_parsing = True
        return rx

    # ------------------------------------------------------------ messages

    def heartbeat(self, gimbal: bool = False) -> bytes:
        """HEARTBEAT as a companion computer (or, for the emulator, as a gimbal)."""
        kind = mav.MAV_TYPE_GIMBAL if gimbal else mav.MAV_TYPE_ONBOARD_CONTROLLER
        return self.pack(mav.MAVLink_heartbeat_message(kind, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))

    def set_rates(self, target: tuple[int, int], speeds: Vec3, signs: Vec3) -> bytes:
        """GIMBAL_MANAGER_SET_PITCHYAW with only rates (angles NaN) for LookOut speeds (roll, pitch, yaw)."""
        pitch_rate, yaw_rate = to_wire_rates(speeds, signs)
        msg = mav.MAVLink_gimbal_manager_set_pitchyaw_message(
            target[0], target[1], RATE_FLAGS, 0, math.nan, math.nan, pitch_rate, yaw_rate
        )
        return self.pack(msg)

    def command(self, target: tuple[int, int], command: int, *params: float) -> bytes:
        """COMMAND_LONG `command` with up to seven params (the rest 0)."""
        p = [*params, *([0.0] * (7 - len(params)))]
        return self.pack(mav.MAVLink_command_long_message(target[0], target[1], command, 0, *p))

    def configure(self, target: tuple[int, int], take: bool) -> bytes:
        """DO_GIMBAL_MANAGER_CONFIGURE: put this sender in primary control, or give control back (-3)."""
        sysid, compid = (self.mav.srcSystem, self.mav.srcComponent) if take else (RELEASE_CONTROL,) * 2
        return self.command(target, CONFIGURE, sysid, compid, LEAVE_UNCHANGED, LEAVE_UNCHANGED, 0.0, 0.0, 0.0)

    def message_interval(self, target: tuple[int, int], hz: float) -> bytes:
        """SET_MESSAGE_INTERVAL: GIMBAL_DEVICE_ATTITUDE_STATUS at `hz`."""
        return self.command(target, SET_MESSAGE_INTERVAL, ATTITUDE_STATUS_ID, 1e6 / hz)


def to_wire_rates(speeds: Vec3, signs: Vec3) -> tuple[float, float]:
    """(pitch_rate, yaw_rate) in rad/s, MAVLink's signs, for LookOut speeds (roll, pitch, yaw) in deg/s."""
    return (-math.radians(speeds[1] * signs[1]), math.radians(speeds[2] * signs[2]))


def from_wire_rates(pitch_rate: float, yaw_rate: float) -> Vec3:
    """LookOut speeds (roll, pitch, yaw) in deg/s for wire rates (NaN = 0), before axis signs."""
    pitch = 0.0 if math.isnan(pitch_rate) else -math.degrees(pitch_rate)
    yaw = 0.0 if math.isnan(yaw_rate) else math.degrees(yaw_rate)
    return (0.0, pitch, yaw)


@dataclass(frozen=True, slots=True)
class Attitude:
    """A GIMBAL_DEVICE_ATTITUDE_STATUS in LookOut's axes and signs (before axis_signs), degrees.

    `camera` is roll, pitch, yaw with yaw against north where the gimbal knows it; `joint` has the same
    roll and pitch with yaw against the handle (the vehicle frame), which is what the joint limits bound.
    """

    camera: Vec3
    joint: Vec3
    rates: Vec3  # roll, pitch, yaw deg/s


def quaternion(roll: float, pitch: float, yaw: float) -> list[float]:
    """[w, x, y, z] for MAVLink Euler angles in degrees (yaw-pitch-roll order)."""
    x, y, z, w = Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True).as_quat()
    return [float(w), float(x), float(y), float(z)]


def parse_attitude(msg: Message) -> Attitude:
    """LookOut's reading of one GIMBAL_DEVICE_ATTITUDE_STATUS (MAVLink pitch up -> LookOut pitch down)."""
    w, x, y, z = (float(v) for v in msg.q)
    if not all(math.isfinite(v) for v in (w, x, y, z)) or w * w + x * x + y * y + z * z < 1e-6:
        raise ValueError(f"{ATTITUDE_STATUS}: quaternion {msg.q} is not a rotation")
    yaw, pitch, roll = cast(
        list[float], Rotation.from_quat([x, y, z, w]).as_euler("ZYX", degrees=True).tolist()
    )
    delta = float(getattr(msg, "delta_yaw", math.nan) or math.nan)
    if not math.isfinite(delta):
        delta = 0.0
    delta = math.degrees(delta)
    if msg.flags & YAW_IN_EARTH_FRAME:
        earth, vehicle = yaw, yaw - delta
    else:  # vehicle frame, or (old gimbals) not said: taken as vehicle frame
        earth, vehicle = yaw + delta, yaw
    rates = tuple(
        0.0 if not math.isfinite(v) else math.degrees(v)
        for v in (msg.angular_velocity_x, msg.angular_velocity_y, msg.angular_velocity_z)
    )
    return Attitude(
        camera=(roll, -pitch, _wrap(earth)),
        joint=(roll, -pitch, _wrap(vehicle)),
        rates=(rates[0], -rates[1], rates[2]),
    )


def continuous(att: Attitude, previous: Attitude | None) -> Attitude:
    """`att` with both yaws taken on the turn nearest `previous`'s, so yaw runs on past +-180 deg."""
    if previous is None:
        return att

    def near(yaw: float, last: float) -> float:
        return last + _wrap(yaw - last)

    return replace(
        att,
        camera=(*att.camera[:2], near(att.camera[2], previous.camera[2])),
        joint=(*att.joint[:2], near(att.joint[2], previous.joint[2])),
    )


def attitude_status(codec: MavCodec, t: float, camera: Vec3, joint_yaw: float) -> bytes:
    """The emulator's GIMBAL_DEVICE_ATTITUDE_STATUS for LookOut angles: yaw in the vehicle frame, the
    camera's own yaw as delta_yaw."""
    roll, pitch, yaw = camera
    msg = mav.MAVLink_gimbal_device_attitude_status_message(
        0,
        0,
        int(t * 1000.0) & 0xFFFFFFFF,
        RATE_FLAGS & 0xFFFF,
        quaternion(roll, -pitch, joint_yaw),
        math.nan,
        math.nan,
        math.nan,
        0,
        math.radians(yaw - joint_yaw),
        math.nan,
        0,
    )
    return codec.pack(msg)


def _wrap(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0
