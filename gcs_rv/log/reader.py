"""Read a run log front to back, whole or truncated: records, messages, what the file holds.

Why this exists: replay, rerun, report and `log check` all read a log the same way, and a log
of a station that was killed has no summary and ends in the middle of a record. This reader
walks the file record by record (the `mcap` stream reader, chunks checked against their CRC),
stops cleanly at the first record that is cut off or damaged and says so (`truncated`,
`error`), and hands on what came before: schemas, channels, messages in file order (which is
the order they were recorded in), attachments and metadata.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mcap.records import (
    Attachment,
    Channel,
    Chunk,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Message,
    Metadata,
    Schema,
)
from mcap.stream_reader import StreamReader, breakup_chunk

Progress = Callable[[int, int], None]  # (bytes read, bytes in all)


class LogError(Exception):
    """The file is not a run log we can read at all (missing, not MCAP)."""


@dataclass(frozen=True, slots=True)
class Msg:
    topic: str
    log_time_ns: int
    sequence: int
    data: bytes

    @property
    def t_s(self) -> float:
        return self.log_time_ns / 1e9

    def json(self) -> Any:
        return json.loads(self.data)


@dataclass(slots=True)
class LogState:
    """What the walk has seen so far (filled in as it goes)."""

    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    attachments: dict[str, Attachment] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    complete: bool = False  # the footer was reached
    data_end: bool = False  # the data section ended properly (DataEnd record)
    error: str | None = None  # why the walk stopped early, if it did
    good_bytes: int = 0  # bytes of the file up to the end of the last complete record

    @property
    def truncated(self) -> bool:
        return not self.complete

    @property
    def messages(self) -> int:
        return sum(self.counts.values())

    def topic_counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for cid, n in self.counts.items():
            topic = self.channels[cid].topic if cid in self.channels else f"#{cid}"
            out[topic] = out.get(topic, 0) + n
        return out


def _open(source: str | Path | IO[bytes]) -> tuple[IO[bytes], bool, int]:
    if isinstance(source, str | Path):
        try:
            f = open(source, "rb")  # noqa: SIM115
        except OSError as exc:
            raise LogError(f"cannot open {source}: {exc.strerror or exc}") from exc
        return f, True, os.fstat(f.fileno()).st_size
    pos = source.tell()
    size = source.seek(0, os.SEEK_END)
    source.seek(pos)
    return source, False, size - pos


class LogReader:
    """One pass over a log: `for msg in reader.messages(): ...`, then look at `reader.state`."""

    def __init__(self, source: str | Path | IO[bytes], progress: Progress | None = None) -> None:
        self._stream, self._owned, self.size = _open(source)
        self._start = self._stream.tell()
        self._progress = progress
        self.state = LogState()

    def close(self) -> None:
        if self._owned:
            self._stream.close()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _where(self) -> int:
        return self._stream.tell() - self._start

    def records(self) -> Iterator[McapRecord]:
        """Every record in file order, chunks opened; stops at the first damaged one."""
        reader = StreamReader(self._stream, emit_chunks=True, record_size_limit=1 << 30)
        it = reader.records
        first = True
        while True:
            try:
                record = next(it)
                inner = (
                    breakup_chunk(record, validate_crc=True) if isinstance(record, Chunk) else None
                )
            except StopIteration:
                return
            except Exception as exc:  # a cut-off or damaged record: what came before stands
                if first:
                    raise LogError(f"not an MCAP file ({type(exc).__name__}: {exc})") from exc
                self.state.error = (
                    f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                )
                return
            first = False
            self.state.good_bytes = self._where()
            if self._progress is not None:
                self._progress(self.state.good_bytes, self.size)
            yield from (inner if inner is not None else [record])

    def messages(self, topics: set[str] | None = None) -> Iterator[Msg]:
        """Messages in file order (the order recorded), of `topics` only when given."""
        s = self.state
        for record in self.records():
            if isinstance(record, Message):
                cid = record.channel_id
                s.counts[cid] = s.counts.get(cid, 0) + 1
                t = record.log_time
                s.start_ns = t if s.start_ns is None else min(s.start_ns, t)
                s.end_ns = t if s.end_ns is None else max(s.end_ns, t)
                channel = s.channels.get(cid)
                if channel is not None and (topics is None or channel.topic in topics):
                    yield Msg(channel.topic, t, record.sequence, record.data)
            elif isinstance(record, Channel):
                s.channels[record.id] = record
            elif isinstance(record, Schema):
                s.schemas[record.id] = record
            else:
                self._note(record)

    def _note(self, record: McapRecord) -> None:
        s = self.state
        if isinstance(record, Header):
            s.header = record
        elif isinstance(record, Attachment):
            s.attachments[record.name] = record
        elif isinstance(record, Metadata):
            s.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, DataEnd):
            s.data_end = True
        elif isinstance(record, Footer):
            s.complete = True

    def scan(self) -> LogState:
        """Walk the whole file (no message kept) and return what it holds."""
        for _ in self.messages(topics=set()):
            pass
        return self.state


def read_state(source: str | Path | IO[bytes], progress: Progress | None = None) -> LogState:
    with LogReader(source, progress) as reader:
        return reader.scan()
