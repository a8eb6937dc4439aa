"""The options issue 9 added: `--on-leader-lost`, `--stay` (gcs-rv run) and `--scenario-file`
(gcs-rv demo, passed to rv-sitl); bad input is one line and exit code 2."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from gcs_rv.cli import main, parser, station_config
from gcs_rv.demo import describe, sitl_command


def test_run_options_reach_the_station_config() -> None:
    args = parser().parse_args(["run", "--on-leader-lost", "next", "--stay"])
    cfg = station_config(args)
    assert cfg.on_leader_lost == "next" and cfg.hold_when_gathered is False
    default = station_config(parser().parse_args(["run"]))
    assert default.on_leader_lost == "hold" and default.hold_when_gathered is True


def test_a_bad_leader_policy_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["run", "--on-leader-lost", "maybe"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--on-leader-lost" in err


def test_the_demo_hands_its_scenario_file_to_rv_sitl(tmp_path: Path) -> None:
    args = parser().parse_args(["demo", "--scenario-file", str(tmp_path / "s.toml")])
    cmd = sitl_command(args, 14551)
    assert cmd[cmd.index("--scenario-file") + 1] == str(tmp_path / "s.toml")


def test_a_missing_scenario_file_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nope.toml"
    assert main(["demo", "--headless", "--scenario-file", str(missing)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no such file" in err and str(missing) in err


def test_describe_reads_the_scenario_file(tmp_path: Path) -> None:
    from sitl.scenario import paper_1
    from tests.e2e.scenario_file import write

    path = write(tmp_path / "p.toml", paper_1())
    args = argparse.Namespace(scenario="sim-60", seed=0, rovers=None, scenario_file=path)
    info = describe(args)
    assert info["name"] == "paper-1" and info["rovers"] == [1, 2, 3, 4]
