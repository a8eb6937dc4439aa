"""The recorder: every channel reads back with the mcap reader, counts match, schemas hold,
and neither a slow nor a full disk holds up the caller."""

from __future__ import annotations

import errno
import io
import json
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from mcap.reader import make_reader

from gcs_rv.log import open_recorder, topics
from gcs_rv.log.reader import LogReader
from gcs_rv.protocol import load_dialect
from gcs_rv.protocol.dialect import XML_PATH
from tests.log.conftest import RunLog
from tests.log.runs import metadata, record_run

D = load_dialect()


def test_every_channel_reads_back_and_counts_match_what_was_recorded(paper3: RunLog) -> None:
    reader = make_reader(io.BytesIO(paper3.data))
    counts: Counter[str] = Counter(ch.topic for _, ch, _ in reader.iter_messages())
    expected = paper3.recorded.counts
    assert {t: counts[t] for t in expected} == dict(expected)
    summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == sum(counts.values())
    # derived topics: one per change of what the decisions say
    decisions = [
        json.loads(m.data)
        for _, ch, m in make_reader(io.BytesIO(paper3.data)).iter_messages(
            topics=[topics.CORE_DECISION]
        )
    ]
    trees = [(d["root"], d["parent"], d["unreachable"]) for d in decisions]
    changes = sum(1 for a, b in zip([None, *trees], trees, strict=False) if a != b)
    assert counts[topics.TREE] == changes
    assert counts[topics.TOPOLOGY] == sum(d["topology"] is not None for d in decisions)
    assert counts[topics.COMMANDS] == len(decisions)
    assert 0 < counts[topics.TRUTH_SCENE] <= counts[topics.TRUTH_FRAME]


def test_every_json_message_validates_against_its_channels_schema() -> None:
    # the first 40 s of Scenario 3 (R1 is powered off at 20 s, lost at about 25 s): every
    # topic, and few enough messages for jsonschema, which is slow
    buf = io.BytesIO()
    with open_recorder(buf, metadata=metadata("paper-3"), attachments={}) as rec:
        recorded = record_run(rec, "paper-3", max_t_s=40.0)
    reader = make_reader(io.BytesIO(buf.getvalue()))
    validators: dict[int, Any] = {}
    checked: Counter[str] = Counter()
    for schema, channel, message in reader.iter_messages():
        if channel.message_encoding != "json":
            assert channel.message_encoding == topics.RAW_ENCODING and schema is None
            assert message.data[0] == 0xFD  # a MAVLink 2 frame
            continue
        assert schema is not None and schema.encoding == "jsonschema"
        if schema.id not in validators:
            body = json.loads(schema.data)
            jsonschema.Draft202012Validator.check_schema(body)
            validators[schema.id] = jsonschema.Draft202012Validator(body)
        validators[schema.id].validate(json.loads(message.data))
        checked[channel.topic] += 1
    assert {t: checked[t] for t in recorded.counts if t in checked} == {
        t: n for t, n in recorded.counts.items() if not t.startswith("/mavlink/raw/")
    }
    assert len(checked) == 15  # 11 of the station, 4 MAVLink types


def test_attachments_and_metadata(paper3: RunLog) -> None:
    reader = make_reader(io.BytesIO(paper3.data))
    attachments = {a.name: a for a in reader.iter_attachments()}
    assert attachments[topics.DIALECT_ATTACHMENT].data == XML_PATH.read_bytes()
    assert attachments["config.json"].data == b'{"root": 1}'
    meta = {m.name: m.metadata for m in reader.iter_metadata()}[topics.METADATA_NAME]
    assert meta["scenario"] == "paper-3" and meta["seed"] == "0" and meta["speedup"] == "1.0"
    assert {"gcs_rv", "pymavlink", "mcap", "python"} <= set(meta)


