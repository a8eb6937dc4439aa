"""`replay --rerun`: the recorded inputs of a paper-3 run, fed to a fresh core, give the same
decisions; an input altered after the fact, or records missing, are found."""

from __future__ import annotations

import io
import json

import pytest

from gcs_rv.log import topics
from gcs_rv.log.rerun import RerunError, core_setup, first_difference, rerun_log
from gcs_rv.station.profiles import FIELD, SIM
from tests.log.conftest import RunLog
from tests.log.edit import edited


def test_a_recorded_paper_3_run_reruns_identically(paper3: RunLog) -> None:
    result = rerun_log(io.BytesIO(paper3.data))
    assert result.identical, result.difference
    assert result.decisions == paper3.recorded.steps
    assert result.inputs == paper3.recorded.counts[topics.CORE_INPUT]


def _first_report_seen_by(data: bytes, rover: int, after_s: float) -> int:
    from gcs_rv.log.reader import LogReader

    with LogReader(io.BytesIO(data)) as reader:
        for msg in reader.messages({topics.CORE_INPUT}):
            obj = msg.json()
            wanted = obj["kind"] == "report" and obj["payload"]["rover_id"] == rover
            if wanted and obj["t_s"] >= after_s and obj["payload"]["neighbours"]:
                return msg.sequence
    raise AssertionError("no such report")


def test_an_altered_input_is_found_and_named(paper3: RunLog) -> None:
    # R2 (id 3) suddenly hears its target 30 dB stronger: an encounter that never happened
    seq = _first_report_seen_by(paper3.data, 3, after_s=100.0)

    def louder(topic: str, sequence: int, data: bytes) -> bytes:
        if topic != topics.CORE_INPUT or sequence != seq:
            return data
        obj = json.loads(data)
        for n in obj["payload"]["neighbours"]:
            n["rssi_dbm"] = -10.0
        return json.dumps(obj).encode()

    result = rerun_log(io.BytesIO(edited(paper3.data, louder)))
    assert not result.identical
    assert result.t_s is not None and result.t_s >= 100.0
    assert result.difference is not None and "recorded" in result.difference
    assert "step" in result.difference


def test_records_missing_from_the_log_make_a_rerun_fail_loudly(paper3: RunLog) -> None:
    drop = 500
    data = edited(
        paper3.data,
        lambda topic, seq, d: None if topic == topics.CORE_INPUT and seq == drop else d,
    )
    result = rerun_log(io.BytesIO(data))
    assert not result.identical and "1 core records missing" in (result.difference or "")


def test_the_core_is_built_from_the_recorded_configuration() -> None:
    meta = {topics.METADATA_NAME: {"root": "5", "profile": "sim", "detect_faults": "false"}}
    root, cfg = core_setup(meta)
    assert root == 5 and cfg == SIM.core_config(False)
    root, cfg = core_setup({topics.METADATA_NAME: {"root": "1"}})
    assert cfg == FIELD.core_config(True)
    with pytest.raises(RerunError, match="configuration"):
        core_setup({})


def test_first_difference_names_the_path() -> None:
    a = {"states": {"2": "moving", "3": "waiting"}, "commands": {"2": [0.1, 0.0, False]}}
    b = {"states": {"2": "moving", "3": "moving"}, "commands": {"2": [0.1, 0.0, False]}}
    assert first_difference(a, b) == 'states.3: recorded "waiting", rerun "moving"'
    assert first_difference(a, a) is None
    assert first_difference([1, 2], [1, 2, 3]) == ": recorded 2 items, rerun 3"
    assert first_difference({"x": 1}, {"x": 1.0}) is not None  # type counts
    assert "rerun has none" in (first_difference({"x": 1}, {}) or "")


def test_the_station_config_round_trips_through_the_log_metadata() -> None:
    from gcs_rv.log import run_attachments, run_metadata
    from gcs_rv.station.station import StationConfig

    cfg = StationConfig(root=3, profile=SIM, speedup=10.0, detect_faults=False)
    meta = run_metadata(cfg, scenario="sim-60", seed=7)
    assert meta["speedup"] == "10" and meta["scenario"] == "sim-60" and meta["seed"] == "7"
    assert core_setup({topics.METADATA_NAME: meta}) == (3, SIM.core_config(False))
    body = json.loads(run_attachments(cfg)[topics.CONFIG_ATTACHMENT])
    assert body["station"]["profile"]["name"] == "sim" and body["station"]["root"] == 3
