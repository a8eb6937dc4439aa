"""Mobility faults: a waiting parent that moves, a moving rover that makes no progress."""

from __future__ import annotations

import math

from gcs_rv.core.faults import FaultConfig, FaultMonitor, RoverInputs
from gcs_rv.core.model import Neighbour
from gcs_rv.core.model import RoverState as S

CFG = FaultConfig(
    moving_speed_m_s=0.1,
    settle_s=2.0,
    still_window_s=3.0,
    bearing_drift_rad=math.radians(45),
    progress_window_s=10.0,
    min_range_gain_m=0.5,
    min_rssi_gain_db=2.0,
    rssi_smoothing=1.0,
)


def seen(
    rover: int, bearing_rad: float = 0.0, rssi: float = -60.0, range_m: float | None = None
) -> Neighbour:
    return Neighbour(rover, bearing_rad, rssi, range_m)


def test_a_waiting_parent_that_keeps_moving_is_faulty_after_settle_and_window() -> None:
    mon = FaultMonitor(CFG)
    found = []
    for t in range(12):
        inputs = {2: RoverInputs(S.WAITING, 1, 0.3, None), 1: RoverInputs(S.ROOT, None, 0.0, None)}
        found.append((t, mon.check(inputs, float(t))))
    faulty_at = [t for t, f in found if f]
    assert faulty_at[0] == 5  # settles until t=2, then 3 s above the threshold
    fault = found[5][1][0]
    assert fault.rover_id == 2 and "should hold still" in fault.reason


def test_braking_and_brief_pushes_are_not_faults() -> None:
    mon = FaultMonitor(CFG)
    speeds = [0.5, 0.4, 0.3, 0.05, 0.2, 0.2, 0.05, 0.2, 0.2, 0.0, 0.0]
    for t, v in enumerate(speeds):
        assert mon.check({2: RoverInputs(S.MERGED, 3, v, None)}, float(t)) == []


def test_a_moving_rover_that_does_not_close_on_a_stationary_target_is_faulty() -> None:
    mon = FaultMonitor(CFG)
    results = []
    for t in range(25):
        # Closes in for 5 s, then circles at 15 m.
        r = 20.0 - t if t < 5 else 15.0 + 0.2 * math.sin(t)
        inputs = {
            3: RoverInputs(S.MOVING, 2, 0.2, seen(2, range_m=r)),
            2: RoverInputs(S.WAITING, 1, 0.0, None),
        }
        results.append(mon.check(inputs, float(t)))
    faulty_at = [t for t, f in enumerate(results) if f]
    assert faulty_at == [15]  # last gain at t=5 (16 m -> 14.8 m), then 10 s without one
    assert "no progress toward 2" in results[15][0].reason


def test_progress_by_rssi_when_there_is_no_range() -> None:
    mon = FaultMonitor(CFG)
    for t in range(30):
        rssi = -80.0 + 1.0 * t  # 1 dB/s: steady progress
        inputs = {
            3: RoverInputs(S.MOVING, 2, 0.2, seen(2, rssi=rssi)),
            2: RoverInputs(S.WAITING, 1, 0.0, None),
        }
        assert mon.check(inputs, float(t)) == []


def test_no_progress_is_not_judged_toward_a_target_that_moves() -> None:
    mon = FaultMonitor(CFG)
    for t in range(30):
        inputs = {
            3: RoverInputs(S.MOVING, 2, 0.2, seen(2, range_m=10.0)),
            2: RoverInputs(S.MOVING, 1, 0.2, None),
        }
        assert mon.check(inputs, float(t)) == []


def test_a_child_holding_still_sees_its_waiting_parent_drift() -> None:
    mon = FaultMonitor(CFG)
    faults = []
    for t in range(8):
        bearing = math.radians(20.0 * t)  # the parent swings round the child
        inputs = {
            4: RoverInputs(S.WAITING, 3, 0.0, seen(3, bearing_rad=bearing)),
            3: RoverInputs(S.WAITING, 1, 0.0, None),
            5: RoverInputs(S.MOVING, 4, 0.2, seen(4, range_m=10.0 - t)),
        }
        faults.append(mon.check(inputs, float(t)))
    flagged = [(t, f[0].rover_id) for t, f in enumerate(faults) if f]
    assert flagged[0] == (5, 3)  # watched from t=2 (both settled), 60 deg by t=5
    assert "seen by 4" in faults[5][0].reason


