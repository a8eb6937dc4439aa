"""Recorded runs shared by the log tests: the paper's Scenario 3 and Scenario 1, recorded once
per test process (to memory, then to a file for the commands that take a path)."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import pytest

from gcs_rv.log import open_recorder
from tests.log.runs import Recorded, metadata, record_run


@dataclass(frozen=True)
class RunLog:
    data: bytes
    path: Path
    recorded: Recorded


def _record(scenario: str, folder: Path) -> RunLog:
    buf = io.BytesIO()
    with open_recorder(
        buf, metadata=metadata(scenario), attachments={"config.json": b'{"root": 1}'}
    ) as rec:
        recorded = record_run(rec, scenario)
    assert rec.health().ok, rec.health()
    path = folder / f"{scenario}.mcap"
    path.write_bytes(buf.getvalue())
    return RunLog(buf.getvalue(), path, recorded)


@pytest.fixture(scope="session")
def paper3(tmp_path_factory: pytest.TempPathFactory) -> RunLog:
    return _record("paper-3", tmp_path_factory.mktemp("paper3"))


@pytest.fixture(scope="session")
def paper1(tmp_path_factory: pytest.TempPathFactory) -> RunLog:
    return _record("paper-1", tmp_path_factory.mktemp("paper1"))