def test_an_outgoing_message_tapped_before_packing_still_gets_its_frame() -> None:
    buf = io.BytesIO()
    with open_recorder(buf, metadata={}, attachments={}) as rec:
        rec.mavlink(1.0, "out", D.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3))
    raw = [
        m
        for _, ch, m in make_reader(io.BytesIO(buf.getvalue())).iter_messages()
        if ch.topic == topics.RAW_OUT
    ]
    assert len(raw) == 1
    parsed = D.MAVLink(None, 1, 1).parse_char(raw[0].data)
    assert parsed.get_type() == "HEARTBEAT" and parsed.get_srcSystem() == 255


class SlowDisk(io.BytesIO):
    """Every write waits until `release` is set."""

    def __init__(self) -> None:
        super().__init__()
        self.release = threading.Event()
        self.blocked = False

    def write(self, data: Any) -> int:
        if self.blocking:
            self.blocked = True
            self.release.wait()
        return super().write(data)

    blocking = False


def test_a_slow_disk_drops_and_counts_and_never_blocks_the_caller() -> None:
    disk = SlowDisk()
    rec = open_recorder(disk, metadata={}, attachments={}, queue_size=50, flush_period_s=0.05)
    disk.blocking = True
    try:
        rec.core_input(0.0, "step", {})
        deadline = time.monotonic() + 2.0
        while not disk.blocked and time.monotonic() < deadline:
            time.sleep(0.01)
        assert disk.blocked  # the writer thread is stuck in a write
        t0 = time.perf_counter()
        for i in range(2000):
            rec.core_input(i * 0.01, "step", {})
        elapsed = time.perf_counter() - t0
        health = rec.health()
        assert elapsed < 0.5
        assert health.dropped >= 2000 - 50 - 5 and not health.failed
        assert "dropped" in health.text() and "queue full" in (health.last_error or "")
    finally:
        disk.blocking = False
        disk.release.set()
        rec.close()
    with LogReader(io.BytesIO(disk.getvalue())) as reader:
        state = reader.scan()
    assert state.complete and state.messages == rec.health().written


class FullDisk(io.BytesIO):
    def __init__(self, room: int) -> None:
        super().__init__()
        self.room = room

    def write(self, data: Any) -> int:
        if self.tell() + len(data) > self.room:
            raise OSError(errno.ENOSPC, "No space left on device")
        return super().write(data)


def test_a_full_disk_stops_the_writing_not_the_run() -> None:
    disk = FullDisk(room=30_000)
    rec = open_recorder(disk, metadata={}, attachments={}, flush_period_s=0.02)
    frame = {"t_s": 0.0, "rovers": [{"id": i, "x_m": i, "y_m": 0.0} for i in range(1, 30)]}
    for i in range(3000):
        rec.truth(i * 0.1, frame | {"t_s": i * 0.1})
        if i % 100 == 0:
            time.sleep(0.01)
    rec.close()  # does not raise
    health = rec.health()
    assert health.failed and health.dropped > 0
    assert "No space left" in (health.last_error or "")
    assert "log writing stopped" in health.text()
    rec.event(1.0, {"kind": "after close"})  # still harmless


def test_chunks_are_closed_within_a_second_of_wall_time() -> None:
    buf = io.BytesIO()
    rec = open_recorder(buf, metadata={}, attachments={})
    try:
        rec.core_input(0.5, "step", {})
        deadline = time.monotonic() + 1.0
        seen = 0
        while time.monotonic() < deadline and not seen:
            time.sleep(0.05)
            with LogReader(io.BytesIO(buf.getvalue())) as reader:
                seen = sum(1 for _ in reader.messages())
        assert seen == 1
    finally:
        rec.close()


def test_a_record_that_cannot_be_converted_is_lost_alone() -> None:
    buf = io.BytesIO()
    with open_recorder(buf, metadata={}, attachments={}) as rec:
        rec.step(1.0, {"no": "root"})  # not a decision
        rec.core_input(1.0, "step", {})
    health = rec.health()
    assert health.dropped == 1 and not health.failed and "KeyError" in (health.last_error or "")
    with LogReader(io.BytesIO(buf.getvalue())) as reader:
        assert [m.topic for m in reader.messages()][-1] == topics.CORE_INPUT


