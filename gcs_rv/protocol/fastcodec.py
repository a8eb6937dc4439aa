"""pymavlink's decode and pack, with what they work out on every call worked out once.

Why this exists: at 1000 rovers the station decodes a neighbour list and packs a velocity
setpoint per rover per tick, and pymavlink's generic `MAVLink.decode` and `pack` spend most
of their ~10 us re-deriving, frame after frame, what depends on the message type only: the
unpacker, the field order and array slices, which fields are strings, the CRC extra. Here a
plan per message type of the dialect is made once, and the result is the same: `FastDecoder`
returns the very object pymavlink's `decode` would (same class, field values and types,
`_header`, `_msgbuf`, `_payload`, `_crc`, `_signed`, `_link_id`) or raises the same
`MAVError`; `FramePacker` returns the bytes pymavlink's `pack` would, unsigned.

Only the common case is taken here: a well-formed MAVLink 1 or unsigned MAVLink 2 frame in a
bytearray, of a type the dialect knows, whose length byte matches the frame. Everything else
(signed frames, which would reach pymavlink's signing counters; unknown ids; lengths that do
not add up; odd incompat flags; non-bytearray buffers) is handed to pymavlink's own `decode`,
so its behaviour there is kept by construction. pymavlink checks CRCs with fastcrc when it
is installed; without it (or with `MAV_IGNORE_CRC` set) `fast_decoder` returns pymavlink's
`decode` itself and `FramePacker.available` is False.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Callable, Sequence
from operator import itemgetter
from types import ModuleType
from typing import Any

_V1, _V2 = 0xFE, 0xFD
_HEADER_V2 = struct.Struct("<xBBBBBBHB")  # len, incompat, compat, seq, sys, comp, id lo, hi
_HEADER_V2_PACK = struct.Struct("<BBBBBBBHB")
_ZEROS = bytes(256)

Decode = Callable[[bytearray], Any]


def crc_available(dialect: ModuleType) -> bool:
    """Does pymavlink use fastcrc here, and check CRCs at all?"""
    return dialect.mcrf4xx is not None and not dialect.MAVLINK_IGNORE_CRC


class _Plan:
    """What decoding one message type needs, derived from its generated class once."""

    __slots__ = ("build", "cls", "crc_extra", "size", "strings", "unpack", "unpack_from")

    def __init__(self, cls: Any) -> None:
        self.cls = cls
        self.crc_extra = bytes([cls.crc_extra])
        unpacker: struct.Struct = cls.unpacker
        self.size = unpacker.size
        self.unpack, self.unpack_from = unpacker.unpack, unpacker.unpack_from
        # a field's type does not depend on its value: one unpacked zero payload tells which
        # unpacked items are bytes (char and char[N] fields), the strings pymavlink rstrips
        sample = unpacker.unpack(bytes(unpacker.size))
        orders, lengths = cls.orders, cls.lengths
        picks: list[tuple[int, int | None]] = []  # per argument: (item, end of array or None)
        if sum(lengths) == len(lengths):  # as pymavlink tests "no arrays"
            picks = [(order, None) for order in orders]
        else:
            for order in orders:
                n, tip = lengths[order], sum(lengths[:order])
                is_bytes = isinstance(sample[tip], bytes)
                picks.append((tip, None) if n == 1 or is_bytes else (tip, tip + n))
        self.strings = tuple(
            k
            for k, (item, end) in enumerate(picks)
            if end is None and isinstance(sample[item], bytes)
        )
        self.build = _builder(picks)


def _builder(picks: list[tuple[int, int | None]]) -> Callable[[tuple[Any, ...]], list[Any]]:
    """The constructor's arguments from the unpacked tuple, in the order pymavlink passes."""
    if not picks:
        return lambda t: []
    if len(picks) == 1:
        ((only, end),) = picks
        return lambda t: [t[only] if end is None else list(t[only:end])]
    get = itemgetter(*(item if end is None else slice(item, end) for item, end in picks))
    arrays = tuple(k for k, (_, end) in enumerate(picks) if end is not None)
    if not arrays:
        return lambda t: list(get(t))

    def build(t: tuple[Any, ...]) -> list[Any]:
        args = list(get(t))
        for k in arrays:  # the slices are tuples; pymavlink passes lists
            args[k] = list(args[k])
        return args

    return build


@functools.cache
def _plans(dialect: ModuleType) -> dict[int, _Plan]:
    """The plans of a dialect's message types (made once: ~2 ms, and a codec per peer)."""
    return {msg_id: _Plan(cls) for msg_id, cls in dialect.mavlink_map.items()}


