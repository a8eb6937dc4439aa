"""The per-peer codec: exact framing, resynchronisation after noise, counters, signing."""

from __future__ import annotations

import random
from typing import Any

import pytest

from gcs_rv import protocol as p
from gcs_rv.link import PeerCodec, SigningConfig
from gcs_rv.link.signing import timestamp_from_unix
from tests.link.helpers import dialect, every_dialect_message, garbage, mark_of, marked, packer

KEY = SigningConfig.key_from_passphrase("rendezvous")
NOW = 1_750_000_000.0


def receiver(datagram: bool, signing: SigningConfig | None = None) -> PeerCodec:
    return PeerCodec(
        dialect(), 255, 190, datagram=datagram, signing=signing, wall_clock=lambda: NOW
    )


def test_every_dialect_message_round_trips_with_own_sequence_numbers() -> None:
    tx, rx = packer(), receiver(datagram=False)
    msgs = every_dialect_message()
    frames = [tx.pack(m) for m in msgs]
    assert [f[4] for f in frames] == [i % 256 for i in range(len(msgs))]
    got = rx.feed(b"".join(frames))
    assert [bytes(g.get_msgbuf()) for g in got] == frames
    assert rx.counters.frames_ok == len(msgs)
    assert rx.counters.rejected == 0


def test_a_stream_split_anywhere_decodes_the_same() -> None:
    tx, rx = packer(), receiver(datagram=False)
    stream = b"".join(tx.pack(m) for m in every_dialect_message())
    got: list[Any] = []
    for i in range(0, len(stream), 7):
        got += rx.feed(stream[i : i + 7])
    assert len(got) == len(every_dialect_message())
    assert rx.pending_bytes == 0


def _interleave(seed: int, n_valid: int, n_garbage: int) -> tuple[list[bytes], list[bytes]]:
    rnd = random.Random(seed)
    tx = packer()
    valid = [tx.pack(marked(i)) for i in range(n_valid)]
    items = [*(("v", f) for f in valid), *(("g", garbage(rnd, valid)) for _ in range(n_garbage))]
    order = [items[i] for i in range(n_valid)]
    for g in items[n_valid:]:
        order.insert(rnd.randrange(len(order) + 1), g)
    return valid, [data for _, data in order]


@pytest.mark.parametrize("datagram", [False, True])
def test_ten_thousand_garbage_frames_lose_no_valid_message(datagram: bool) -> None:
    valid, pieces = _interleave(seed=3, n_valid=2000, n_garbage=10_000)
    rx = receiver(datagram)
    got: list[Any] = []
    if datagram:
        for piece in pieces:
            got += rx.feed(piece)
    else:
        stream, rnd = b"".join(pieces), random.Random(4)
        i = 0
        while i < len(stream):
            step = rnd.randrange(1, 600)
            got += rx.feed(stream[i : i + step])
            i += step
    wanted = set(valid)
    marks = [mark_of(m) for m in got if bytes(m.get_msgbuf()) in wanted]
    assert marks == list(range(2000))
    assert len(got) - len(marks) <= 2  # a 16-bit CRC lets a rare corrupted frame through
    c = rx.counters
    assert c.bad_crc + c.unknown_id + c.truncated + c.bad_header > 5000
    assert c.junk_bytes > 0


def test_unknown_ids_truncation_and_absurd_values_are_counted_not_raised() -> None:
    tx, rx = packer(), receiver(datagram=True)
    good = tx.pack(marked(0))
    unknown = bytearray(good)
    unknown[7:10] = (44999).to_bytes(3, "little")
    (page,) = p.encode_neighbour_list(7, 1.0, [], list_seq=0)
    page.page = 3  # page 3 of 1
    absurd = tx.pack(page)
    assert rx.feed(bytes(unknown) + good[:-1]) == []
    assert rx.feed(absurd) == []
    assert len(rx.feed(good)) == 1
    c = rx.counters
    assert (c.unknown_id, c.truncated, c.bad_value, c.frames_ok) == (1, 1, 1, 1)


def signer(key: bytes, system_id: int = 7) -> PeerCodec:
    return PeerCodec(
        dialect(), system_id, 1, datagram=True, signing=SigningConfig(key), wall_clock=lambda: NOW
    )


def test_signed_frames_are_accepted_and_bad_ones_rejected_and_counted() -> None:
    rx = receiver(datagram=True, signing=SigningConfig(KEY))
    good, other_key, unsigned = signer(KEY), signer(bytes(32), 8), packer(9, 1)
    assert len(rx.feed(good.pack(marked(1)))) == 1
    frame = good.pack(marked(2))
    assert frame[2] & 1
    assert len(frame) == 10 + frame[1] + 2 + 13
    assert len(rx.feed(frame)) == 1
    assert rx.feed(frame) == []  # replayed: same timestamp
    assert rx.feed(other_key.pack(marked(3))) == []
    assert rx.feed(unsigned.pack(marked(4))) == []
    c = rx.counters
    assert (c.frames_ok, c.replayed, c.bad_signature, c.unsigned_rejected) == (2, 1, 1, 1)
    assert c.rejected_by_reason() == {"replayed": 1, "bad_signature": 1, "unsigned_rejected": 1}


def test_a_tampered_signed_frame_is_not_accepted() -> None:
    rx = receiver(datagram=True, signing=SigningConfig(KEY))
    frame = bytearray(signer(KEY).pack(marked(1)))
    frame[-1] ^= 0xFF  # signature byte: CRC still valid
    assert rx.feed(bytes(frame)) == []
    assert rx.counters.bad_signature == 1


def test_allow_lists_admit_links_that_cannot_sign() -> None:
    policy = SigningConfig(KEY, allow_unsigned_systems=frozenset({9}))
    rx = receiver(datagram=True, signing=policy)
    assert len(rx.feed(packer(9, 1).pack(marked(1)))) == 1
    radio = dialect().MAVLink_radio_status_message(200, 190, 100, 0, 0, 0, 0)
    assert len(rx.feed(packer(51, 68).pack(radio))) == 1
    assert rx.counters.unsigned_accepted == 2


def test_an_old_new_stream_is_refused() -> None:
    rx = receiver(datagram=True, signing=SigningConfig(KEY))
    stale = PeerCodec(
        dialect(), 7, 1, datagram=True, signing=SigningConfig(KEY), wall_clock=lambda: NOW - 120.0
    )
    assert rx.feed(stale.pack(marked(1))) == []
    assert rx.counters.too_old == 1
    assert timestamp_from_unix(1420070401.0) == 100_000


def test_key_from_file_takes_raw_hex_or_a_passphrase(tmp_path: Any) -> None:
    raw, hexed, phrase = tmp_path / "raw", tmp_path / "hex", tmp_path / "phrase"
    raw.write_bytes(KEY)
    hexed.write_text(KEY.hex() + "\n")
    phrase.write_text("rendezvous\n")
    assert {SigningConfig.key_from_file(f) for f in (raw, hexed, phrase)} == {KEY}
