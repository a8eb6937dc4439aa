"""The run recorder: one MCAP file per run, written by one thread the control loop never waits on.

Why this exists: a run that is not recorded did not happen, and a recorder must never slow the
rendezvous. The station's loop calls the `RunRecorder` methods (gcs_rv.station.recording); each
puts one tuple on a bounded queue and returns (a full queue drops the record and counts it).
The writer thread owns the `mcap` Writer: it registers the station's topics at start (MAVLink
types as they first appear), converts and writes every record, and closes a chunk at least
every `flush_period_s` of wall time, so a station killed with SIGKILL leaves a file that
`gcs-rv log check` can recover up to its last second. A write that fails (disk full, I/O
error) stops the writing, never the run: `health()` says what happened and how much was lost.

The file has chunk, attachment and metadata indexes but no per-chunk message indexes
(`INDEXES`): the writer holds every chunk's index in memory until the end, and message indexes
made that grow three times faster (docs/run-logs.md has the figures and why readers lose
nothing). Those it holds are packed, 57 bytes a chunk (gcs_rv.log.chunk_indexes).

    with open_recorder("runs/x.mcap", metadata={...}, attachments={...}) as rec:
        async with Station(link, cfg, recorder=rec) as station: ...
"""

from __future__ import annotations

import contextlib
import copy
import importlib.metadata
import queue
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from mcap.writer import CompressionType, IndexType, Writer

import gcs_rv
from gcs_rv.core.model import NeighbourReport
from gcs_rv.log import topics
from gcs_rv.log.channels import Channels
from gcs_rv.log.chunk_indexes import pack_chunk_indexes
from gcs_rv.log.convert import (
    commands_msg,
    json_bytes,
    log_message,
    mavlink_dict,
    poses_msg,
    report_input_bytes,
    scene_msg,
    states_msg,
    topology_msg,
    tree_msg,
)
from gcs_rv.protocol import load_dialect
from gcs_rv.protocol.dialect import XML_PATH

STATION_SYSTEM, STATION_COMPONENT = 255, 190  # DESIGN sec. 3
_STOP = object()
Item = tuple[Callable[[int, int, Any, Any], None], int, int, Any, Any]


@dataclass(frozen=True, slots=True)
class RecorderHealth:
    """What the station shows about its log: records written, records lost and why."""

    written: int
    dropped: int
    queued: int
    last_error: str | None
    failed: bool  # the writer stopped after a failed write: nothing more reaches the file

    @property
    def ok(self) -> bool:
        return self.dropped == 0 and not self.failed

    def text(self) -> str:
        if self.ok:
            return f"log ok, {self.written} records"
        why = f": {self.last_error}" if self.last_error else ""
        state = "log writing stopped" if self.failed else "log behind (disk slow?)"
        return f"{state}, {self.dropped} records dropped{why}"


INDEXES = IndexType.CHUNK | IndexType.ATTACHMENT | IndexType.METADATA


def versions() -> dict[str, str]:
    out = {"gcs_rv": gcs_rv.__version__, "python": sys.version.split()[0]}
    for dist in ("pymavlink", "mcap", "numpy", "networkx"):
        with contextlib.suppress(importlib.metadata.PackageNotFoundError):
            out[dist] = importlib.metadata.version(dist)
    return out