def test_a_parent_braking_as_it_starts_to_wait_is_no_fault() -> None:
    """Both just told to hold still: the parent (a metre off) brakes and its bearing swings
    by 90 deg in the first second; after `settle_s` it stands, and nothing is reported."""
    mon = FaultMonitor(CFG)
    for k in range(40):
        t = 0.1 * k
        bearing = math.radians(min(90.0 * t, 90.0))
        inputs = {
            4: RoverInputs(S.WAITING, 3, 0.0, seen(3, bearing_rad=bearing)),
            3: RoverInputs(S.WAITING, 1, 0.0, None),
            5: RoverInputs(S.MOVING, 4, 0.2, seen(4, range_m=10.0 - t)),
        }
        assert mon.check(inputs, t) == [], t


def test_bearing_noise_below_the_threshold_is_no_fault() -> None:
    mon = FaultMonitor(CFG)
    for t in range(20):
        bearing = math.radians(20.0 * (-1) ** t)
        inputs = {
            4: RoverInputs(S.WAITING, 3, 0.0, seen(3, bearing_rad=bearing)),
            3: RoverInputs(S.MERGED, 1, 0.0, None),
            5: RoverInputs(S.MOVING, 4, 0.2, seen(4, range_m=30.0 - t)),
        }
        assert mon.check(inputs, float(t)) == []


def test_no_progress_is_not_judged_while_the_rover_steers_round_an_obstacle() -> None:
    mon = FaultMonitor(CFG)
    for t in range(25):
        inputs = {
            3: RoverInputs(S.MOVING, 2, 0.2, seen(2, range_m=15.0), avoiding=t < 20),
            2: RoverInputs(S.WAITING, 1, 0.0, None),
        }
        assert mon.check(inputs, float(t)) == [], t  # the window restarts when it stops


