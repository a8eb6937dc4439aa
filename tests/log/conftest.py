"""Recorded runs shared by the log tests: the paper's Scenario 3 and Scenario 1, recorded once
per test session (to memory, then to a file for the commands that take a path). Parallel
workers share them: the first records under a file lock, the others read its file.
"""

from __future__ import annotations

import fcntl
import io
import os
import pickle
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


def _shared(scenario: str, factory: pytest.TempPathFactory) -> RunLog:
    # Common to the xdist workers of this session (each has its own basetemp below the
    # session's), never to other sessions: without xdist the parent is pytest's root for every
    # session, and a recording left there by older code would be read back as this one's.
    base = factory.getbasetemp()
    folder = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "gcs-rv-log-runs"
    folder.mkdir(exist_ok=True)
    done = folder / f"{scenario}.pickle"
    with open(folder / f"{scenario}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            run = _record(scenario, folder)
            done.write_bytes(pickle.dumps((run.data, run.recorded)))
    data, recorded = pickle.loads(done.read_bytes())
    path = factory.mktemp(scenario) / f"{scenario}.mcap"
    path.write_bytes(data)
    return RunLog(data, path, recorded)


@pytest.fixture(scope="session")
def paper3(tmp_path_factory: pytest.TempPathFactory) -> RunLog:
    return _shared("paper-3", tmp_path_factory)


@pytest.fixture(scope="session")
def paper1(tmp_path_factory: pytest.TempPathFactory) -> RunLog:
    return _shared("paper-1", tmp_path_factory)
