"""The codec with the fast decoder against the codec with pymavlink's: the same stream in,
the same messages and the same counters out, noise, damage and signing included."""

from __future__ import annotations

import dataclasses
import random
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.link import PeerCodec, SigningConfig
from gcs_rv.protocol.fastcodec import FastDecoder
from tests.link.helpers import dialect, every_dialect_message, garbage, marked, packer
from tests.protocol.test_fastcodec import describe

KEY = SigningConfig.key_from_passphrase("rendezvous")
NOW = 1_750_000_000.0


def _pair(datagram: bool, signing: SigningConfig | None) -> tuple[PeerCodec, PeerCodec]:
    return tuple(  # type: ignore[return-value]
        PeerCodec(
            dialect(),
            255,
            190,
            datagram=datagram,
            signing=signing,
            wall_clock=lambda: NOW,
            fast_decode=fast,
        )
        for fast in (True, False)
    )


def _summary(msgs: list[Any]) -> list[Any]:
    return [describe(m) for m in msgs]


def _stream(seed: int, signed: bool) -> list[bytes]:
    rnd = random.Random(seed)
    tx = packer()
    if signed:
        tx = PeerCodec(
            dialect(), 7, 191, datagram=False, signing=SigningConfig(KEY), wall_clock=lambda: NOW
        )
    valid = [tx.pack(m) for m in every_dialect_message()] + [tx.pack(marked(i)) for i in range(40)]
    pieces = list(valid)
    for _ in range(120):
        pieces.insert(rnd.randrange(len(pieces) + 1), garbage(rnd, valid))
    return pieces


@pytest.mark.parametrize("datagram", [True, False])
@pytest.mark.parametrize("signed", [False, True])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), chunk=st.integers(1, 600))
def test_fast_and_pymavlink_codecs_agree(
    datagram: bool, signed: bool, seed: int, chunk: int
) -> None:
    signing = SigningConfig(KEY, require_signed=signed) if signed else None
    fast, slow = _pair(datagram, signing)
    pieces = _stream(seed, signed)
    if not datagram:
        stream = b"".join(pieces)
        pieces = [stream[i : i + chunk] for i in range(0, len(stream), chunk)]
    got_fast = [m for piece in pieces for m in fast.feed(piece)]
    got_slow = [m for piece in pieces for m in slow.feed(piece)]
    assert _summary(got_fast) == _summary(got_slow)
    assert dataclasses.asdict(fast.counters) == dataclasses.asdict(slow.counters)
    assert fast.counters.frames_ok > 0


def test_the_codec_decodes_with_the_fast_decoder_and_no_secret_key() -> None:
    signing = SigningConfig(KEY)
    codec = PeerCodec(dialect(), 255, 190, datagram=True, signing=signing)
    assert isinstance(codec._decode, FastDecoder)
    # pymavlink checks signatures only with a secret key: ours are checked by the codec
    assert codec._rx.signing.secret_key is None
    slow = PeerCodec(dialect(), 255, 190, datagram=True, fast_decode=False)
    assert not isinstance(slow._decode, FastDecoder)
