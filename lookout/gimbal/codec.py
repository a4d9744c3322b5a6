"""SimpleBGC serial framing: v1 and v2 frames, the v2 CRC16, and a resynchronising stream parser."""

from __future__ import annotations

from dataclasses import dataclass, field

V1_START = 0x3E  # '>'
V2_START = 0x24  # '$'
MAX_PAYLOAD = 255
_HEADER = 4  # start, command, size, header checksum


def _crc_table() -> tuple[int, ...]:
    """MSB-first CRC16 table for polynomial 0x8005 (the input bytes are reflected before lookup)."""
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


_TABLE = _crc_table()
_REFLECT = tuple(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc16(data: bytes) -> int:
    """The SimpleBGC v2 CRC16 of `data` (CRC("123456789") == 0xBCDD)."""
    crc = 0
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ _TABLE[((crc >> 8) ^ _REFLECT[byte]) & 0xFF]
    return crc


@dataclass(frozen=True, slots=True)
class Frame:
    """One command frame: command id, payload and the protocol version it came in (1 or 2)."""

    cmd: int
    payload: bytes = b""
    version: int = 2


def _check_fields(cmd: int, payload: bytes) -> None:
    if not 0 <= cmd <= 0xFF:
        raise ValueError(f"command id {cmd} is outside 0..255")
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD}")


def encode_v2(cmd: int, payload: bytes = b"") -> bytes:
    """A complete v2 frame: '$', id, size, header checksum, payload, CRC16 low byte first."""
    _check_fields(cmd, payload)
    size = len(payload)
    body = bytes((cmd, size, (cmd + size) & 0xFF)) + payload
    crc = crc16(body)
    return bytes((V2_START,)) + body + bytes((crc & 0xFF, crc >> 8))


def encode_v1(cmd: int, payload: bytes = b"") -> bytes:
    """A complete v1 frame: '>', id, size, header checksum, payload, payload sum mod 256."""
    _check_fields(cmd, payload)
    size = len(payload)
    return bytes((V1_START, cmd, size, (cmd + size) & 0xFF)) + payload + bytes((sum(payload) & 0xFF,))


def encode(frame: Frame) -> bytes:
    """The wire bytes of `frame` in its own protocol version."""
    return encode_v1(frame.cmd, frame.payload) if frame.version == 1 else encode_v2(frame.cmd, frame.payload)


@dataclass(slots=True)
class ParserStats:
    """Error counters of a FrameParser since it was created."""

    frames: int = 0
    header_errors: int = 0
    checksum_errors: int = 0
    skipped_bytes: int = 0
    discarded_partial: int = 0

    @property
    def errors(self) -> int:
        """Every rejected candidate frame."""
        return self.header_errors + self.checksum_errors + self.discarded_partial


@dataclass(slots=True)
class FrameParser:
    """Incremental frame parser: feed any bytes, get every valid frame; bad input is counted, never raised.

    After a header or checksum failure it rescans from the byte after the false start, so a
    truncated or corrupted frame never hides the valid frame that follows it. A header whose frame
    is still incomplete is given up (one byte dropped, then a rescan) as soon as a complete v2 frame
    starts inside the bytes it claims, or, when `feed` is given the time, once it has waited
    `stall_s`: noise that looks like a header never holds back the frames behind it.
    """

    accept_v1: bool = True
    stall_s: float = 0.05
    stats: ParserStats = field(default_factory=ParserStats)
    _buf: bytearray = field(default_factory=bytearray)
    _since: float | None = None  # when the candidate now at the head of the buffer started waiting

    def feed(self, data: bytes, now: float | None = None) -> list[Frame]:
        """Append `data` (arrived at time `now`, if known) and return the frames completed, in order."""
        self._buf += data
        frames: list[Frame] = []
        buf = self._buf
        starts = (V2_START, V1_START) if self.accept_v1 else (V2_START,)
        pos = 0
        while True:
            start = self._next_start(buf, pos, starts)
            if start < 0:
                self.stats.skipped_bytes += len(buf) - pos
                pos = len(buf)
                break
            self.stats.skipped_bytes += start - pos
            pos = start
            verdict, end = self._candidate(buf, pos)
            if verdict == "frame":
                frames.append(self._frame(buf, pos, end))
                self.stats.frames += 1
                pos = end
                continue
            if verdict != "incomplete":
                if verdict == "header":
                    self.stats.header_errors += 1
                else:
                    self.stats.checksum_errors += 1
                self.stats.skipped_bytes += 1
                pos += 1
                continue
            later = self._complete_v2_after(buf, pos + 1)
            stalled = (
                pos == 0 and now is not None and self._since is not None and now - self._since > self.stall_s
            )
            if later < 0 and not stalled:
                break
            self.stats.discarded_partial += 1  # it cannot be a frame: drop its first byte and rescan
            self.stats.skipped_bytes += 1
            pos += 1
        if pos > 0 or self._since is None:
            self._since = now if len(buf) > pos else None
        del buf[:pos]
        return frames

    def _candidate(self, buf: bytearray, pos: int) -> tuple[str, int]:
        """'frame', 'header' (bad header), 'checksum' or 'incomplete', and the end of the frame."""
        if len(buf) - pos < _HEADER:
            return "incomplete", -1
        cmd, size, hdr = buf[pos + 1], buf[pos + 2], buf[pos + 3]
        if (cmd + size) & 0xFF != hdr:
            return "header", -1
        version = 2 if buf[pos] == V2_START else 1
        end = pos + _HEADER + size + (2 if version == 2 else 1)
        if len(buf) < end:
            return "incomplete", end
        if version == 2:
            crc = crc16(bytes(buf[pos + 1 : pos + _HEADER + size]))
            ok = buf[end - 2] == crc & 0xFF and buf[end - 1] == crc >> 8
        else:
            ok = buf[end - 1] == sum(buf[pos + _HEADER : pos + _HEADER + size]) & 0xFF
        return ("frame" if ok else "checksum"), end

    @staticmethod
    def _frame(buf: bytearray, pos: int, end: int) -> Frame:
        version = 2 if buf[pos] == V2_START else 1
        return Frame(buf[pos + 1], bytes(buf[pos + _HEADER : end - (2 if version == 2 else 1)]), version)

    def _complete_v2_after(self, buf: bytearray, pos: int) -> int:
        """Where the first complete, CRC-valid v2 frame at or after `pos` starts, or -1 (v1's one-byte
        checksum is too weak to overrule a pending frame)."""
        while (pos := buf.find(V2_START, pos)) >= 0:
            if self._candidate(buf, pos)[0] == "frame":
                return pos
            pos += 1
        return -1

    def flush(self) -> list[Frame]:
        """Give up on a pending incomplete frame (the line went idle) and parse what follows it."""
        frames: list[Frame] = []
        while self._buf:
            self.stats.discarded_partial += 1
            self.stats.skipped_bytes += 1
            del self._buf[:1]
            frames += self.feed(b"")
        self._since = None
        return frames

    @property
    def pending(self) -> int:
        """Bytes held back waiting for the rest of a frame."""
        return len(self._buf)

    @staticmethod
    def _next_start(buf: bytearray, pos: int, starts: tuple[int, ...]) -> int:
        found = [i for i in (buf.find(s, pos) for s in starts) if i >= 0]
        return min(found) if found else -1
