"""gcs-rv's command line: bad usage is one line and exit 2; a headless run with no fleet ends
with a summary and exit 1; every run leaves a readable log."""

from __future__ import annotations

import json
import socket
from pathlib import Path

import pytest

from gcs_rv.cli import link_config, main, parser, station_config


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["run", "--root", "0"], "--root"),
        (["run", "--connect", "pigeon:1"], "pigeon"),
        (["run", "--speedup", "-1"], "--speedup"),
        (["run", "--timeout", "0"], "--timeout"),
        (["demo", "--port", "80"], "--port"),
        (["log", "check", "/no/such.mcap"], "/no/such.mcap"),
    ],
)
def test_bad_usage_is_one_line_and_exit_2(
    argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert needle in err


def test_a_port_in_use_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        assert main(["run", "--connect", f"udpin:127.0.0.1:{port}", "--headless"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(port) in err


def test_headless_with_no_fleet_times_out_with_a_summary_and_a_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    summary, log = tmp_path / "s.json", tmp_path / "run.mcap"
    rc = main(
        [
            "run",
            "--connect",
            "udpin:127.0.0.1:0",
            "--headless",
            "--start",
            "--fleet-timeout",
            "1",
            "--summary-json",
            str(summary),
            "--log",
            str(log),
        ]
    )
    assert rc == 1
    result = json.loads(summary.read_text())
    assert result["outcome"] == "timeout"
    assert result["rovers"] == {}
    assert main(["log", "check", str(log)]) == 0
    assert "complete" in capsys.readouterr().out


@pytest.mark.parametrize("speedup", [0.5, 1.0, 10.0])
def test_a_rover_is_lost_after_5_s_of_its_own_time_at_any_speedup(speedup: float) -> None:
    """The link's registry runs on the wall clock; the station's time is the vehicles'."""
    args = parser().parse_args(["run", "--speedup", str(speedup)])
    cfg = station_config(args)
    assert link_config(args, cfg).lost_after_s * cfg.speedup == pytest.approx(5.0)
