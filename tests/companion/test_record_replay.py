"""Sweeps recorded to MCAP (JSON with a JSON schema) and replayed through the same source."""

from __future__ import annotations

import io
import json
import math
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from companion.record import SCHEMA_NAME, SweepRecorder, read_sweeps, topic
from companion.sources.replay import ReplaySource
from companion.sweep import Sweep, SweepFormatError, SweepStep, from_json_dict, to_json_dict
from tests.companion.synthetic import sweep_of


def two_rovers() -> list[Sweep]:
    a = sweep_of({2: 30.0})
    b = Sweep(3, 1.0, 2.0, (SweepStep(1.0, -math.pi / 2, {1: -70.5}),), None, None, {1: 4.2})
    return [a, b, sweep_of({2: -10.0}, sweep_index=1)]


def test_recorded_sweeps_read_back_equal_per_rover_in_log_time_order() -> None:
    stream = io.BytesIO()
    recorder = SweepRecorder(stream)
    recorder.start()
    a, b, c = two_rovers()
    for i, sweep in enumerate((a, b, c)):
        recorder.add(sweep, i * 1_000_000_000)
    recorder.finish()
    stream.seek(0)
    assert [s for _, s in read_sweeps(stream, 1)] == [a, c]
    stream.seek(0)
    assert list(read_sweeps(stream, 3)) == [(1_000_000_000, b)]
    stream.seek(0)
    reader = make_reader(stream)
    summary = reader.get_summary()
    assert summary is not None
    assert {ch.topic for ch in summary.channels.values()} == {topic(1), topic(3)}
    schema = next(iter(summary.schemas.values()))
    assert schema.name == SCHEMA_NAME and schema.encoding == "jsonschema"
    assert json.loads(schema.data)["required"] == ["rover_id", "t_start_s", "t_end_s", "steps"]
    with pytest.raises(RuntimeError):
        recorder.add(a, 0)


def test_malformed_recordings_raise_a_format_error() -> None:
    with pytest.raises(SweepFormatError):
        from_json_dict({"rover_id": 1, "t_start_s": 0, "t_end_s": 1, "steps": []})
    with pytest.raises(SweepFormatError):
        from_json_dict({**to_json_dict(sweep_of({2: 0.0})), "t_end_s": "never"})
    stream = io.BytesIO()
    writer = Writer(stream)
    writer.start()
    schema = writer.register_schema(SCHEMA_NAME, "jsonschema", b"{}")
    channel = writer.register_channel(topic(1), "json", schema)
    writer.add_message(channel, 0, b"{not json", 0)
    writer.finish()  # type: ignore[no-untyped-call]
    stream.seek(0)
    with pytest.raises(SweepFormatError, match="not JSON"):
        list(read_sweeps(stream, 1))


async def test_replay_paces_the_sweeps_as_recorded_divided_by_the_speedup(
    tmp_path: Path,
) -> None:
    path = tmp_path / "run.mcap"
    with path.open("wb") as stream:
        recorder = SweepRecorder(stream)
        recorder.start()
        for i in range(4):
            recorder.add(sweep_of({2: 10.0 * i}), i * 2_000_000_000)  # every 2 s
        recorder.finish()
    source = ReplaySource(path, 1, speedup=40.0)
    t0 = time.monotonic()
    got = [s async for s in source.sweeps()]
    elapsed = time.monotonic() - t0
    assert got == [sweep_of({2: 10.0 * i}) for i in range(4)]
    assert 0.14 <= elapsed < 1.0  # 3 gaps of 2 s at 40x: 0.15 s