def test_a_rover_retargeted_back_and_forth_is_still_found_faulty() -> None:
    """A wandering rover whose link flaps, so that its parent alternates, still makes no
    progress toward any of them: going back to a parent it had within the window does not
    reset the time without progress (only the first change, to a parent new to it, does)."""
    mon = FaultMonitor(CFG)
    faulty_at = None
    for t in range(30):
        target = 1 if (t // 3) % 2 == 0 else 3  # a new target every 3 s
        inputs = {
            2: RoverInputs(S.MOVING, target, 0.2, seen(target, rssi=-75.0)),
            1: RoverInputs(S.ROOT, None, 0.0, None),
            3: RoverInputs(S.WAITING, 1, 0.0, None),
        }
        if mon.check(inputs, float(t)) and faulty_at is None:
            faulty_at = t
    assert faulty_at == 13  # fresh at t=3 (3 is new), then 10 s across the flaps back and forth


def test_a_rover_re_parented_to_a_new_parent_gets_a_whole_window_toward_it() -> None:
    """Paper-3: R2 closes too slowly on R1 to gain 2 dB, R1 is powered off, R2 is re-parented
    to R3. It must not be called faulty for the time spent on R1 before it could close on R3;
    if it then makes no progress toward R3 either, it is faulty a whole window later."""
    mon = FaultMonitor(CFG)
    first: tuple[int, str] | None = None
    for t in range(40):
        if t < 8:  # toward R1: 0.1 dB/s, under 2 dB in the 8 s before R1 goes
            target, rssi = 2, -75.0 + 0.1 * t
        else:  # toward R3: 0.5 dB/s for 6 s, then no closer
            target, rssi = 4, -78.0 + 0.5 * min(t - 8, 6)
        inputs = {
            3: RoverInputs(S.MOVING, target, 0.2, seen(target, rssi=rssi)),
            target: RoverInputs(S.WAITING, 1, 0.0, None),
        }
        found = mon.check(inputs, float(t))
        if found and first is None:
            first = (t, found[0].reason)
    # 2 dB gained toward R3 by t=12 (-76 dB), then no more: faulty 10 s later, not at t=10.
    assert first is not None and first[0] == 22 and "no progress toward 4" in first[1]


def test_a_high_first_sample_does_not_raise_the_bar_for_a_slow_healthy_rover() -> None:
    """Far out, RSSI rises slowest (paper-1's R1 sets off 37 m from R0: about 3 dB in 30 s,
    against the field profile's 1.5 dB). Here the window asks 2 dB and the rover closes 2.5:
    with the first sample, 1 dB high by noise, as the best to beat, it had to close 3 dB.
    Its level is where the readings settle instead."""
    mon = FaultMonitor(CFG)
    found = []
    for t in range(25):
        rssi = -80.0 + 0.25 * t + (1.0 if t == 0 else 0.0)  # 2.5 dB a window, 1 dB high first
        inputs = {
            3: RoverInputs(S.MOVING, 2, 0.2, seen(2, rssi=rssi)),
            2: RoverInputs(S.WAITING, 1, 0.0, None),
        }
        found += mon.check(inputs, float(t))
    assert found == []
    # A rover that only holds its level is still faulty a window after it started.
    mon = FaultMonitor(CFG)
    stuck = [
        mon.check(
            {
                3: RoverInputs(S.MOVING, 2, 0.2, seen(2, rssi=-80.0 + (1.0 if t == 0 else 0.0))),
                2: RoverInputs(S.WAITING, 1, 0.0, None),
            },
            float(t),
        )
        for t in range(15)
    ]
    assert [t for t, f in enumerate(stuck) if f] == [10]


def test_a_speed_of_exactly_the_threshold_is_holding_still() -> None:
    """`moving_speed_m_s` is the fastest a rover holding still may creep; a hair faster for
    the settle and the window is a fault (at t=5, as in the test above)."""
    for speed, faulty_at in (
        (CFG.moving_speed_m_s, []),
        (math.nextafter(CFG.moving_speed_m_s, 1.0), [5]),
    ):
        mon = FaultMonitor(CFG)
        found = [
            t for t in range(12) if mon.check({2: RoverInputs(S.WAITING, 1, speed, None)}, float(t))
        ]
        assert found[:1] == faulty_at, speed


def test_back_to_a_parent_left_exactly_a_window_ago_is_a_new_parent() -> None:
    """Rover 3 makes no progress at all: toward 2 from t=0, toward 4 from t=4, then back to 2.
    Back at t=13 (2 was left 9 s before, within the window) the time without progress runs on
    from t=4, and it is faulty at t=14; back at exactly t=14 (left a whole window before) 2 is
    a parent it has not had lately, and it gets a whole window toward it: faulty at t=24."""
    for back_t, faulty_at in ((13, 14), (14, 24)):
        mon = FaultMonitor(CFG)
        found = []
        for t in range(30):
            target = 4 if 4 <= t < back_t else 2
            inputs = {
                3: RoverInputs(S.MOVING, target, 0.2, seen(target, range_m=15.0)),
                2: RoverInputs(S.WAITING, 1, 0.0, None),
                4: RoverInputs(S.WAITING, 1, 0.0, None),
            }
            if any(f.rover_id == 3 for f in mon.check(inputs, float(t))):
                found.append(t)
        assert found[:1] == [faulty_at], back_t


def test_a_bearing_drift_of_exactly_the_threshold_is_no_fault() -> None:
    """A fault is a drift by more than `bearing_drift_rad`: the child watches from t=2 (both
    settled); a turn of exactly 45 deg is none, a hair more is (math.remainder is exact here)."""
    limit = CFG.bearing_drift_rad
    for turn, faulty in ((limit, False), (math.nextafter(limit, 4.0), True)):
        mon = FaultMonitor(CFG)
        flagged = set()
        for t in range(6):
            inputs = {
                4: RoverInputs(S.WAITING, 3, 0.0, seen(3, bearing_rad=0.0 if t < 3 else turn)),
                3: RoverInputs(S.WAITING, 1, 0.0, None),
            }
            flagged |= {f.rover_id for f in mon.check(inputs, float(t))}
        assert flagged == ({3} if faulty else set()), turn
