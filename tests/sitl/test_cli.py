"""rv-sitl's command line: listing, describing, and one-line errors with exit code 2."""

from __future__ import annotations

import json

import pytest

from sitl.cli import main


def test_list_and_describe(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--list-scenarios"]) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in ("paper-1", "paper-2", "paper-3", "sim-60", "random"))
    assert main(["--scenario", "random", "--rovers", "12", "--seed", "3", "--describe"]) == 0
    described = json.loads(capsys.readouterr().out)
    assert len(described["rovers"]) == 12
    assert described["profile"] == "sim"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--scenario", "nope"], "scenario"),
        (["--speedup", "0"], "--speedup"),
        (["--gcs", "carrier-pigeon"], "carrier-pigeon"),
        (["--vehicles", "tcp:127.0.0.1:5760"], "--vehicles"),
        (["--scenario-file", "/no/such/file.toml"], "no such file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert message in err.lower() or message in err


def test_leader_flag_picks_another_leader_and_is_checked(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["--scenario", "sim-60", "--leader", "30", "--describe"]) == 0
    assert json.loads(capsys.readouterr().out)["leader"] == 30
    assert main(["--scenario", "sim-60", "--leader", "61", "--describe"]) == 2
    assert "leader: 61 is not one of the rovers" in capsys.readouterr().err
