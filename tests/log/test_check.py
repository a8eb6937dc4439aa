"""`log check`: a complete file is described; a cut-off one is recovered into a valid file,
including the file a station leaves when it is killed with SIGKILL mid-run."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from mcap.reader import make_reader

from gcs_rv.log import topics
from gcs_rv.log.check import check, describe, recovered_path
from gcs_rv.log.reader import LogError, LogReader, read_state
from tests.log.conftest import RunLog


def test_a_complete_file_is_described(paper3: RunLog) -> None:
    result = check(paper3.path)
    assert result.state.complete and result.recovered_to is None
    text = "\n".join(describe(result, "paper-3.mcap"))
    assert "complete" in text and "/core/decision" in text and "gcsrv.Decision" in text
    assert f"{paper3.recorded.counts[topics.CORE_INPUT]:>9}" in text
    assert "attachment: gcsrv.xml" in text and "scenario=paper-3" in text
    assert "time span: 0.000 s to " in text


@pytest.mark.parametrize("fraction", [0.15, 0.5, 0.93])
def test_a_cut_off_file_is_recovered_up_to_its_last_complete_chunk(
    paper3: RunLog, tmp_path: Path, fraction: float
) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(paper3.data[: int(len(paper3.data) * fraction)])
    with pytest.raises(Exception):  # noqa: B017, PT011 - the mcap reader itself refuses it
        list(make_reader(io.BytesIO(cut.read_bytes())).iter_messages())
    result = check(cut)
    assert not result.state.complete and result.state.error
    assert result.recovered_to == recovered_path(cut) and result.recovered is not None
    recovered = result.recovered_to.read_bytes()
    # a valid file: the mcap reader reads it whole, with its summary
    reader = make_reader(io.BytesIO(recovered))
    n = sum(1 for _ in reader.iter_messages())
    assert n == result.state.messages == result.recovered.messages > 0
    attachments = {a.name for a in make_reader(io.BytesIO(recovered)).iter_attachments()}
    assert topics.DIALECT_ATTACHMENT in attachments
    assert "recovered:" in "\n".join(describe(result, str(cut)))


def test_not_an_mcap_file_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"hello, this is not a log")
    with pytest.raises(LogError, match="not an MCAP file"):
        read_state(bad)
    with pytest.raises(LogError, match="cannot open"):
        read_state(tmp_path / "missing.mcap")


CHILD = textwrap.dedent(
    """
    import sys, time
    from gcs_rv.log import open_recorder
    rec = open_recorder(sys.argv[1], metadata={"scenario": "killed"}, attachments={})
    t0 = time.monotonic()
    frame = {"t_s": 0.0, "rovers": [{"id": i, "x_m": float(i), "y_m": 0.0} for i in range(1, 11)],
             "obstacles": [], "links": []}
    i = 0
    while True:
        t = time.monotonic() - t0
        rec.core_input(t, "step", {})
        rec.truth(t, dict(frame, t_s=t))
        i += 1
        if i % 25 == 0:
            print(f"{t:.4f}", flush=True)
        time.sleep(0.002)
    """
)


def test_a_station_killed_with_sigkill_leaves_a_file_recoverable_to_its_last_second(
    tmp_path: Path,
) -> None:
    path = tmp_path / "killed.mcap"
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE, text=True
    )
    assert child.stdout is not None
    last = 0.0
    try:
        for line in child.stdout:
            last = float(line)
            if last >= 2.5:
                break
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait(10)
    assert child.returncode == -signal.SIGKILL and last >= 2.5
    result = check(path)
    assert not result.state.complete
    assert result.recovered is not None and result.recovered.end_ns is not None
    # everything recorded up to a second before the kill is there
    assert result.recovered.end_ns / 1e9 >= last - 1.0
    with LogReader(result.recovered_to or path) as reader:
        kinds = {m.topic for m in reader.messages()}
        assert reader.state.complete
    assert {topics.CORE_INPUT, topics.TRUTH_FRAME, topics.TRUTH_POSES} <= kinds
