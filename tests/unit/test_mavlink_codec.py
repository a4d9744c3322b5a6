"""MAVLink gimbal v2 codec: frames and CRCs computed by hand from the protocol definition, signs, attitude."""

from __future__ import annotations

import math
import struct

import pytest

from lookout.errors import GimbalConnectionError
from lookout.gimbal.mavlink import codec as m
from lookout.gimbal.mavlink.driver import Endpoint, parse_address


def x25(data: bytes, crc: int = 0xFFFF) -> int:
    """MAVLink's CRC-16/MCRF4XX (X.25), the accumulate step of checksum.h written out."""
    for byte in data:
        tmp = (byte ^ crc) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def crc_extra(name: str, fields: list[tuple[str, str, int]]) -> int:
    """CRC_EXTRA from a message definition: name, then 'type name ' per non-extension field in wire order
    (largest type first, stable), with the array length byte after arrays; the two CRC bytes xored."""
    crc = x25(f"{name} ".encode())
    for ftype, fname, length in fields:
        crc = x25(f"{ftype} {fname} ".encode(), crc)
        if length:
            crc = x25(bytes([length]), crc)
    return (crc & 0xFF) ^ (crc >> 8)


# common.xml, GIMBAL_MANAGER_SET_PITCHYAW (287), in wire order.
SET_PITCHYAW = [
    ("uint32_t", "flags", 0),
    ("float", "pitch", 0),
    ("float", "yaw", 0),
    ("float", "pitch_rate", 0),
    ("float", "yaw_rate", 0),
    ("uint8_t", "target_system", 0),
    ("uint8_t", "target_component", 0),
    ("uint8_t", "gimbal_device_id", 0),
]
# GIMBAL_DEVICE_ATTITUDE_STATUS (285) less its extensions (delta_yaw, delta_yaw_velocity, gimbal_device_id).
ATTITUDE_STATUS = [
    ("uint32_t", "time_boot_ms", 0),
    ("float", "q", 4),
    ("float", "angular_velocity_x", 0),
    ("float", "angular_velocity_y", 0),
    ("float", "angular_velocity_z", 0),
    ("uint32_t", "failure_flags", 0),
    ("uint16_t", "flags", 0),
    ("uint8_t", "target_system", 0),
    ("uint8_t", "target_component", 0),
]


def test_x25_check_value() -> None:
    assert x25(b"123456789") == 0x6F91  # CRC-16/MCRF4XX's published check value


def test_crc_extra_from_the_definitions() -> None:
    assert crc_extra("GIMBAL_MANAGER_SET_PITCHYAW", SET_PITCHYAW) == 1
    assert crc_extra("GIMBAL_DEVICE_ATTITUDE_STATUS", ATTITUDE_STATUS) == 137


def test_rate_setpoint_frame_built_by_hand() -> None:
    codec = m.MavCodec()  # system 1, component 191, first sequence number 0
    wire = codec.set_rates((1, 154), speeds=(0.0, 10.0, 20.0), signs=(1.0, 1.0, 1.0))
    # LookOut pitch +10 deg/s is down: MAVLink pitch_rate is negative (positive = up); yaw right stays +.
    payload = struct.pack(
        "<IffffBBB", 4 | 8 | 32, math.nan, math.nan, -math.radians(10.0), math.radians(20.0), 1, 154, 0
    )
    payload = payload.rstrip(b"\x00")  # MAVLink 2 drops trailing zero bytes of the payload
    header = bytes([0xFD, len(payload), 0, 0, 0, 1, 191]) + (287).to_bytes(3, "little")
    crc = x25(header[1:] + payload + bytes([crc_extra("GIMBAL_MANAGER_SET_PITCHYAW", SET_PITCHYAW)]))
    assert wire == header + payload + crc.to_bytes(2, "little")
    (msg,) = m.MavCodec().parse(wire, datagram=True)
    assert msg.get_type() == "GIMBAL_MANAGER_SET_PITCHYAW"
    assert m.from_wire_rates(msg.pitch_rate, msg.yaw_rate) == pytest.approx((0.0, 10.0, 20.0))


