"""Settings from TOML and flags: precedence, profiles, one-line errors naming the key."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from companion import cli
from companion import config as cfg
from companion.config import ConfigError, Settings

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "docs" / "rv-companion.toml"


def settings(argv: list[str]) -> list[Settings]:
    return cli.settings_from_args(cli.parser().parse_args(argv))


def test_the_sample_config_of_docs_loads_checks_and_resolves() -> None:
    (s,) = settings(["--config", str(SAMPLE)])
    assert (s.rover_id, s.source, s.autopilot) == (2, "iw:wlan1", "/dev/serial0:921600")
    assert s.bssids["02:1a:11:f0:00:03"] == 3 and math.isnan(s.doa.floor_dbm)
    assert cfg.doa_config(s).floor_dbm is None
    endpoints, _ = cli.resolve(s)
    assert [str(p) for p in endpoints.radio_peers] == ["udpout:192.168.10.255:14600"]
    assert endpoints.autopilot == "/dev/serial0:921600"


def test_flags_override_the_file_and_the_file_overrides_the_profile(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('profile = "sim"\nrover_id = 4\n[flooding]\nperiod_s = 0.5\n')
    (s,) = settings(
        [
            "--config",
            str(path),
            "--rover-id",
            "5",
            "--doa-estimator",
            "peak",
            "--no-flooding-forward-to-station",
        ]
    )
    assert s.rover_id == 5 and s.doa.estimator == "peak"
    assert s.flooding.period_s == 0.5  # the file, over the profile's 0.1
    assert s.detection.stale_s == 1.5 and s.neighbour_rate_hz == 10.0  # the profile's
    assert not s.flooding.forward_to_station
    (field,) = settings(["--profile", "field"])
    assert field.flooding.period_s == 1.0


def test_hosting_many_rovers_gives_each_its_own_simulator_ports() -> None:
    fleet = settings(
        ["--sim", "--rovers", "1-3,7", "--base-port", "21000", "--gcs", "udpout:127.0.0.1:21999"]
    )
    assert [s.rover_id for s in fleet] == [1, 2, 3, 7]
    endpoints = [cli.resolve(s)[0] for s in fleet]
    assert endpoints[3].autopilot == "udpout:127.0.0.1:21007"
    assert str(endpoints[3].radio_listen) == "udpin:127.0.0.1:21607"
    assert [str(p) for p in endpoints[3].radio_peers] == ["udpout:127.0.0.1:21299"]


@pytest.mark.parametrize(
    ("argv", "toml", "key"),
    [
        ([], "rover_id = 0\n", "rover_id"),
        ([], "[doa]\ngamma1_db = -2.0\n", "doa.gamma1_db"),
        ([], "[doa]\ngamma = 2.0\n", "doa.gamma"),
        ([], '[doa]\nestimator = "music"\n', "doa.estimator"),
        ([], 'speedup = "fast"\n', "speedup"),
        ([], "[detection]\nsense_down_dbm = -70.0\n", "detection.sense_down_dbm"),
        ([], "[flooding]\nrefresh_s = 20.0\n", "flooding.refresh_s"),
        ([], '[flooding]\nlisten = "udpout:1.2.3.4:5"\n', "flooding.listen"),
        ([], 'gcs = "carrier-pigeon"\n', "gcs"),
        ([], 'source = "iw:wlan1"\n', "bssids"),
        ([], '[bssids]\n"nope" = 3\n', "bssids.nope"),
        ([], '[iw]\nservo = "mavlink:99"\n', "iw.servo"),
        ([], 'source = "replay:/no/such.mcap"\n', "source"),
        ([], 'profile = "lab"\n', "profile"),
        ([], "[doa\n", "config"),
        (["--rovers", "1-3", "--source", "iw:wlan0"], "", "rovers"),
        (["--rovers", "5-2"], "", "rovers"),
    ],
)
def test_a_bad_value_is_one_line_naming_the_key_and_exit_code_2(
    argv: list[str], toml: str, key: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "c.toml"
    path.write_text(toml)
    assert cli.main(["--config", str(path), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"rv-companion: {key}: ")


def test_help_explains_every_setting() -> None:
    text = cli.parser().format_help()
    for section, cls in [(None, Settings), *cfg.SECTIONS.items()]:
        for name in cfg.scalar_fields(cls):
            flag = "--" + (f"{section}-{name}" if section else name).replace("_", "-")
            assert flag in text, flag
    assert "--rovers" in text and "--bssid" in text and "(default: 2.0)" in text


def test_bssid_flags_add_to_the_file(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('source = "iw:wlan1"\n[bssids]\n"02:1a:11:f0:00:03" = 3\n')
    (s,) = settings(["--config", str(path), "--bssid", "02:1A:11:F0:00:04=4"])
    assert s.bssids == {"02:1a:11:f0:00:03": 3, "02:1a:11:f0:00:04": 4}
    with pytest.raises(ConfigError, match="bssids"):
        settings(["--config", str(path), "--bssid", "02:1a:11:f0:00:04"])


def test_the_console_script_is_declared_and_runs_without_a_traceback() -> None:
    assert 'rv-companion = "companion.cli:main"' in (ROOT / "pyproject.toml").read_text()
    out = subprocess.run(
        [sys.executable, "-m", "companion.cli", "--doa-gamma1-db", "0"],
        capture_output=True,
        text=True,
        timeout=30,
        check=False,
    )
    assert out.returncode == 2
    assert out.stderr == "rv-companion: doa.gamma1_db: must be positive, got 0.0\n"
