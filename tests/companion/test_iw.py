"""The `iw` scan source: parsing real output formats, and a sweep with a fake iw and servo.

Fixtures: `iw dev wlan1 scan` as iw 5.x prints it (nested capability blocks, both kinds of
"last seen"), as iw 3.x prints it (a space before "(on wlan0)"), `iw dev mesh0 station dump`,
and a file of odd and malformed lines (a signal before any header, bad MACs, nan, -inf,
0.00 dBm, missing units, duplicates, CRLF line ends, a truncated last block).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import pytest

from companion.config import IwSettings
from companion.sources import SourceContext
from companion.sources.iw import (
    MAV_CMD_DO_SET_SERVO,
    IwError,
    IwSource,
    MavlinkServo,
    SysfsPwmServo,
    iw_command,
    pan_angles,
    pulse_us,
    run_command,
)
from companion.sources.iw_parse import parse_scan, parse_station_dump, readings_by_system
from gcs_rv.link.commands import CommandRequest

FIXTURES = Path(__file__).with_name("fixtures")


def fixture(name: str) -> str:
    return (FIXTURES / name).read_text()


def test_iw5_scan_gives_signal_age_and_ssid_per_bss_and_skips_nested_blocks() -> None:
    got = parse_scan(fixture("iw_scan_iw5.txt"))
    assert sorted(got) == ["02:1a:11:f0:00:02", "02:1a:11:f0:00:03", "9c:3d:cf:12:34:56"]
    two = got["02:1a:11:f0:00:02"]
    assert (two.signal_dbm, two.age_ms, two.ssid) == (-47.0, 36.0, "rover-2")
    assert got["02:1a:11:f0:00:03"].signal_dbm == -71.0  # upper-case MAC, "-- associated"
    assert got["9c:3d:cf:12:34:56"].age_ms == 2280.0


def test_iw3_scan_with_a_space_before_the_interface() -> None:
    got = parse_scan(fixture("iw_scan_iw3.txt"))
    assert {k: (v.signal_dbm, v.age_ms) for k, v in got.items()} == {
        "02:1a:11:f0:00:04": (-58.0, 120.0)
    }


def test_station_dump_uses_the_latest_signal_not_the_average() -> None:
    got = parse_station_dump(fixture("iw_station_dump.txt"))
    assert {k: (v.signal_dbm, v.age_ms) for k, v in got.items()} == {
        "02:1a:11:f0:00:04": (-61.0, 216.0),
        "02:1a:11:f0:00:05": (-77.0, 4020.0),
        "02:1a:11:f0:00:06": (-49.0, 12.0),
    }  # :07 has only "signal avg", :08 only per-chain values: no reading


def test_odd_and_malformed_lines_are_skipped_one_by_one() -> None:
    got = parse_scan(fixture("iw_scan_malformed.txt"))
    assert {k: v.signal_dbm for k, v in got.items()} == {
        "02:1a:11:f0:00:06": -63.0,  # the later 0.00 dBm ("unknown") does not erase it
        "02:1a:11:f0:00:02": -52.0,  # seen twice: the fresher reading (40 ms, not 500 ms)
        "02:1a:11:f0:00:0a": -44.0,  # CRLF line ends
    }
    assert got["02:1a:11:f0:00:06"].age_ms is None  # "-5 ms ago" is no age
    assert parse_scan("") == {} and parse_station_dump("\x00\xff garbage") == {}


def test_the_bssid_map_names_the_rovers_and_old_results_are_left_out() -> None:
    readings = parse_scan(fixture("iw_scan_iw5.txt"))
    bssids = {"02:1a:11:f0:00:02": 2, "02:1a:11:f0:00:03": 3, "9c:3d:cf:12:34:56": 9}
    assert readings_by_system(readings, bssids, max_age_ms=1000) == {2: -47.0, 3: -71.0}
    assert readings_by_system(readings, {"02:1a:11:f0:00:03": 3}) == {3: -71.0}


def test_pan_angles_go_back_and_forth_over_180_and_round_over_360() -> None:
    half = IwSettings()
    assert [round(math.degrees(a)) for a in pan_angles(half, 0)][:3] == [-90, -80, -70]
    assert [round(math.degrees(a)) for a in pan_angles(half, 1)][:2] == [90, 80]
    full = IwSettings(sweep_deg=360, step_deg=30)
    assert len(pan_angles(full, 0)) == 12


def test_servo_pulses_span_the_configured_range_and_clamp() -> None:
    cfg = IwSettings(pwm_min_us=1000, pwm_max_us=2000, pan_range_deg=180)
    assert [pulse_us(math.radians(a), cfg) for a in (-90, 0, 45, 90, 120)] == [
        1000,
        1500,
        1750,
        2000,
        2000,
    ]


def test_iw_commands() -> None:
    assert iw_command("wlan1", IwSettings(freq_mhz=2412)) == [
        "iw",
        "dev",
        "wlan1",
        "scan",
        "freq",
        "2412",
        "flush",
    ]
    assert iw_command("mesh0", IwSettings(mode="station")) == [
        "iw",
        "dev",
        "mesh0",
        "station",
        "dump",
    ]


class FakeClock:
    def __init__(self) -> None:
        self.t_s = 0.0

    def __call__(self) -> float:
        return self.t_s


def context(clock: FakeClock, commands: list[CommandRequest], yaw: list[float]) -> SourceContext:
    async def command(request: CommandRequest) -> None:
        commands.append(request)

    return SourceContext(
        rover_id=1,
        clock=clock,
        speedup=100.0,
        yaw_rad=lambda: yaw.pop(0) if yaw else None,
        command=command,
    )


def scan_text(signal_dbm: float) -> str:
    return (
        f"BSS 02:1a:11:f0:00:02(on wlan1)\n\tsignal: {signal_dbm:.2f} dBm\n"
        "\tlast seen: 10 ms ago\nBSS 02:1a:11:f0:00:01(on wlan1)\n"
        "\tsignal: -30.00 dBm\n\tlast seen: 10 ms ago\n"
    )


async def test_a_sweep_steps_the_servo_through_the_flight_controller_and_reads_iw() -> None:
    clock, commands = FakeClock(), list[CommandRequest]()
    calls: list[Sequence[str]] = []

    async def fake_iw(argv: Sequence[str], timeout_s: float) -> str:
        calls.append(argv)
        clock.t_s += 0.1
        pan = math.radians(-90 + 10 * (len(calls) - 1))
        return scan_text(-60.0 - 12 * ((pan - math.radians(30)) / math.radians(60)) ** 2)

    cfg = IwSettings(settle_s=0.0)
    ctx = context(clock, commands, [0.1, 0.2])
    bssids = {"02:1A:11:F0:00:02": 2, "02:1a:11:f0:00:01": 1}  # 1 is our own AP
    source = IwSource(ctx, "wlan1", cfg, bssids, runner=fake_iw, sweeps_limit=1)
    sweeps = [s async for s in source.sweeps()]
    assert len(sweeps) == 1 and len(calls) == 19
    sweep = sweeps[0]
    assert (sweep.yaw_start_rad, sweep.yaw_end_rad) == (0.1, 0.2)
    assert all(set(s.rssi_dbm) == {2} for s in sweep.steps)  # own AP left out
    assert [c.command for c in commands] == [MAV_CMD_DO_SET_SERVO] * 19
    assert (commands[0].target_system, commands[0].params[:2]) == (1, (9.0, 1000.0))
    assert commands[-1].params[1] == 2000.0
    peak = max(sweep.steps, key=lambda s: s.rssi_dbm[2])
    assert math.degrees(peak.pan_rad) == pytest.approx(30.0)


async def test_a_failing_iw_or_servo_costs_a_step_not_the_sweep() -> None:
    clock, commands = FakeClock(), list[CommandRequest]()
    answers = iter([IwError("busy")] + [scan_text(-50.0)] * 40)

    async def flaky_iw(argv: Sequence[str], timeout_s: float) -> str:
        answer = next(answers)
        if isinstance(answer, Exception):
            raise answer
        return answer

    class BrokenServo:
        async def point(self, pan_rad: float) -> None:
            raise TimeoutError("no ack")

    source = IwSource(
        context(clock, commands, []),
        "wlan1",
        IwSettings(settle_s=0.0),
        {"02:1a:11:f0:00:02": 2},
        runner=flaky_iw,
        servo=BrokenServo(),
        sweeps_limit=1,
    )
    (sweep,) = [s async for s in source.sweeps()]
    assert sweep.steps[0].rssi_dbm == {} and sweep.steps[1].rssi_dbm == {2: -50.0}
    assert source.failed_reads == 1 + 19


async def test_the_sysfs_pwm_servo_writes_the_duty_cycle(tmp_path: Path) -> None:
    servo = SysfsPwmServo(tmp_path, IwSettings())
    await servo.point(0.0)
    assert (tmp_path / "duty_cycle").read_text() == "1500000\n"


async def test_the_mavlink_servo_asks_for_an_ack() -> None:
    commands: list[CommandRequest] = []
    servo = MavlinkServo(context(FakeClock(), commands, []), 11, IwSettings())
    await servo.point(math.radians(-45))
    assert commands[0].params[:2] == (11.0, 1250.0)


async def test_the_real_runner_reports_exit_status_and_timeouts() -> None:
    assert (await run_command(["echo", "signal"], 2.0)).strip() == "signal"
    with pytest.raises(IwError, match="exit 1"):
        await run_command(["false"], 2.0)
    with pytest.raises(IwError, match="no answer"):
        await run_command(["sleep", "5"], 0.1)