class Recorder:
    """A `RunRecorder` that writes MCAP; `start()` then the six record methods, then `close()`.

    Records are taken as they are: the caller must not change a dict or message after handing
    it over (the station builds a fresh one for every call).
    """

    records = True

    def __init__(
        self,
        output: str | Path | IO[bytes],
        *,
        metadata: dict[str, str] | None = None,
        attachments: dict[str, bytes] | None = None,
        queue_size: int = 200_000,
        flush_period_s: float = 0.5,
        scene_period_s: float = 0.5,
        chunk_size: int = 1 << 20,
        compression: CompressionType = CompressionType.ZSTD,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._output, self._owns_stream = output, False
        self._stream: IO[bytes] | None = None
        self._metadata = dict(metadata or {})
        self._attachments = dict(attachments or {})
        # A SimpleQueue (a C deque, no Condition to take for each record) bounded by hand:
        # `_puts` is written by the caller's thread only, `_gets` by the writer's only.
        self._queue: queue.SimpleQueue[Item | object] = queue.SimpleQueue()
        self._queue_size = queue_size
        self._puts = self._gets = 0
        self._flush_period_s, self._scene_period_ns = flush_period_s, topics.ns(scene_period_s)
        self._chunk_size, self._compression, self._clock = chunk_size, compression, clock
        self._thread: threading.Thread | None = None
        self._closed = False
        self._seq = self._core_seq = 0
        self._written = self._dropped_full = self._dropped_writer = 0
        self._last_error: str | None = None
        self._failed = False
        self._writer: Writer | None = None
        self._channels: Channels | None = None
        self._last: dict[str, Any] = {}
        self._codec: Any = None

    # -- life cycle (the caller's thread) -----------------------------------------------------

    def start(self) -> Recorder:
        if isinstance(self._output, str | Path):
            path = Path(self._output)
            path.parent.mkdir(parents=True, exist_ok=True)
            self._stream, self._owns_stream = open(path, "wb"), True  # noqa: SIM115
        else:
            self._stream = self._output
        self._writer = Writer(
            self._stream,
            chunk_size=self._chunk_size,
            compression=self._compression,
            index_types=INDEXES,
        )
        pack_chunk_indexes(self._writer)
        self._writer.start(library=f"gcs-rv/{gcs_rv.__version__}")
        self._channels = Channels(self._writer)
        self._write_preamble()
        self._thread = threading.Thread(target=self._run, name="mcap-recorder", daemon=True)
        self._thread.start()
        return self

    def _write_preamble(self) -> None:
        assert self._writer is not None
        meta = {"started_unix_ns": str(time.time_ns())} | versions() | self._metadata
        self._writer.add_metadata(topics.METADATA_NAME, {k: str(v) for k, v in meta.items()})
        now = time.time_ns()
        files = {topics.DIALECT_ATTACHMENT: XML_PATH.read_bytes()} | self._attachments
        for name, data in files.items():
            media = "application/xml" if name.endswith(".xml") else "application/json"
            self._writer.add_attachment(now, 0, name, media, data)
        self._writer.flush()  # type: ignore[no-untyped-call]

    def close(self) -> None:
        """Write what is queued, finish the file (summary, indexes) and close it if ours."""
        if self._closed:
            return
        self._closed = True
        if self._thread is not None:
            self._queue.put(_STOP)
            self._thread.join()
        try:
            if self._writer is not None and not self._failed:
                self._writer.finish()  # type: ignore[no-untyped-call]
        except (OSError, ValueError) as exc:
            self._fail(exc)
        finally:
            if self._owns_stream and self._stream is not None:
                with contextlib.suppress(OSError):
                    self._stream.close()

    def __enter__(self) -> Recorder:
        return self if self._thread is not None else self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def health(self) -> RecorderHealth:
        return RecorderHealth(
            self._written,
            self._dropped_full + self._dropped_writer,
            max(self._puts - self._gets, 0),
            self._last_error,
            self._failed,
        )

    # -- the RunRecorder methods (the control loop's thread: one put each) --------------------

    def _put(
        self,
        handler: Callable[[int, int, Any, Any], None],
        t_s: float,
        a: Any,
        b: Any,
        core: bool = False,
    ) -> None:
        if core:
            self._core_seq += 1
            seq = self._core_seq
        else:
            self._seq += 1
            seq = self._seq
        if self._closed:
            self._dropped_full += 1
            return
        if 0 < self._queue_size <= self._puts - self._gets:  # (as queue.Queue: 0 is unbounded)
            self._dropped_full += 1
            self._last_error = "queue full: the disk does not keep up"
            return
        self._queue.put((handler, topics.ns(t_s), seq, a, b))
        self._puts += 1

    def mavlink(self, t_s: float, direction: str, msg: Any) -> None:
        self._put(self._w_mavlink, t_s, direction, msg)

    def core_input(self, t_s: float, kind: str, payload: dict[str, Any]) -> None:
        self._put(self._w_core_input, t_s, (kind, t_s), payload, core=True)

    def core_report(self, t_s: float, report: NeighbourReport) -> None:
        self._put(self._w_core_report, t_s, t_s, report, core=True)

    def step(self, t_s: float, decision: dict[str, Any]) -> None:
        self._put(self._w_step, t_s, decision, None, core=True)

    def event(self, t_s: float, event: dict[str, Any]) -> None:
        self._put(self._w_event, t_s, event, None)

    def truth(self, t_s: float, frame: dict[str, Any]) -> None:
        self._put(self._w_truth, t_s, frame, None)

    # -- the writer thread --------------------------------------------------------------------

    def _run(self) -> None:
        next_flush = self._clock() + self._flush_period_s
        while True:
            try:
                item = self._queue.get(timeout=max(next_flush - self._clock(), 0.0))
            except queue.Empty:
                item = None
            if item is _STOP:
                break
            if item is not None:
                self._gets += 1
                self._handle(item)  # type: ignore[arg-type]
            if self._clock() >= next_flush:
                self._flush()
                next_flush = self._clock() + self._flush_period_s
        self._flush()

    def _handle(self, item: Item) -> None:
        if self._failed:
            self._dropped_writer += 1
            return
        handler, t_ns, seq, a, b = item
        try:
            handler(t_ns, seq, a, b)
        except OSError as exc:
            self._fail(exc)
            self._dropped_writer += 1
        except Exception as exc:  # a record we cannot convert: lose it, keep the run's log
            self._dropped_writer += 1
            self._last_error = f"{type(exc).__name__}: {exc}"

    def _flush(self) -> None:
        if self._writer is None or self._failed:
            return
        try:
            self._writer.flush()  # type: ignore[no-untyped-call]
        except OSError as exc:
            self._fail(exc)

    def _fail(self, exc: BaseException) -> None:
        self._failed = True
        self._last_error = f"{type(exc).__name__}: {exc}"

    def _json(self, topic: str, schema: str, t_ns: int, seq: int, obj: Any) -> None:
        assert self._channels is not None
        channel = self._channels.json(topic, schema)
        assert self._writer is not None
        self._writer.add_message(channel, t_ns, json_bytes(obj), t_ns, seq)
        self._written += 1

    def _w_mavlink(self, t_ns: int, seq: int, direction: str, msg: Any) -> None:
        assert self._channels is not None and self._writer is not None
        msg, raw = self._framed(msg)
        channel = self._channels.mavlink(direction, msg.get_type(), type(msg))
        self._writer.add_message(channel, t_ns, json_bytes(mavlink_dict(msg)), t_ns, seq)
        self._writer.add_message(self._channels.raw(direction), t_ns, raw, t_ns, seq)
        self._written += 2

    def _framed(self, msg: Any) -> tuple[Any, bytes]:
        """The message and its frame; one not packed yet (an outgoing message is tapped
        before the link packs it) is packed here, as a copy, as the station would send it."""
        raw = bytes(msg.get_msgbuf())
        if raw:
            return msg, raw
        if self._codec is None:
            self._codec = load_dialect().MAVLink(None, STATION_SYSTEM, STATION_COMPONENT)
        packed = copy.copy(msg)
        return packed, bytes(packed.pack(self._codec))

    def _w_core_input(
        self, t_ns: int, seq: int, what: tuple[str, float], payload: dict[str, Any]
    ) -> None:
        obj = {"kind": what[0], "t_s": what[1], "payload": payload}  # t_s exact, for --rerun
        self._json(topics.CORE_INPUT, "gcsrv.CoreInput", t_ns, seq, obj)

    def _w_core_report(self, t_ns: int, seq: int, t_s: float, report: NeighbourReport) -> None:
        assert self._channels is not None and self._writer is not None
        channel = self._channels.json(topics.CORE_INPUT, "gcsrv.CoreInput")
        self._writer.add_message(channel, t_ns, report_input_bytes(t_s, report), t_ns, seq)
        self._written += 1

    def _w_step(self, t_ns: int, seq: int, decision: dict[str, Any], _: None) -> None:
        self._json(topics.CORE_DECISION, "gcsrv.Decision", t_ns, seq, decision)
        self._json(topics.COMMANDS, "gcsrv.Commands", t_ns, seq, commands_msg(decision))
        tree = (decision["root"], decision.get("parent"), decision.get("unreachable"))
        if self._changed("tree", tree):
            self._json(topics.TREE, "gcsrv.Tree", t_ns, seq, tree_msg(decision))
        roles = (decision.get("states"), decision.get("targets"))
        if self._changed("states", roles):
            self._json(topics.STATES, "gcsrv.HierarchyStates", t_ns, seq, states_msg(decision))
        if decision.get("topology") is not None:
            topo = topology_msg(decision["t_s"], decision["topology"])
            self._json(topics.TOPOLOGY, "gcsrv.Topology", t_ns, seq, topo)

    def _w_event(self, t_ns: int, seq: int, event: dict[str, Any], _: None) -> None:
        self._json(topics.EVENT, "gcsrv.StationEvent", t_ns, seq, event)
        self._json(topics.EVENTS, "foxglove.Log", t_ns, seq, log_message(t_ns, event))

    def _w_truth(self, t_ns: int, seq: int, frame: dict[str, Any], _: None) -> None:
        self._json(topics.TRUTH_FRAME, "gcsrv.TruthFrame", t_ns, seq, frame)
        self._json(topics.TRUTH_POSES, "foxglove.PosesInFrame", t_ns, seq, poses_msg(t_ns, frame))
        last_scene = self._last.get("scene_ns")
        if last_scene is None or t_ns - last_scene >= self._scene_period_ns:
            self._last["scene_ns"] = t_ns
            obstacles = self._changed("obstacles", frame.get("obstacles"))
            scene = scene_msg(t_ns, frame, with_obstacles=obstacles)
            self._json(topics.TRUTH_SCENE, "foxglove.SceneUpdate", t_ns, seq, scene)

    def _changed(self, key: str, value: Any) -> bool:
        if key in self._last and self._last[key] == value:
            return False
        self._last[key] = value
        return True


def open_recorder(
    output: str | Path | IO[bytes],
    *,
    metadata: dict[str, str],
    attachments: dict[str, bytes],
    **options: Any,
) -> Recorder:
    """A started recorder; use it as a context manager (or call `close()` in a `finally`)."""
    return Recorder(output, metadata=metadata, attachments=attachments, **options).start()


__all__ = ["Recorder", "RecorderHealth", "open_recorder"]