class FastDecoder:
    """`decode(frame)`: pymavlink's `MAVLink.decode` for the dialect, planned per type."""

    def __init__(self, dialect: ModuleType, fallback: Decode) -> None:
        self._fallback = fallback
        self._plans = _plans(dialect)
        self._crc = dialect.mcrf4xx
        self._header = dialect.MAVLink_header
        self._error = dialect.MAVError

    def __call__(self, msgbuf: bytearray) -> Any:
        n = len(msgbuf)
        if type(msgbuf) is not bytearray or n < 8:
            return self._fallback(msgbuf)
        magic = msgbuf[0]
        if magic == _V2:
            if n < 12:
                return self._fallback(msgbuf)
            mlen, incompat, compat, seq, src, comp, id_lo, id_hi = _HEADER_V2.unpack_from(msgbuf)
            msg_id = id_lo | id_hi << 16
            head = 10
            if incompat or mlen != n - 12:
                return self._fallback(msgbuf)  # signed (pymavlink's signing path) or malformed
        elif magic == _V1:
            mlen, seq, src, comp, msg_id = msgbuf[1], msgbuf[2], msgbuf[3], msgbuf[4], msgbuf[5]
            incompat = compat = 0
            head = 6
            if mlen != n - 8:
                return self._fallback(msgbuf)
        else:
            return self._fallback(msgbuf)
        plan = self._plans.get(msg_id)
        if plan is None:
            return self._fallback(msgbuf)  # MAVLink_unknown
        end = n - 2
        crc = msgbuf[end] | msgbuf[end + 1] << 8
        crc_calc = self._crc(msgbuf[1:end] + plan.crc_extra, 0xFFFF)
        if crc != crc_calc:
            raise self._error(
                f"invalid MAVLink CRC in msgID {msg_id} 0x{crc:04x} should be 0x{crc_calc:04x}"
            )
        size = plan.size
        if mlen >= size:
            t = plan.unpack_from(msgbuf, head)
        else:  # a MAVLink 2 payload with its trailing zeros trimmed, or a short one
            t = plan.unpack(msgbuf[head:end] + _ZEROS[: size - mlen])
        args = plan.build(t)
        for k in plan.strings:
            args[k] = args[k].rstrip(b"\x00")
        try:
            m = plan.cls(*args)
        except Exception as exc:
            raise self._error(
                f"Unable to instantiate MAVLink message of type {plan.cls} : {exc}"
            ) from exc
        m._signed = False
        m._msgbuf = msgbuf
        m._payload = msgbuf[6:end]
        m._crc = crc
        m._header = self._header(msg_id, incompat, compat, mlen, seq, src, comp)
        return m


def fast_decoder(dialect: ModuleType, fallback: Decode) -> Decode:
    """A `FastDecoder`, or `fallback` (pymavlink's decode) where pymavlink checks CRCs
    without fastcrc or not at all."""
    return FastDecoder(dialect, fallback) if crc_available(dialect) else fallback


class FramePacker:
    """Unsigned MAVLink 2 frames of one message type, byte for byte as pymavlink packs them.

    `payload(*fields)` takes the fields in the generated constructor's order (the
    message's `fieldnames`); `frame(payload, seq, src_system, src_component)` frames it.
    Scalar messages only (no array fields).
    """

    def __init__(self, dialect: ModuleType, name: str) -> None:
        cls = dialect.mavlink_map[getattr(dialect, f"MAVLINK_MSG_ID_{name}")]
        if any(n != 1 for n in cls.lengths) or any(cls.array_lengths):
            raise ValueError(f"{name} has array fields")
        self.available = crc_available(dialect)
        self.msg_id: int = cls.id
        self.crc: Callable[[Any, int], int] = dialect.mcrf4xx
        """MAVLink's CRC (X.25, CRC-16/MCRF4XX): (bytes, initial value) -> the CRC."""
        self._crc_extra = bytes([cls.crc_extra])
        self._pack = cls.unpacker.pack
        wire = [cls.fieldnames.index(f) for f in cls.ordered_fieldnames]
        if len(wire) < 2:
            raise ValueError(f"{name} has fewer than two fields")
        self.wire_order: Callable[[Sequence[Any]], tuple[Any, ...]] = itemgetter(*wire)
        """The fields in the constructor's order -> the fields in wire order."""
        self.wire_names: tuple[str, ...] = tuple(cls.ordered_fieldnames)
        """The fields' names in wire order."""
        self.sealed = struct.Struct(_HEADER_V2_PACK.format + cls.unpacker.format.lstrip("<") + "B")
        """Header, the payload's fields in wire order and the CRC extra, packed at once. Its
        arguments begin with `head`, then the sequence number, source system and component,
        `ids`, and end with `crc_extra`. The frame is its bytes with MAVLink's CRC (of all
        but the magic, the CRC extra included) in the CRC extra's place, for a caller whose
        last field on the wire is never 0, so that MAVLink 2 trims nothing (else the length
        byte would be wrong): `frame(payload(*fields), ...)` then gives the same bytes
        (outbound.VelocityFramer)."""
        self.head = (_V2, cls.unpacker.size, 0, 0)  # magic, length, flags: all but seq on
        self.ids = (self.msg_id & 0xFFFF, self.msg_id >> 16)
        self.crc_extra: int = cls.crc_extra

    def payload(self, *fields: Any) -> bytes:
        """The payload, trailing zeros trimmed as MAVLink 2 does (one byte kept at least)."""
        raw: bytes = self._pack(*self.wire_order(fields))
        return raw.rstrip(b"\x00") or raw[:1]

    def frame(self, payload: bytes, seq: int, src_system: int, src_component: int) -> bytes:
        msg_id = self.msg_id
        body = (
            _HEADER_V2_PACK.pack(
                _V2,
                len(payload),
                0,
                0,
                seq,
                src_system,
                src_component,
                msg_id & 0xFFFF,
                msg_id >> 16,
            )
            + payload
        )
        crc: int = self.crc(body[1:] + self._crc_extra, 0xFFFF)
        return body + crc.to_bytes(2, "little")
