"""`gcs-rv report`: every figure of a paper-1 run, and the summary table of the station's
summary JSON, computed from the log alone."""

from __future__ import annotations

import io
import struct
from pathlib import Path

import pytest

from gcs_rv.log.figures import FIGURES, HEIGHT_PX, WIDTH_PX
from gcs_rv.log.progress import ProgressBar
from gcs_rv.log.report import write_report
from tests.log.conftest import RunLog

# The fields of gcs_rv.station.summary.summary(), top level and per rover.
SUMMARY_FIELDS = {
    "scenario",
    "seed",
    "outcome",
    "left_behind",
    "root",
    "time_to_gather_s",
    "connectivity_held",
    "tree_rebuilds",
    "collisions",
    "max_commanded_speed_m_s",
    "rovers",
}
ROVER_FIELDS = {"name", "arrived", "faulty", "fault", "lost", "targets", "states", "path_m"}


def png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    width, height = struct.unpack(">II", head[16:24])
    return width, height


@pytest.fixture(scope="module")
def report_dir(paper1: RunLog, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report")
    write_report(paper1.path, out)
    return out


def test_the_report_of_a_paper_1_run_draws_every_figure(report_dir: Path) -> None:
    for name in FIGURES:
        path = report_dir / name
        assert path.is_file() and path.stat().st_size > 10_000, name
        assert png_size(path) == (WIDTH_PX, HEIGHT_PX), name


def test_the_summary_has_the_station_summary_fields_and_the_papers_outcome(
    paper1: RunLog, report_dir: Path
) -> None:
    import json

    result = json.loads((report_dir / "summary.json").read_text())
    assert set(result) == SUMMARY_FIELDS
    assert all(set(r) == ROVER_FIELDS for r in result["rovers"].values())
    assert result["scenario"] == "paper-1" and result["seed"] == 0
    assert result["outcome"] == "gathered" and result["root"] == 1 and result["left_behind"] == []
    assert result["connectivity_held"] is True and result["collisions"] == 0
    assert 0 < result["max_commanded_speed_m_s"] <= 0.2 + 1e-9
    # Scenario 1: R2 (id 3) goes to R1 (id 2), then both to R0 (id 1); R3 (id 4) to R0
    rovers = result["rovers"]
    assert rovers["3"]["targets"] == [2, 1] and rovers["4"]["targets"] == [1]
    assert all(r["arrived"] for r in rovers.values())
    assert rovers["2"]["states"][-3:] == ["waiting", "moving", "arrived"]
    gathered_at = paper1.recorded.gathered_at_s
    assert gathered_at is not None and result["time_to_gather_s"] == pytest.approx(gathered_at)
    md = (report_dir / "summary.md").read_text()
    assert "| outcome | gathered |" in md and "| 3 | R2 | True |" in md
    assert all(f"![{name}]({name})" in md for name in FIGURES)


def test_a_fault_is_named_in_the_summary_as_the_station_named_it() -> None:
    # Scenario 2 up to just after R1 (id 2) is found faulty: the detail of the core's event
    from gcs_rv.log import open_recorder
    from gcs_rv.log.report import load
    from gcs_rv.log.summary import markdown, summary
    from tests.log.runs import metadata, record_run

    buf = io.BytesIO()
    with open_recorder(buf, metadata=metadata("paper-2"), attachments={}) as rec:
        record_run(rec, "paper-2", max_t_s=250.0)
    data, state = load(io.BytesIO(buf.getvalue()))
    faults = [e for e in data.events if e["kind"] == "fault"]
    assert [e["rover_id"] for e in faults] == [2]
    result = summary(data, state.metadata["gcs-rv"])
    rovers = result["rovers"]
    assert rovers["2"]["faulty"] and rovers["2"]["fault"] == faults[0]["detail"] != ""
    assert all(rovers[r]["fault"] is None and not rovers[r]["faulty"] for r in ("1", "3", "4"))
    md = markdown(result, [], "paper-2.mcap")
    assert f"| 2 | R1 | False | True | {faults[0]['detail']} | False |" in md


def test_a_log_without_truth_still_draws_every_figure(tmp_path: Path) -> None:
    from gcs_rv.log import open_recorder

    buf = io.BytesIO()
    with open_recorder(buf, metadata={"root": "1"}, attachments={}) as rec:
        rec.core_input(0.0, "start", {})
    log = tmp_path / "empty.mcap"
    log.write_bytes(buf.getvalue())
    report = write_report(log, tmp_path / "out")
    assert all(png_size(p) == (WIDTH_PX, HEIGHT_PX) for p in report.figures)
    assert report.summary["outcome"] == "timeout" and report.summary["rovers"] == {}


def test_the_progress_bar_shows_only_after_a_second() -> None:
    now = [0.0]
    out = io.StringIO()
    bar = ProgressBar("report", stream=out, clock=lambda: now[0])
    bar(10, 100)
    now[0] = 0.9
    bar(50, 100)
    assert out.getvalue() == ""
    now[0] = 1.2
    bar(60, 100)
    assert "report [" in out.getvalue() and "60%" in out.getvalue()
    bar.close()
    assert out.getvalue().endswith("\n")


def test_off_a_terminal_the_progress_bar_says_one_line_at_the_end(
    capsys: pytest.CaptureFixture[str],
) -> None:
    now = [0.0]
    bar = ProgressBar("report", clock=lambda: now[0])  # stderr, captured: not a terminal
    for k in range(1, 40):
        now[0] = k * 0.1
        bar(k * 100_000, 4_000_000)
    assert capsys.readouterr().err == ""  # no carriage-return redraws in a log file
    bar.close()
    assert capsys.readouterr().err == "report: 3.9 MB in 4 s\n"
