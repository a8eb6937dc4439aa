"""MAVLink 2 message signing: keys, and the check of received signatures (sans-IO).

Why this exists: signing is optional but, once on, it must be strict and visible: a frame
from a peer that is unsigned, wrongly signed or replayed is rejected and counted. pymavlink
signs what we send; the check of what we receive lives here, apart from pymavlink's decoder,
so the codec can tell a bad signature (a valid frame we refuse) from a bad CRC (noise).
Time is the caller's: timestamps are derived from an injected wall clock.
"""

from __future__ import annotations

import enum
import hashlib
import hmac
from dataclasses import dataclass, field
from pathlib import Path

# MAVLink signing timestamps count 10 us since 2015-01-01 00:00:00 UTC.
SIGNING_EPOCH_UNIX_S = 1420070400
_TICKS_PER_S = 100_000
# A new stream may start at most one minute behind our own timestamp (MAVLink spec).
NEW_STREAM_SLACK_TICKS = 60 * _TICKS_PER_S
SIGNATURE_BLOCK_LEN = 13
RADIO_STATUS_ID = 109


class SigningKeyError(ValueError):
    """A key file or passphrase that does not give a 32-byte key."""


def timestamp_from_unix(unix_s: float) -> int:
    return max(0, int((unix_s - SIGNING_EPOCH_UNIX_S) * _TICKS_PER_S))


@dataclass(frozen=True, slots=True)
class SigningConfig:
    """Signing of one link.

    key: the 32-byte secret; link_id: our link id in outgoing signatures; require_signed:
    reject unsigned frames from peers, except from `allow_unsigned_systems` (links that cannot
    sign, e.g. a radio modem) and for `allow_unsigned_msg_ids` (RADIO_STATUS, which radios
    inject unsigned, as ArduPilot allows).
    """

    key: bytes = field(repr=False)
    link_id: int = 0
    sign_outgoing: bool = True
    require_signed: bool = True
    allow_unsigned_systems: frozenset[int] = frozenset()
    allow_unsigned_msg_ids: frozenset[int] = frozenset({RADIO_STATUS_ID})

    def __post_init__(self) -> None:
        if len(self.key) != 32:
            raise SigningKeyError(f"a signing key has 32 bytes, got {len(self.key)}")
        if not 0 <= self.link_id <= 255:
            raise SigningKeyError(f"link_id must be 0-255, got {self.link_id}")

    @staticmethod
    def key_from_passphrase(passphrase: str) -> bytes:
        """SHA-256 of the passphrase, as MAVProxy's `signing setup` and QGC derive it."""
        if not passphrase:
            raise SigningKeyError("empty passphrase")
        return hashlib.sha256(passphrase.encode()).digest()

    @staticmethod
    def key_from_file(path: Path) -> bytes:
        """A key file holds 32 raw bytes, or 64 hex digits, or a passphrase on one line."""
        raw = path.read_bytes()
        if len(raw) == 32:
            return raw
        text = raw.decode(errors="replace").strip()
        try:
            key = bytes.fromhex(text)
        except ValueError:
            key = b""
        return key if len(key) == 32 else SigningConfig.key_from_passphrase(text)


def load_signing(path: Path, *, link_id: int = 0) -> SigningConfig:
    """The signing of a program given `--signing-key FILE`: sign what we send, require
    signatures on what we receive. SigningKeyError (one line) if the file cannot be read."""
    try:
        key = SigningConfig.key_from_file(path)
    except OSError as exc:
        raise SigningKeyError(f"signing key {path}: {exc.strerror or exc}") from None
    return SigningConfig(key, link_id=link_id)


class Verdict(enum.Enum):
    OK = "ok"
    BAD_SIGNATURE = "bad signature"
    REPLAY = "timestamp not newer than the last of its stream"
    TOO_OLD = "new stream more than a minute behind"


class SignatureChecker:
    """Checks signed MAVLink 2 frames of one peer, keeping per-stream timestamps."""

    def __init__(self, key: bytes) -> None:
        self._key = key
        self._streams: dict[tuple[int, int, int], int] = {}
        self.timestamp = 0  # our notion of "now", the largest timestamp seen or told

    def advance(self, timestamp: int) -> None:
        self.timestamp = max(self.timestamp, timestamp)

    def check(self, frame: bytes | bytearray, src_system: int, src_component: int) -> Verdict:
        """Check the signature block at the end of a complete, CRC-valid signed frame."""
        link_id = frame[-13]
        stamp = int.from_bytes(frame[-12:-6], "little")
        digest = hashlib.sha256(self._key + bytes(frame[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(frame[-6:])):
            return Verdict.BAD_SIGNATURE
        stream = (link_id, src_system, src_component)
        last = self._streams.get(stream)
        if last is None:
            if stamp + NEW_STREAM_SLACK_TICKS < self.timestamp:
                return Verdict.TOO_OLD
        elif stamp <= last:
            return Verdict.REPLAY
        self._streams[stream] = stamp
        self.advance(stamp)
        return Verdict.OK
