"""The log's commands as gcs_rv.cli will call them: register on a parser, dispatch, exit codes."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from gcs_rv.log import cli
from tests.log.conftest import RunLog


def parse(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="gcs-rv")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("run")
    cli.register(sub)
    return p.parse_args(argv)


def test_other_commands_are_not_ours() -> None:
    assert cli.dispatch(parse("run")) is None


def test_log_check_of_a_complete_file(paper3: RunLog, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.dispatch(parse("log", "check", str(paper3.path))) == 0
    out = capsys.readouterr().out
    assert "complete" in out and "/mavlink/in/GCSRV_NEIGHBOUR_LIST" in out


def test_log_check_of_a_truncated_file_recovers_it(
    paper3: RunLog, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(paper3.data[: len(paper3.data) // 2])
    out_path = tmp_path / "fixed.mcap"
    assert cli.dispatch(parse("log", "check", str(cut), "--out", str(out_path))) == 1
    out = capsys.readouterr().out
    assert "TRUNCATED" in out and f"written to {out_path}" in out
    assert cli.dispatch(parse("log", "check", str(out_path))) == 0


def test_rerun_exit_codes(
    paper3: RunLog, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.dispatch(parse("replay", str(paper3.path), "--rerun")) == 0
    assert "identical" in capsys.readouterr().out
    from gcs_rv.log import topics
    from tests.log.edit import edited

    seen: list[int] = []

    def lie(topic: str, seq: int, data: bytes) -> bytes:
        if topic == topics.CORE_DECISION and not seen:  # the first decision
            seen.append(seq)
            return data.replace(b'"gathered":false', b'"gathered":true')
        return data

    changed = tmp_path / "changed.mcap"
    changed.write_bytes(edited(paper3.data, lie))
    assert cli.dispatch(parse("replay", str(changed), "--rerun")) == 1
    out = capsys.readouterr().out
    assert out.startswith("DIFFERENT at step 1 at t=0.000 s: gathered: recorded true, rerun false")


def test_report_writes_the_folder_and_says_when_the_log_is_cut(
    paper3: RunLog, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(paper3.data[: len(paper3.data) // 10])
    out = tmp_path / "rep"
    assert cli.dispatch(parse("report", str(cut), "--out", str(out))) == 0
    text = capsys.readouterr().out
    assert (out / "summary.md").is_file() and f"wrote {out / 'summary.md'}" in text
    assert "is truncated" in text


@pytest.mark.parametrize(
    "argv",
    [
        ("log", "check", "{missing}"),
        ("replay", "{missing}", "--rerun"),
        ("report", "{missing}", "--out", "{tmp}"),
        ("log", "check", "{junk}"),
        ("replay", "{junk}"),
    ],
)
def test_unreadable_files_are_one_line_and_exit_2(
    argv: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x00" * 100)
    names = {"missing": tmp_path / "none.mcap", "junk": junk, "tmp": tmp_path / "o"}
    assert cli.dispatch(parse(*(a.format(**names) for a in argv))) == 2
    err = capsys.readouterr().err
    assert err.startswith("gcs-rv: ") and err.count("\n") == 1


def test_a_speed_out_of_range_is_bad_usage() -> None:
    with pytest.raises(SystemExit) as exc:
        parse("replay", "x.mcap", "--speed", "500")
    assert exc.value.code == 2
    assert parse("replay", "x.mcap", "--speed", "50").speed == 50.0
