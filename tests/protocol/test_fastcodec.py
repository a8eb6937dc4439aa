"""The fast codec against pymavlink: the same objects (or the same error), the same bytes.

Every message type of the dialect, with random field values within each field's type, is
packed by pymavlink (MAVLink 2, trimmed; MAVLink 1 where the id fits; sometimes signed),
then optionally truncated, extended, corrupted, or given a shorter or longer payload with a
good CRC, and decoded by both decoders: they must
agree on whether it raises (and with what), and else on every attribute of the message and
of its header. Outbound, `FramePacker` must frame what pymavlink's `pack` frames.
"""

from __future__ import annotations

import math
import types
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs_rv import protocol as p
from gcs_rv.protocol.fastcodec import FastDecoder, FramePacker, crc_available, fast_decoder

D = p.load_dialect()
TYPES = sorted(D.mavlink_map)
KEY = bytes(range(32))

_INTS = {
    "uint8_t": (0, 2**8 - 1),
    "int8_t": (-(2**7), 2**7 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint64_t": (0, 2**64 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
}


def _value(kind: str) -> st.SearchStrategy[Any]:
    if kind in _INTS:
        lo, hi = _INTS[kind]
        return st.one_of(st.integers(lo, hi), st.sampled_from([0, lo, hi]))
    if kind == "float":
        return st.floats(width=32)  # NaN and infinities included
    assert kind == "double", kind
    return st.floats()


def _field(cls: Any, name: str, kind: str) -> st.SearchStrategy[Any]:
    n = cls.array_lengths[cls.ordered_fieldnames.index(name)]
    if kind == "char":
        return st.binary(max_size=max(n, 1))
    if n:
        return st.lists(_value(kind), min_size=n, max_size=n)
    return _value(kind)


@st.composite
def messages(draw: st.DrawFn, msg_id: int) -> Any:
    cls = D.mavlink_map[msg_id]
    args = [draw(_field(cls, f, t)) for f, t in zip(cls.fieldnames, cls.fieldtypes, strict=True)]
    return cls(*args)


@st.composite
def frames(draw: st.DrawFn, msg_id: int) -> bytes:
    """A frame of this type as pymavlink packs it, then perhaps damaged."""
    msg = draw(messages(msg_id))
    tx = D.MAVLink(None, draw(st.integers(0, 255)), draw(st.integers(0, 255)))
    tx.seq = draw(st.integers(0, 255))
    version = draw(st.sampled_from(["v2", "v2", "v1", "signed"]))
    if version == "signed":
        tx.signing.secret_key, tx.signing.sign_outgoing = KEY, True
        tx.signing.link_id = draw(st.integers(0, 255))
        tx.signing.timestamp = draw(st.integers(0, 2**40))
    v1 = version == "v1" and msg_id < 256
    frame = bytearray(msg.pack(tx, force_mavlink1=v1))
    damage = draw(
        st.sampled_from(["none", "none", "truncate", "extend", "flip", "length", "refit"])
    )
    if damage == "refit" and version != "signed":  # a payload cut or grown, CRC made good
        head = 6 if v1 else 10
        payload = frame[head:-2][: draw(st.integers(0, 255))]
        payload += draw(st.binary(max_size=255 - len(payload)))
        frame = frame[:head] + payload
        frame[1] = len(payload)
        crc = D.x25crc(frame[1:])
        crc.accumulate(bytes([D.mavlink_map[msg_id].crc_extra]))
        frame += crc.crc.to_bytes(2, "little")
    elif damage == "truncate":
        del frame[draw(st.integers(0, len(frame) - 1)) :]
    elif damage == "extend":
        frame += draw(st.binary(min_size=1, max_size=8))
    elif damage == "flip":
        i = draw(st.integers(0, len(frame) - 1))
        frame[i] ^= draw(st.integers(1, 255))
    elif damage == "length":
        frame[1] = draw(st.integers(0, 255))
    return bytes(frame)


def _same(value: Any) -> Any:
    """A value in a form where NaN equals NaN and 1 differs from 1.0."""
    if isinstance(value, float):
        return ("float", "nan" if math.isnan(value) else value)
    if isinstance(value, list | tuple):
        return [_same(v) for v in value]
    if isinstance(value, dict):
        return {k: _same(v) for k, v in value.items()}
    return (type(value).__name__, value)


def outcome(decode: Any, frame: bytes) -> Any:
    try:
        m = decode(bytearray(frame))
    except Exception as exc:
        return ("raised", type(exc), str(exc))
    return describe(m)


def describe(m: Any) -> Any:
    """Everything of a decoded message: its class, attributes, header, buffers, getters."""
    attrs = {k: _same(v) for k, v in vars(m).items() if k != "_header"}
    return (
        type(m),
        attrs,
        type(m._header),
        vars(m._header),
        _same(m.to_dict()),
        (m.get_type(), m.get_msgId(), m.get_srcSystem(), m.get_srcComponent(), m.get_seq()),
        (bytes(m.get_msgbuf()), bytes(m.get_payload() or b""), m.get_crc(), m.get_signed()),
        (m.get_link_id(), type(m._msgbuf), type(m._payload)),
    )


def decoders() -> tuple[Any, FastDecoder]:
    slow = D.MAVLink(None).decode
    return slow, FastDecoder(D, D.MAVLink(None).decode)


def test_fastcrc_is_what_pymavlink_uses_here() -> None:
    assert crc_available(D)
    assert isinstance(fast_decoder(D, D.MAVLink(None).decode), FastDecoder)


@pytest.mark.parametrize("msg_id", TYPES)
@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_every_type_decodes_as_pymavlink_decodes(msg_id: int, data: st.DataObject) -> None:
    slow, fast = decoders()
    frame = data.draw(frames(msg_id))
    assert outcome(fast, frame) == outcome(slow, frame)


@settings(max_examples=400, deadline=None)
@given(msg_id=st.sampled_from(TYPES), data=st.data())
def test_random_types_decode_as_pymavlink_decodes(msg_id: int, data: st.DataObject) -> None:
    slow, fast = decoders()
    frame = data.draw(frames(msg_id))
    assert outcome(fast, frame) == outcome(slow, frame)


def _no_fallback(frame: bytearray) -> Any:
    raise AssertionError("handed to pymavlink")


@settings(max_examples=300, deadline=None)
@given(
    msg_id=st.sampled_from(TYPES),
    data=st.data(),
    v1=st.booleans(),
    seq=st.integers(0, 255),
)
def test_whole_unsigned_frames_are_decoded_here_not_by_pymavlink(
    msg_id: int, data: st.DataObject, v1: bool, seq: int
) -> None:
    msg = data.draw(messages(msg_id))
    frame = msg.pack(_tx(seq), force_mavlink1=v1 and msg_id < 256)
    fast = FastDecoder(D, _no_fallback)
    assert outcome(fast, frame) == outcome(D.MAVLink(None).decode, frame)


@settings(max_examples=300, deadline=None)
@given(frame=st.binary(max_size=300), head=st.sampled_from([b"", b"\xfd", b"\xfe"]))
def test_noise_decodes_as_pymavlink_decodes(frame: bytes, head: bytes) -> None:
    slow, fast = decoders()
    assert outcome(fast, head + frame) == outcome(slow, head + frame)


def test_an_unknown_id_and_a_bytes_buffer_go_to_pymavlink() -> None:
    slow, fast = decoders()
    msg = D.MAVLink_heartbeat_message(10, 3, 1, 15, 4, 3)
    frame = bytearray(msg.pack(D.MAVLink(None, 1, 1)))
    frame[7:10] = (44999).to_bytes(3, "little")  # not in the dialect: MAVLink_unknown
    assert outcome(fast, bytes(frame))[0] is D.MAVLink_unknown
    assert outcome(fast, bytes(frame)) == outcome(slow, bytes(frame))
    good = msg.pack(D.MAVLink(None, 1, 1))
    with pytest.raises(AttributeError):  # pymavlink appends to the buffer it is given
        fast(good)


SETPOINT = D.MAVLink_set_position_target_local_ned_message


@settings(max_examples=300, deadline=None)
@given(
    msg=messages(D.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED),
    seq=st.integers(0, 255),
    src=st.integers(0, 255),
    comp=st.integers(0, 255),
)
def test_frame_packer_frames_as_pymavlink_packs(msg: Any, seq: int, src: int, comp: int) -> None:
    packer = FramePacker(D, "SET_POSITION_TARGET_LOCAL_NED")
    tx = D.MAVLink(None, src, comp)
    tx.seq = seq
    fields = [getattr(msg, f) for f in SETPOINT.fieldnames]
    frame = msg.pack(tx)
    assert packer.frame(packer.payload(*fields), seq, src, comp) == frame
    # `sealed.pack(...)`, the CRC in the CRC extra's place: header, fields and CRC extra in one
    # pack, for a message whose last field on the wire is not 0 (then MAVLink 2 trims nothing)
    if msg.coordinate_frame != 0:
        wire = [getattr(msg, f) for f in packer.wire_names]
        packed = packer.sealed.pack(
            *packer.head, seq, src, comp, *packer.ids, *wire, packer.crc_extra
        )
        assert packed[:-1] + packer.crc(packed[1:], 0xFFFF).to_bytes(2, "little") == frame


def test_an_all_zero_payload_keeps_one_byte_as_pymavlink_does() -> None:
    packer = FramePacker(D, "SET_POSITION_TARGET_LOCAL_NED")
    msg = SETPOINT(*[0] * len(SETPOINT.fieldnames))
    frame = packer.frame(packer.payload(*[0] * len(SETPOINT.fieldnames)), 7, 255, 190)
    assert frame == msg.pack(_tx(7)) and frame[1] == 1


def _tx(seq: int) -> Any:
    tx = D.MAVLink(None, 255, 190)
    tx.seq = seq
    return tx


def test_frame_packer_refuses_array_messages() -> None:
    with pytest.raises(ValueError, match="array"):
        FramePacker(D, "GCSRV_NEIGHBOUR_LIST")


def _without(**changes: Any) -> Any:
    """A copy of the dialect module as pymavlink would be without fastcrc, or told to
    ignore CRCs (MAV_IGNORE_CRC)."""
    fake = types.ModuleType("fake_dialect")
    fake.__dict__.update(vars(D))
    fake.__dict__.update(changes)
    return fake


@pytest.mark.parametrize("changes", [{"mcrf4xx": None}, {"MAVLINK_IGNORE_CRC": "1"}])
def test_where_pymavlink_does_without_fastcrc_so_do_we(changes: dict[str, Any]) -> None:
    fake = _without(**changes)
    fallback = D.MAVLink(None).decode
    assert not crc_available(fake)
    assert fast_decoder(fake, fallback) is fallback
    assert not FramePacker(fake, "SET_POSITION_TARGET_LOCAL_NED").available
