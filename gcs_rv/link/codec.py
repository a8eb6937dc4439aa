"""One peer's MAVLink codec: bytes in -> checked messages out, messages in -> bytes out.

Why this exists: pymavlink's `parse_buffer` trusts the length byte of whatever starts with a
magic byte, so one corrupted header swallows the valid frames behind it, and it raises on
noise. This codec frames the stream itself and resynchronises byte by byte: a candidate frame
whose id is unknown (no CRC extra to check it by), whose CRC fails or whose header is
impossible costs one byte, never the frames after it. Every frame that passes is decoded into
pymavlink's message object (CRC and unpacking; by `gcs_rv.protocol.fastcodec`, which builds
the same object as pymavlink's `decode` with the per-type work done once), then checked for
signing and for absurd dialect fields.
Nothing raises: what is dropped is counted in `PeerCounters`. Sans-IO: no sockets, no clock
but the injected wall clock used for signing timestamps.

A frame of a type given in `feed`'s `raw` (the link's raw lane: no one wants its message
object) is not decoded: its CRC is checked on the bytes (fastcrc), its signing as for any
frame, its fields by the type's check on the payload (validate.RAW_VALIDATORS, the same
outcome as the message's), and it comes out as a `RawFrame` tuple, in order with the messages.
`feed_lane_frame` is the same for the usual datagram of such a type (exactly one unsigned
MAVLink 2 frame, nothing buffered, no signing): at 1000 rovers the station gets one a rover a
tick, and the general loop's per-datagram work was a third of its receive.

Sequence numbers and the partial-frame buffer are per codec, and there is one codec per
remote peer. `datagram=True` (UDP) treats each feed as whole frames: a partial frame at the
end of a datagram is dropped instead of waiting for bytes that belong to no frame.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from types import ModuleType
from typing import TYPE_CHECKING, Any

from gcs_rv.link.signing import SignatureChecker, SigningConfig, Verdict, timestamp_from_unix
from gcs_rv.protocol import FieldValueError
from gcs_rv.protocol.fastcodec import FramePacker, fast_decoder
from gcs_rv.protocol.validate import VALIDATORS

if TYPE_CHECKING:
    from gcs_rv.link.outbound import VelocityFramer

# A frame kept as bytes: (source system, source component, sequence number, message id,
# payload). A plain tuple: one is built for every such frame.
RawFrame = tuple[int, int, int, int, bytes | bytearray]
# what the raw lane checks a type by: its CRC extra byte and its payload check
RawCheck = tuple[bytes, Callable[[bytes | bytearray], bool]]


_MAGIC = re.compile(b"[\xfd\xfe]")
_V2, _V1 = 0xFD, 0xFE
MAX_FRAME_LEN = 10 + 255 + 2 + 13
REJECT_REASONS = (
    "bad_header",
    "unknown_id",
    "bad_crc",
    "truncated",
    "bad_signature",
    "replayed",
    "too_old",
    "unsigned_rejected",
    "bad_value",
    "untrusted_source",
)


@dataclass(slots=True)
class PeerCounters:
    """What one peer sent us and what became of it (counters only ever grow)."""

    bytes_in: int = 0
    frames_ok: int = 0
    junk_bytes: int = 0  # bytes skipped before a magic byte
    bad_header: int = 0  # impossible incompat flags
    unknown_id: int = 0  # candidate frames with an id not in our dialect
    bad_crc: int = 0  # candidate frames that failed pymavlink's decode (CRC, unpacking)
    truncated: int = 0  # partial frames at the end of a datagram
    bad_signature: int = 0  # signed with another key (or tampered with)
    replayed: int = 0  # signed, but its timestamp is not newer than the last of its stream
    too_old: int = 0  # signed, a new stream more than a minute behind our clock
    unsigned_rejected: int = 0
    unsigned_accepted: int = 0  # by the allow-lists
    bad_value: int = 0  # dialect messages with absurd fields
    untrusted_source: int = 0  # a system id the operator trusts to another source
    frames_out: int = 0
    bytes_out: int = 0
    dropped_out: int = 0  # not sent: the peer's transport was congested

    @property
    def rejected(self) -> int:
        return (
            self.bad_header
            + self.unknown_id
            + self.bad_crc
            + self.truncated
            + self.bad_signature
            + self.replayed
            + self.too_old
            + self.unsigned_rejected
            + self.bad_value
            + self.untrusted_source
        )

    def rejected_by_reason(self) -> dict[str, int]:
        """The rejected frames, by why (only the reasons that occurred)."""
        return {name: n for name in REJECT_REASONS if (n := getattr(self, name))}

    def snapshot(self) -> PeerCounters:
        return replace(self)


class PeerCodec:
    """Codec state for one remote peer (its own MAVLink objects, buffer and counters)."""

    def __init__(
        self,
        dialect: ModuleType,
        src_system: int,
        src_component: int,
        *,
        datagram: bool,
        signing: SigningConfig | None = None,
        wall_clock: Callable[[], float] = time.time,
        validators: Mapping[int, Callable[[Any], object]] = VALIDATORS,
        checker: SignatureChecker | None = None,
        fast_decode: bool = True,
    ) -> None:
        # the receiving MAVLink object never gets a secret key: pymavlink's own signature
        # check stays off, signatures are checked by `_accept_signing`
        self._rx = dialect.MAVLink(None)
        self._tx = dialect.MAVLink(None, src_system, src_component)
        # what a frame we pack is sent with, kept here rather than read off `_tx` at every
        # setpoint (1000 codecs a tick at 1000 rovers: one object a frame, not three)
        self._seq = 0  # the next frame's sequence number (`pack` hands it to `_tx`)
        self._src, self._comp = src_system, src_component
        self._signs = signing is not None and signing.sign_outgoing
        self._decode = fast_decoder(dialect, self._rx.decode) if fast_decode else self._rx.decode
        self._known = dialect.mavlink_map
        self._crc = dialect.mcrf4xx  # (None without fastcrc: then the link keeps no raw lane)
        self._datagram = datagram
        self._validators = validators
        self._wall_clock = wall_clock
        self._signing = signing
        self._checker: SignatureChecker | None = None
        if signing is not None:
            # one checker for every peer of a link: a signed frame replayed from another
            # address is then a replay too (pymavlink keeps one per connection)
            self._checker = checker or SignatureChecker(signing.key)
            if signing.sign_outgoing:
                self._tx.signing.secret_key = signing.key
                self._tx.signing.link_id = signing.link_id
                self._tx.signing.sign_outgoing = True
        self._buf = bytearray()
        self.counters = PeerCounters()

    @property
    def pending_bytes(self) -> int:
        return len(self._buf)

    def pack(self, msg: Any) -> bytes:
        """Frame a message with our sequence number (and signature, if signing)."""
        tx = self._tx
        if self._signs:
            tx.signing.timestamp = max(
                tx.signing.timestamp, timestamp_from_unix(self._wall_clock())
            )
        tx.seq = self._seq
        data: bytes = msg.pack(tx)
        self._seq = (self._seq + 1) & 0xFF
        self.counters.frames_out += 1
        self.counters.bytes_out += len(data)
        return data

    def pack_setpoint(
        self, framer: VelocityFramer, system_id: int, vx_m_s: float, vy_m_s: float
    ) -> bytes:
        """`framer.frame` of this setpoint with our sequence number, counted as `pack` counts
        (unsigned links only: a signature needs pymavlink's path)."""
        if self._signs:
            raise ValueError("a signing codec packs messages, not bare fields")
        seq = self._seq
        data = framer.frame(seq, self._src, self._comp, system_id, vx_m_s, vy_m_s)
        self._seq = (seq + 1) & 0xFF
        self.counters.frames_out += 1
        self.counters.bytes_out += len(data)
        return data

    def pack_payload(self, packer: FramePacker, payload: bytes) -> bytes:
        """Frame a payload made by `packer.payload` with our sequence number, as `pack`
        would frame its message (unsigned links only: a signature needs pymavlink's path)."""
        if self._signs:
            raise ValueError("a signing codec packs messages, not bare payloads")
        seq = self._seq
        data = packer.frame(payload, seq, self._src, self._comp)
        self._seq = (seq + 1) & 0xFF
        self.counters.frames_out += 1
        self.counters.bytes_out += len(data)
        return data

    def feed_lane_frame(self, data: bytes, raw: Mapping[int, RawCheck]) -> RawFrame | None:
        """`feed(data, raw)` of a datagram that is one sound frame of a type in `raw`: its
        `RawFrame`, counted as `feed` counts it. None, with nothing changed, for anything
        else (more or less than one frame, a signed or MAVLink 1 frame, bytes buffered, a
        signing policy, a bad CRC or payload): then `feed` it, which sorts it out."""
        n = len(data)
        if n < 12 or data[0] != _V2 or data[2] or data[1] + 12 != n:
            return None
        if self._buf or self._checker is not None:
            return None
        msg_id = data[7] | data[8] << 8 | data[9] << 16
        check = raw.get(msg_id)
        if check is None:
            return None
        body = n - 2
        if self._crc(data[1:body] + check[0], 0xFFFF) != data[body] | data[n - 1] << 8:
            return None
        payload = data[10:body]
        if not check[1](payload):
            return None
        c = self.counters
        c.bytes_in += n
        c.frames_ok += 1
        return (data[5], data[6], data[4], msg_id, payload)

    def feed(self, data: bytes | bytearray, raw: Mapping[int, RawCheck] | None = None) -> list[Any]:
        """Add received bytes; return the messages they complete, in order (as `RawFrame`
        tuples for the MAVLink 2 frames of the types in `raw`)."""
        c = self.counters
        c.bytes_in += len(data)
        buf = self._buf
        if buf:
            buf += data
        else:
            buf = bytearray(data)
        out: list[Any] = []
        i, n = 0, len(buf)
        known, decode, validators = self._known, self._decode, self._validators
        while i < n:
            magic = buf[i]
            if magic == _V2:
                if n - i >= 10:
                    flags = buf[i + 2]
                    if flags > 1:
                        c.bad_header += 1
                        i += 1
                        continue
                    end = i + buf[i + 1] + (25 if flags else 12)
                    msg_id = buf[i + 7] | buf[i + 8] << 8 | buf[i + 9] << 16
                else:
                    end = n + 1
            elif magic == _V1:
                end = i + buf[i + 1] + 8 if n - i >= 6 else n + 1
                msg_id = buf[i + 5] if end <= n else -1
            else:
                found = _MAGIC.search(buf, i + 1)
                j = found.start() if found else n
                c.junk_bytes += j - i
                i = j
                continue
            if end > n:
                if not self._datagram:
                    break  # wait for the rest of the frame
                c.truncated += 1
                i += 1
                continue
            if msg_id not in known:
                c.unknown_id += 1
                i += 1
                continue
            if raw is not None and magic == _V2 and msg_id in raw:
                crc_extra, check_payload = raw[msg_id]
                body = i + 10 + buf[i + 1]
                if self._crc(buf[i + 1 : body] + crc_extra, 0xFFFF) != (
                    buf[body] | buf[body + 1] << 8
                ):
                    c.bad_crc += 1  # as the decoder's failure: not a frame here
                    i += 1
                    continue
                start, i = i, end
                if self._checker is not None and not self._accept_signing(
                    buf[start:end], magic, buf[start + 5], buf[start + 6], msg_id
                ):
                    continue
                payload = buf[start + 10 : body]
                if not check_payload(payload):
                    c.bad_value += 1
                    continue
                out.append((buf[start + 5], buf[start + 6], buf[start + 4], msg_id, payload))
                continue
            # a datagram that is exactly one frame (the usual case) is decoded without a copy;
            # the buffer is then replaced, never appended to, so the message may keep it
            frame = buf if i == 0 and end == n else buf[i:end]
            try:
                msg = decode(frame)
            except Exception:  # any decoder failure means "not a frame here"
                c.bad_crc += 1
                i += 1
                continue
            i = end
            if self._checker is not None:
                header = msg._header
                if not self._accept_signing(
                    frame, magic, header.srcSystem, header.srcComponent, header.msgId
                ):
                    continue
                if magic == _V2 and frame[2] & 1:  # as pymavlink's own check marks it
                    msg._signed, msg._link_id = True, frame[-13]
            check = validators.get(msg_id)
            if check is not None:
                try:
                    check(msg)
                except FieldValueError:
                    c.bad_value += 1
                    continue
            out.append(msg)
        c.frames_ok += len(out)
        self._buf = buf[i:] if i < n else bytearray()
        return out

    def _accept_signing(
        self, frame: bytearray, magic: int, src_system: int, src_component: int, msg_id: int
    ) -> bool:
        assert self._checker is not None
        assert self._signing is not None
        c = self.counters
        if magic == _V2 and frame[2] & 1:
            self._checker.advance(timestamp_from_unix(self._wall_clock()))
            verdict = self._checker.check(frame, src_system, src_component)
            if verdict is Verdict.OK:
                return True
            if verdict is Verdict.REPLAY:
                c.replayed += 1
            elif verdict is Verdict.TOO_OLD:
                c.too_old += 1
            else:
                c.bad_signature += 1
            return False
        policy = self._signing
        if (
            not policy.require_signed
            or src_system in policy.allow_unsigned_systems
            or msg_id in policy.allow_unsigned_msg_ids
        ):
            c.unsigned_accepted += 1
            return True
        c.unsigned_rejected += 1
        return False
