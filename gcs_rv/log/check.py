"""`gcs-rv log check`: what a log holds, and a valid copy of one that was cut off.

Why this exists: a station killed mid-run (SIGKILL, power cut) leaves a file with no summary
and a last record cut in half; most MCAP tools refuse it. The check walks it (gcs_rv.log.
reader), reports channels, counts and the time span, and when the file is truncated rewrites
everything before the cut into a new, complete file beside it (schemas, channels, messages,
attachments and metadata as they were).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import IO

from mcap.records import Attachment, Channel, Header, McapRecord, Message, Metadata, Schema
from mcap.writer import Writer

from gcs_rv.log.reader import LogReader, LogState, Progress


@dataclass(frozen=True, slots=True)
class CheckResult:
    state: LogState
    size_bytes: int
    recovered_to: Path | None = None
    recovered: LogState | None = None


def recovered_path(path: Path) -> Path:
    return path.with_name(f"{path.stem}.recovered{path.suffix or '.mcap'}")


def rewrite(
    source: str | Path | IO[bytes], out: IO[bytes], progress: Progress | None = None
) -> None:
    """Copy every readable record of `source` into a complete MCAP file on `out`."""
    writer = Writer(out)
    schema_ids: dict[int, int] = {0: 0}
    channel_ids: dict[int, int] = {}
    started = False
    with LogReader(source, progress) as reader:
        for record in reader.records():
            if isinstance(record, Header):
                if not started:
                    writer.start(profile=record.profile, library=f"{record.library} (recovered)")
                    started = True
                continue
            if not started:
                writer.start(library="gcs-rv (recovered)")
                started = True
            _copy(writer, record, schema_ids, channel_ids)
    if not started:
        writer.start(library="gcs-rv (recovered)")
    writer.finish()  # type: ignore[no-untyped-call]


def _copy(
    writer: Writer, record: McapRecord, schema_ids: dict[int, int], channel_ids: dict[int, int]
) -> None:
    if isinstance(record, Schema) and record.id not in schema_ids:
        schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
    elif isinstance(record, Channel) and record.id not in channel_ids:
        channel_ids[record.id] = writer.register_channel(
            record.topic,
            record.message_encoding,
            schema_ids.get(record.schema_id, 0),
            dict(record.metadata),
        )
    elif isinstance(record, Message) and record.channel_id in channel_ids:
        writer.add_message(
            channel_ids[record.channel_id],
            record.log_time,
            record.data,
            record.publish_time,
            record.sequence,
        )
    elif isinstance(record, Attachment):
        writer.add_attachment(
            record.create_time, record.log_time, record.name, record.media_type, record.data
        )
    elif isinstance(record, Metadata):
        writer.add_metadata(record.name, dict(record.metadata))


def check(path: Path, out: Path | None = None, progress: Progress | None = None) -> CheckResult:
    """Read `path`; if it is truncated, write the recovered file (to `out`, else beside it)."""
    with LogReader(path, progress) as reader:
        state = reader.scan()
        size = reader.size
    if state.complete:
        return CheckResult(state, size)
    target = out or recovered_path(path)
    with open(target, "wb") as f:
        rewrite(path, f)
    with LogReader(target) as again:
        recovered = again.scan()
    return CheckResult(state, size, target, recovered)


def _span(state: LogState) -> str:
    if state.start_ns is None or state.end_ns is None:
        return "no messages"
    a, b = state.start_ns / 1e9, state.end_ns / 1e9
    return f"{a:.3f} s to {b:.3f} s ({b - a:.1f} s)"


def describe(result: CheckResult, name: str) -> list[str]:
    """The lines `log check` prints."""
    s = result.state
    status = "complete" if s.complete else f"TRUNCATED after {s.good_bytes} bytes ({s.error})"
    lines = [
        f"{name}: {result.size_bytes} bytes, {status}",
        f"time span: {_span(s)}",
        f"messages: {s.messages} on {len(s.channels)} channels",
        f"  {'topic':<44} {'encoding':<9} {'schema':<34} {'messages':>9}",
    ]
    per_channel = sorted(s.channels.values(), key=lambda c: c.topic)
    for c in per_channel:
        schema = s.schemas[c.schema_id].name if c.schema_id in s.schemas else "-"
        lines.append(
            f"  {c.topic:<44} {c.message_encoding:<9} {schema:<34} {s.counts.get(c.id, 0):>9}"
        )
    for a in s.attachments.values():
        lines.append(f"attachment: {a.name} ({len(a.data)} bytes, {a.media_type})")
    for meta_name, meta in s.metadata.items():
        pairs = " ".join(f"{k}={v}" for k, v in sorted(meta.items()))
        lines.append(f"metadata {meta_name}: {pairs}")
    if result.recovered_to is not None and result.recovered is not None:
        r = result.recovered
        lines.append(
            f"recovered: {r.messages} messages, {_span(r)}, written to {result.recovered_to}"
        )
    return lines