def test_a_broken_crc_is_dropped_and_counted() -> None:
    codec = m.MavCodec()
    wire = bytearray(codec.set_rates((1, 154), (0.0, 0.0, 5.0), (1.0, 1.0, 1.0)))
    wire[-1] ^= 0x01
    rx = m.MavCodec()
    assert rx.parse(bytes(wire), datagram=True) == []
    assert rx.bad_data == 1


def test_a_noisy_datagram_cannot_swallow_the_next() -> None:
    good = m.MavCodec().heartbeat()
    rx = m.MavCodec()
    assert rx.parse(b"\xfd\xff" + bytes(20), datagram=True) == []  # a header announcing 255 bytes
    assert [x.get_type() for x in rx.parse(good, datagram=True)] == ["HEARTBEAT"]


def test_attitude_status_round_trip_in_lookout_signs() -> None:
    tx = m.MavCodec(component=m.GIMBAL_COMPONENT)
    wire = m.attitude_status(tx, 1.5, camera=(2.0, 15.0, 40.0), joint_yaw=30.0)
    (msg,) = m.MavCodec().parse(wire)
    assert msg.flags & m.YAW_IN_VEHICLE_FRAME
    assert msg.q[1] != 0.0 or msg.q[2] != 0.0
    # On the wire pitch is up-positive: LookOut's 15 deg down is -15 there.
    assert math.degrees(math.asin(2 * (msg.q[0] * msg.q[2] - msg.q[3] * msg.q[1]))) == pytest.approx(-15.0)
    att = m.parse_attitude(msg)
    assert att.camera == pytest.approx((2.0, 15.0, 40.0), abs=1e-4)
    assert att.joint == pytest.approx((2.0, 15.0, 30.0), abs=1e-4)


def test_a_zero_quaternion_is_refused() -> None:
    msg = m.mav.MAVLink_gimbal_device_attitude_status_message(
        0, 0, 0, 0, [0.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0, math.nan, math.nan, 0
    )
    with pytest.raises(ValueError, match="not a rotation"):
        m.parse_attitude(msg)


def test_address_forms() -> None:
    assert parse_address("udp:127.0.0.1:14550") == Endpoint("udp", "127.0.0.1", 14550)
    assert parse_address("udpin:0.0.0.0:14550") == Endpoint("udp", "0.0.0.0", 14550)
    assert parse_address("udpout:192.168.1.10:14555") == Endpoint("udpout", "192.168.1.10", 14555)
    assert parse_address("/dev/ttyUSB0") == Endpoint("serial", path="/dev/ttyUSB0")
    assert parse_address("serial:/dev/ttyAMA0") == Endpoint("serial", path="/dev/ttyAMA0")
    for bad in ("udp:14550", "udp:host:port", "tcp:1.2.3.4:5760", "COM3"):
        with pytest.raises(GimbalConnectionError, match="expected udp:HOST:PORT"):
            parse_address(bad)


def test_yaw_runs_on_past_half_a_turn() -> None:
    tx, rx = m.MavCodec(component=m.GIMBAL_COMPONENT), m.MavCodec()
    previous = None
    yaws = []
    for yaw in (150.0, 175.0, 200.0, 260.0, 360.0, 250.0, 170.0):  # a pan through +-180 and back
        (msg,) = rx.parse(m.attitude_status(tx, 0.0, camera=(0.0, 0.0, yaw), joint_yaw=yaw))
        previous = m.continuous(m.parse_attitude(msg), previous)
        yaws.append((previous.camera[2], previous.joint[2]))
    assert [c for c, _ in yaws] == pytest.approx([150.0, 175.0, 200.0, 260.0, 360.0, 250.0, 170.0], abs=1e-3)
    assert [j for _, j in yaws] == pytest.approx([c for c, _ in yaws], abs=1e-3)
