"""The link's decode path on any bytes (hypothesis): it never raises, hands on only frames
that decode and pass the dialect's checks, counts every byte, resynchronises after a damaged
frame, and frames a byte stream the same however the stream is cut into reads."""

from __future__ import annotations

from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.link import PeerCodec
from gcs_rv.link.codec import MAX_FRAME_LEN
from gcs_rv.protocol.validate import validate
from tests.link.helpers import every_dialect_message, marked
from tests.security.frames import dialect, raw_page, sender

TX = sender(7)
VALID = [TX.pack(m) for m in [*every_dialect_message(), *(marked(i) for i in range(8))]]
# frames that pass the CRC but not the dialect's checks (the codec must count them bad_value)
ABSURD = [
    TX.pack(raw_page(7, [(0, 0, -5000)])),
    TX.pack(raw_page(7, [(3, 18001, -5000)])),
    TX.pack(raw_page(255, [(3, 0, -5000)])),
    TX.pack(raw_page(7, [(3, 0, -5000)], count=31)),
]


def receiver(datagram: bool) -> PeerCodec:
    return PeerCodec(dialect(), 255, 190, datagram=datagram)


@st.composite
def damaged(draw: st.DrawFn) -> bytes:
    """A valid or absurd frame, then bit-flipped, truncated, re-lengthed or re-CRC'd."""
    frame = bytearray(draw(st.sampled_from(VALID + ABSURD)))
    kind = draw(st.sampled_from(["flip", "truncate", "length", "crc", "extend", "none"]))
    if kind == "flip":
        for at in draw(st.lists(st.integers(0, len(frame) - 1), min_size=1, max_size=4)):
            frame[at] ^= 1 << draw(st.integers(0, 7))
    elif kind == "truncate":
        frame = frame[: draw(st.integers(0, len(frame) - 1))]
    elif kind == "length":
        frame[1] = draw(st.integers(0, 255))
    elif kind == "crc":
        frame[-2:] = draw(st.binary(min_size=2, max_size=2))
    elif kind == "extend":
        frame += draw(st.binary(min_size=1, max_size=40))
    return bytes(frame)


chunks = st.lists(
    st.one_of(st.binary(max_size=300), damaged(), st.sampled_from(VALID)), max_size=12
)


def _check_out(codec: PeerCodec, out: list[Any], fed: int) -> None:
    for msg in out:
        validate(msg)  # raises if an absurd field got through
    c = codec.counters
    assert c.bytes_in == fed
    assert c.frames_ok == len(out)


@settings(max_examples=300, deadline=None)
@given(grams=chunks)
def test_datagrams_of_anything(grams: list[bytes]) -> None:
    codec = receiver(datagram=True)
    out = [m for g in grams for m in codec.feed(g)]
    _check_out(codec, out, sum(map(len, grams)))
    assert codec.pending_bytes == 0  # a datagram never leaves a partial frame behind
    whole = [g for g in grams if g in VALID]
    assert len(out) >= len(whole)  # every valid datagram, whatever came before it


@settings(max_examples=300, deadline=None)
@given(parts=chunks, cuts=st.lists(st.integers(1, 64), min_size=1, max_size=40))
def test_a_stream_is_framed_the_same_however_it_is_cut(parts: list[bytes], cuts: list[int]) -> None:
    stream = b"".join(parts)
    whole = receiver(datagram=False)
    msgs = whole.feed(stream)
    _check_out(whole, msgs, len(stream))
    at_once = [bytes(m.get_msgbuf()) for m in msgs]
    pieces = receiver(datagram=False)
    got: list[bytes] = []
    i, k = 0, 0
    while i < len(stream):
        step = cuts[k % len(cuts)]
        got += [bytes(m.get_msgbuf()) for m in pieces.feed(stream[i : i + step])]
        i, k = i + step, k + 1
    assert got == at_once
    assert pieces.counters.rejected == whole.counters.rejected


@settings(max_examples=300, deadline=None)
@given(bad=damaged(), before=st.sampled_from(VALID), after=st.sampled_from(VALID))
def test_the_frame_after_a_damaged_one_arrives(bad: bytes, before: bytes, after: bytes) -> None:
    """In a stream, a damaged header holds the frames behind it until the bytes it claims
    have arrived (at most one frame's length: a stream cannot know sooner); then each
    frame behind it is found again."""
    codec = receiver(datagram=False)
    tail = before * (1 + MAX_FRAME_LEN // len(before))
    out = [bytes(m.get_msgbuf()) for m in codec.feed(before + bad + after + tail)]
    assert out[0] == before
    assert after in out[1:]
    assert out[-1] == before


def test_absurd_frames_are_counted_as_bad_values() -> None:
    codec = receiver(datagram=True)
    for frame in ABSURD:
        assert codec.feed(frame) == []
    assert codec.counters.rejected_by_reason() == {"bad_value": len(ABSURD)}