@pytest.mark.parametrize("direction", ["in", "out"])
def test_mavlink_topics_are_per_direction_and_type(direction: str) -> None:
    buf = io.BytesIO()
    msg = D.MAVLink_vfr_hud_message(0.0, 0.4, 90, 10, 0.0, 0.0)
    msg.pack(D.MAVLink(None, 4, 1))
    with open_recorder(buf, metadata={}, attachments={}) as rec:
        rec.mavlink(2.0, direction, msg)
    with LogReader(io.BytesIO(buf.getvalue())) as reader:
        msgs = list(reader.messages())
    assert [m.topic for m in msgs] == [f"/mavlink/{direction}/VFR_HUD", f"/mavlink/raw/{direction}"]
    assert msgs[0].json()["groundspeed"] == pytest.approx(0.4)
    assert msgs[0].json()["header"]["system_id"] == 4
    assert msgs[0].log_time_ns == 2_000_000_000


def _chunked_run(rec: Any, rounds: int) -> None:
    """`rounds` rounds of five MAVLink types in and an event: eleven topics a round."""
    for i in range(rounds):
        for msg in (
            D.MAVLink_vfr_hud_message(0.0, 0.4, 90, 10, 0.0, 0.0),
            D.MAVLink_attitude_message(i, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
            D.MAVLink_heartbeat_message(10, 3, 0, 15, 4, 3),
            D.MAVLink_local_position_ned_message(i, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0),
            D.MAVLink_ekf_status_report_message(0, 0.1, 0.1, 0.1, 0.1, 0.1),
        ):
            msg.pack(D.MAVLink(None, 4, 1))
            rec.mavlink(float(i), "in", msg)
        rec.event(float(i), {"kind": "tick", "i": i})


def test_chunks_carry_no_message_index_and_a_topic_still_reads_alone() -> None:
    buf = io.BytesIO()
    with open_recorder(buf, metadata={}, attachments={}, chunk_size=1) as rec:
        _chunked_run(rec, 10)
    reader = make_reader(io.BytesIO(buf.getvalue()))
    summary = reader.get_summary()
    assert summary is not None and len(summary.chunk_indexes) >= 100  # a message a chunk
    assert all(not ci.message_index_offsets for ci in summary.chunk_indexes)
    got = [ch.topic for _, ch, _ in reader.iter_messages(topics=["/mavlink/in/VFR_HUD"])]
    assert got == ["/mavlink/in/VFR_HUD"] * 10


def test_what_the_writer_keeps_per_chunk_is_small(tmp_path: Path) -> None:
    """The writer holds every chunk's index until the file is finished: a long run's station
    grew by it (2.3 kB a chunk with message indexes over 27 channels, two chunks a second).
    Measured once the file is finished and garbage collected, while the recorder (and its
    writer) still exist: 57 B a chunk packed (gcs_rv.log.chunk_indexes), about 0.5 kB as the
    stock writer's objects and 1.3 kB with message indexes."""
    import gc
    import tracemalloc

    path = tmp_path / "run.mcap"  # a file: the data itself must not count
    # about a round a chunk (chunks close by size here, not by time): 6-11 channels each
    rec = open_recorder(path, metadata={}, attachments={}, chunk_size=1500, flush_period_s=3600.0)
    try:
        _chunked_run(rec, 20)  # warm: topics registered, caches filled
        deadline = time.monotonic() + 10.0
        while rec.health().queued and time.monotonic() < deadline:
            time.sleep(0.01)
        tracemalloc.start()
        before = tracemalloc.get_traced_memory()[0]
        _chunked_run(rec, 400)
    finally:
        rec.close()
    gc.collect()  # the writer leaves some Message objects in cycles: garbage, not kept
    kept = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    reader = make_reader(io.BytesIO(path.read_bytes()))
    summary = reader.get_summary()
    assert summary is not None
    chunks = len(summary.chunk_indexes)
    assert chunks >= 200
    assert kept / chunks < 100, f"{kept / chunks:.0f} B per chunk"
