"""`rv-sitl sweep`: a tiny sweep end to end (worker processes, CSV, plots), the fault mix,
and bad flags (one line, exit 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sitl.cli import main
from sitl.scenario import random_fleet
from sitl.sweep.faults import FaultMixError, parse_faults, with_faults
from sitl.sweep.report import read_csv


def test_a_tiny_sweep_gathers_every_fleet_no_faster_than_its_bound(tmp_path: Path) -> None:
    rc = main(
        [
            "sweep",
            "--rovers",
            "8",
            "--runs",
            "3",
            "--jobs",
            "2",
            "--seed",
            "0",
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 0
    rows = read_csv(tmp_path / "sweep.csv")
    assert [int(r["seed"]) for r in rows] == [0, 1, 2]
    for r in rows:
        assert r["outcome"] == "gathered" and int(r["stranded"]) == 0
        assert int(r["connectivity_violations"]) == 0
        assert int(r["rovers"]) == 8
        assert float(r["T_s"]) >= float(r["T_lb_s"]) > 0
        assert float(r["T_over_T_lb"]) == pytest.approx(
            float(r["T_s"]) / float(r["T_lb_s"]), rel=1e-3
        )
        assert 0 < float(r["path_ratio_mean"]) <= float(r["path_ratio_max"])
    for name in ("success.png", "time.png", "paths.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_fault_mix_takes_its_share_of_the_fleet_never_the_leader() -> None:
    mix = parse_faults("mobility:0.1,power_off:0.05,stuck:0")
    scenario = with_faults(random_fleet(41, 5), mix, np.random.default_rng(1))
    kinds = [(f.kind, f.ignore) for f in scenario.faults]
    assert kinds.count(("mobility", False)) == 4 and kinds.count(("power_off", False)) == 2
    assert ("mobility", True) not in kinds
    rovers = [f.rover for f in scenario.faults]
    assert len(set(rovers)) == 6 and scenario.leader not in rovers
    assert all(f.on_driven for f in scenario.faults if f.kind == "mobility")
    assert all(5 <= (f.after_driven_s or 0) <= 60 for f in scenario.faults if f.kind == "power_off")
    assert str(parse_faults("none")) == "none" and parse_faults("").fractions == ()


@pytest.mark.parametrize(
    "text", ["mobility", "teleport:0.1", "mobility:x", "mobility:1.5", "mobility:0.6,stuck:0.6"]
)
def test_a_bad_fault_mix_is_refused(text: str) -> None:
    with pytest.raises(FaultMixError, match="--faults"):
        parse_faults(text)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--rovers", "1"], "--rovers"),
        (["--runs", "0"], "--runs"),
        (["--jobs", "0"], "--jobs"),
        (["--dt", "0"], "--dt"),
        (["--faults", "teleport:0.5"], "teleport"),
        (["--frobnicate"], "unrecognized"),
        (["--runs", "many"], "invalid int"),
    ],
)
def test_bad_flags_are_one_line_and_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sweep", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
