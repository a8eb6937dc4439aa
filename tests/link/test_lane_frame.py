"""The codec's one-frame way for the raw lane (`feed_lane_frame`) against its general `feed`.

Two codecs, in the same state, are given the same datagram: one by `feed_lane_frame` (and,
when that declines, by `feed`, as the link does), the other by `feed` alone. What comes out,
the counters and the partial-frame buffer must be equal; a decline must change nothing. The
datagrams: sound neighbour-list frames, frames damaged anywhere, two frames in one datagram,
a frame whose payload the check refuses, a frame of a type outside the lane, MAVLink 1, signed
frames, on datagram and stream codecs, after a partial frame buffered or not.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.link import PeerCodec, SigningConfig
from gcs_rv.link.codec import RawCheck
from gcs_rv.protocol import load_dialect
from gcs_rv.protocol.validate import RAW_VALIDATORS

D = load_dialect()
LIST_ID = D.MAVLINK_MSG_ID_GCSRV_NEIGHBOUR_LIST
LANE: dict[int, RawCheck] = {
    LIST_ID: (bytes([D.mavlink_map[LIST_ID].crc_extra]), RAW_VALIDATORS[LIST_ID])
}
KEY = SigningConfig.key_from_passphrase("rendezvous")
NOW = 1_750_000_000.0


def _list(seq: int, count: int, bad: bool) -> Any:
    ids = [1 + (i % 250) for i in range(count)] + [0] * (30 - count)
    quality = [101 if bad else 50] + [50] * 29
    return D.MAVLink_gcsrv_neighbour_list_message(
        100 * seq, seq, 3, 0, 1, count, ids, [1234] * 30, [-6000] * 30, [100] * 30, quality, 0
    )


@st.composite
def datagrams(draw: st.DrawFn) -> tuple[bytes, bytes]:
    """(a prefix fed before, the datagram)."""
    signed = draw(st.integers(0, 5)) == 0
    tx = PeerCodec(D, 3, 191, datagram=True, signing=SigningConfig(KEY) if signed else None)
    tx._seq = draw(st.integers(0, 255))
    kind = draw(st.sampled_from(["list", "list", "bad value", "heartbeat", "v1"]))
    count = draw(st.integers(0, 30))
    if kind == "heartbeat":
        frame = tx.pack(D.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3))
    elif kind == "v1":
        v1 = D.MAVLink(None, 3, 191)
        v1.WIRE_PROTOCOL_VERSION = "1.0"
        frame = D.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3).pack(v1, force_mavlink1=True)
    else:
        frame = tx.pack(_list(draw(st.integers(0, 65535)), count, kind == "bad value"))
    b = bytearray(frame)
    how = draw(st.sampled_from(["none", "none", "flip", "flags", "cut", "grow", "two", "junk"]))
    if how == "flip":
        b[draw(st.integers(0, len(b) - 1))] ^= 1 << draw(st.integers(0, 7))
    elif how == "flags" and b[0] == 0xFD:  # impossible incompat flags, the CRC made good
        b[2] = draw(st.sampled_from([2, 3, 0x80]))
        body = len(b) - 2 - (13 if frame[2] & 1 else 0)
        crc = D.x25crc(bytes(b[1:body]) + bytes([D.mavlink_map[LIST_ID].crc_extra])).crc
        b[body : body + 2] = crc.to_bytes(2, "little")
    elif how == "cut":
        b = b[: draw(st.integers(0, len(b) - 1))]
    elif how == "grow":
        b += bytes(draw(st.integers(1, 3)))
    elif how == "two":
        b += frame
    elif how == "junk":
        b = bytearray(draw(st.binary(max_size=3))) + b
    prefix = frame[: draw(st.integers(0, len(frame) - 1))] if draw(st.booleans()) else b""
    return prefix, bytes(b)


def _codec(datagram: bool, signing: bool) -> PeerCodec:
    config = SigningConfig(KEY, require_signed=False) if signing else None
    return PeerCodec(D, 255, 190, datagram=datagram, signing=config, wall_clock=lambda: NOW)


@settings(max_examples=1000, deadline=None)
@given(datagrams(), st.booleans(), st.booleans())
def test_the_one_frame_way_gives_what_feed_gives(
    sent: tuple[bytes, bytes], datagram: bool, signing: bool
) -> None:
    prefix, data = sent
    fast, plain = _codec(datagram, signing), _codec(datagram, signing)
    if prefix:
        assert fast.feed(prefix, LANE) == plain.feed(prefix, LANE)
    before = (dataclasses.astuple(fast.counters), fast.pending_bytes)
    frame = fast.feed_lane_frame(data, LANE)
    want = plain.feed(data, LANE)
    if frame is None:
        assert (dataclasses.astuple(fast.counters), fast.pending_bytes) == before
        got = fast.feed(data, LANE)
    else:
        got = [frame]
    assert [_plain(m) for m in got] == [_plain(m) for m in want]
    assert fast.counters == plain.counters
    assert fast.pending_bytes == plain.pending_bytes


def test_the_usual_datagram_takes_the_one_frame_way() -> None:
    """A sound, unsigned list alone in its datagram is taken by `feed_lane_frame` (else the
    test above would hold of a way that always declines)."""
    tx = PeerCodec(D, 3, 191, datagram=True)
    for datagram in (True, False):
        rx = _codec(datagram, signing=False)
        data = tx.pack(_list(7, 5, bad=False))
        frame = rx.feed_lane_frame(data, LANE)
        assert frame is not None
        assert frame[:4] == (3, 191, data[4], LIST_ID)
        assert rx.counters.frames_ok == 1 and rx.counters.bytes_in == len(data)
        assert rx.feed_lane_frame(tx.pack(_list(8, 5, bad=True)), LANE) is None


def _plain(msg: Any) -> Any:
    if type(msg) is tuple:
        src, comp, seq, msg_id, payload = msg
        return (src, comp, seq, msg_id, bytes(payload))
    return bytes(msg.get_msgbuf())
