"""DJI R SDK codec: CRCs and frames computed by hand from the protocol document's rules."""

from __future__ import annotations

import struct

import pytest

from lookout.errors import GimbalProtocolError
from lookout.gimbal.dji import codec as d

# The example frame of the R SDK protocol document (section 3.3): position control of yaw 3.2,
# roll 4.8, pitch 6.4 deg, absolute, in 2 s; seq 0x1122. Also used by other public implementations.
DOC_EXAMPLE = bytes.fromhex("AA1A0003000000002211A2420E0020003000400001147B4097BE")


def _crc_bitwise(data: bytes, init: int, poly: int) -> int:
    """A reflected CRC one bit at a time, straight from the definition (no table), no final xor."""
    crc = init
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ poly if crc & 1 else crc >> 1
    return crc


def test_crcs_match_the_bitwise_definition_from_0x3aa3() -> None:
    data = bytes(range(40)) + b"\xff\x00\xaa"
    assert d.crc16(data) == _crc_bitwise(data, 0x3AA3, 0xA001)
    assert d.crc32(data) == _crc_bitwise(data, 0x3AA3, 0xEDB88320)
    assert d.crc16(b"") == 0x3AA3
    assert d.crc32(b"") == 0x3AA3


def test_the_documents_example_frame_checks_and_decodes() -> None:
    assert d.crc16(DOC_EXAMPLE[:10]) == 0x42A2
    assert d.crc32(DOC_EXAMPLE[:-4]) == 0xBE97407B
    frame = d.decode(DOC_EXAMPLE)
    assert (frame.cmd_set, frame.cmd_id, frame.seq, frame.cmd_type) == (0x0E, 0x00, 0x1122, 0x03)
    pos = d.parse_position(frame.data)
    assert (pos.yaw, pos.roll, pos.pitch, pos.absolute) == pytest.approx((3.2, 4.8, 6.4, True))
    assert pos.time_s == pytest.approx(2.0)
    assert d.encode(d.DjiFrame(0x0E, 0x00, d.build_position(3.2, 4.8, 6.4, True, 2.0), 0x1122)) == DOC_EXAMPLE


def test_speed_frame_built_by_hand_from_the_layout() -> None:
    # yaw +10 deg/s, roll 0, pitch -5.5 deg/s, take over, do not consider focal length; seq 7.
    data = struct.pack("<hhhB", 100, 0, -55, 0x88)
    length = 12 + 2 + len(data) + 4
    head = bytes((0xAA, length & 0xFF, length >> 8, 0x03, 0x00, 0, 0, 0, 7, 0))
    head += struct.pack("<H", _crc_bitwise(head, 0x3AA3, 0xA001))
    body = head + b"\x0e\x01" + data
    expected = body + struct.pack("<I", _crc_bitwise(body, 0x3AA3, 0xEDB88320))
    assert d.encode(d.DjiFrame(0x0E, 0x01, d.build_speed(10.0, 0.0, -5.5), seq=7)) == expected
    assert len(expected) == 25
    speed = d.parse_speed(d.decode(expected).data)
    assert (speed.yaw_dps, speed.roll_dps, speed.pitch_dps, speed.take_over) == pytest.approx(
        (10.0, 0, -5.5, True)
    )
    assert not d.parse_speed(d.build_speed(0, 0, 0, take_over=False)).take_over
    assert d.build_speed(0, 0, 0, take_over=False)[6] == 0x08  # bit 7 clear: release


def test_speeds_saturate_at_360_dps() -> None:
    speed = d.parse_speed(d.build_speed(1000.0, -1000.0, 12.34))
    assert (speed.yaw_dps, speed.roll_dps, speed.pitch_dps) == pytest.approx((360.0, -360.0, 12.3))


def test_can_chunks_are_at_most_8_bytes_in_order() -> None:
    chunks = d.can_chunks(DOC_EXAMPLE)
    assert [len(c) for c in chunks] == [8, 8, 8, 2]
    assert b"".join(chunks) == DOC_EXAMPLE


def test_parser_resyncs_after_noise_and_bad_crcs() -> None:
    good = d.encode(d.DjiFrame(0x0E, 0x02, d.build_angle_query(d.AngleKind.JOINT), seq=9))
    broken = bytearray(good)
    broken[15] ^= 0x40  # data byte: CRC-32 fails
    parser = d.DjiParser()
    frames = []
    stream = b"\x00\xaa\x13" + bytes(broken) + b"\xaa\xaa\xff" + DOC_EXAMPLE + good
    for i in range(0, len(stream), 3):  # arriving in pieces
        frames += parser.feed(stream[i : i + 3])
    assert [f.seq for f in frames] == [0x1122, 9]
    assert parser.stats.errors >= 2


def test_angle_reply_round_trip_and_errors() -> None:
    angles = d.Angles(0, d.AngleKind.ATTITUDE, yaw=-179.9, roll=1.5, pitch=30.0)
    back = d.parse_angles(d.build_angles(angles))
    assert back.kind == d.AngleKind.ATTITUDE
    assert (back.yaw, back.roll, back.pitch) == pytest.approx((-179.9, 1.5, 30.0))
    with pytest.raises(GimbalProtocolError, match="expected 8"):
        d.parse_angles(b"\x00")
    with pytest.raises(GimbalProtocolError, match="CRC-32"):
        d.decode(DOC_EXAMPLE[:-1] + b"\x00")
    with pytest.raises(GimbalProtocolError, match="length field"):
        d.decode(DOC_EXAMPLE + b"\x00")
