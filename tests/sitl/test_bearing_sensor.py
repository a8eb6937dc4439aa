"""The bearing sensor of the paper's Sec. 7 (sim-60): one reading per neighbour every period,
its bearing as measured (noisy) and its RSSI, through the feed's JSON to the companion's DOA."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import pytest

from companion import doa
from companion.doa import DoaConfig
from companion.sources.sim import from_sitl
from companion.sweep import Sweep, SweepStep, from_json_dict, sane, to_json_dict
from gcs_rv.protocol import load_dialect
from sitl.engine import Simulation
from sitl.ports import FeedError, sweep_from_json, sweep_to_json
from sitl.scenario import FIELD_RADIO, RoverSpec, Scenario, sim_60
from sitl.sensors import ScanConfig
from sitl.sensors import Sweep as SitlSweep

SENSOR = ScanConfig(sweep_s=0.1, floor_dbm=-90.0, bearing_sensor=True, bearing_noise_deg=2.0)


def pair(bearing_deg: float, distance_m: float = 20.0, noise_deg: float = 2.0) -> Simulation:
    b = math.radians(bearing_deg)
    scenario = Scenario(
        name="pair",
        description="",
        rovers=(
            RoverSpec(1, 0.0, 0.0, 0.0),
            RoverSpec(2, distance_m * math.cos(b), distance_m * math.sin(b), 0.0),
            RoverSpec(3, 300.0, 0.0, 0.0),  # far out of reach: never heard
        ),
        leader=1,
        sensing_range_m=40.0,
        encounter_m=2.0,
        max_speed_m_s=0.2,
        radio=replace(FIELD_RADIO, noise_db=0.5),
        with_range=True,
        scan=replace(SENSOR, bearing_noise_deg=noise_deg),
    )
    return Simulation(scenario, load_dialect(), seed=3)


def readings(sim: Simulation, rover_id: int, n: int) -> list[SitlSweep]:
    rover = sim.rovers[rover_id]
    out: list[SitlSweep] = []
    while len(out) < n:
        sim._sense(rover)
        out.extend(rover.sweeps)
        rover.sweeps.clear()
        sim.now_s = round(sim.now_s + 0.05, 9)
    return out


@pytest.mark.parametrize("bearing_deg", [-150.0, -90.0, -20.0, 0.0, 35.0, 90.0, 179.0])
def test_each_reading_gives_the_true_bearing_within_its_noise(bearing_deg: float) -> None:
    sim = pair(bearing_deg)
    sweeps = readings(sim, 1, 40)
    errors = []
    for sweep in sweeps:
        assert len(sweep.steps) == 1 and set(sweep.bearings_rad) == {2}  # 3 is out of reach
        assert sweep.steps[0].rssi_dbm[2] >= SENSOR.floor_dbm
        assert sweep.ranges_m[2] == pytest.approx(20.0, abs=0.1)
        err = math.remainder(sweep.bearings_rad[2] - math.radians(bearing_deg), math.tau)
        errors.append(math.degrees(err))
    assert max(abs(e) for e in errors) < 4 * 2.0  # 4 sigma
    assert 0.5 < (sum(e * e for e in errors) / len(errors)) ** 0.5 < 4.0  # it is noisy
    gaps = [b.t_end_s - a.t_end_s for a, b in itertools.pairwise(sweeps)]
    assert all(g == pytest.approx(0.1) for g in gaps)  # one reading every sweep_s


def test_the_companion_takes_the_bearing_as_measured_through_the_feed() -> None:
    sim = pair(-63.0, noise_deg=0.0)
    (sitl_sweep,) = readings(sim, 1, 1)
    sweep = from_sitl(sweep_from_json(sweep_to_json(sitl_sweep)))
    estimates = doa.estimate(sweep, DoaConfig())
    assert set(estimates) == {2}
    est = estimates[2]
    assert math.degrees(est.bearing_rad) == pytest.approx(-63.0, abs=0.01)
    assert est.rssi_dbm == pytest.approx(sitl_sweep.steps[0].rssi_dbm[2], abs=0.01)
    assert est.confidence == 1.0


def test_a_weak_reading_has_no_confidence_and_a_bad_one_is_dropped() -> None:
    step = SweepStep(1.0, 0.0, {2: -70.0, 4: -99.0, 5: -60.0})
    sweep = Sweep(1, 1.0, 1.0, (step,), 0.0, 0.0, bearings_rad={2: 0.5, 4: -1.0, 5: math.nan})
    clean, dropped = sane(sweep)
    assert dropped == 1 and set(clean.bearings_rad) == {2, 4}
    est = doa.estimate(clean, DoaConfig(min_peak_dbm=-90.0))
    assert est[2].confidence == 1.0 and est[4].confidence == 0.0
    assert 5 not in est  # no bearing for it: not estimated from one omnidirectional reading
    assert from_json_dict(to_json_dict(clean)) == clean  # recorded and replayed as it was


def test_a_non_finite_bearing_on_the_feed_is_refused() -> None:
    sim = pair(10.0)
    (sitl_sweep,) = readings(sim, 1, 1)
    data = sweep_to_json(replace(sitl_sweep, bearings_rad={2: math.nan}))
    with pytest.raises(FeedError):
        sweep_from_json(data)


def test_sim_60_uses_range_and_bearing_sensors_as_the_paper() -> None:
    scan = sim_60().scan
    assert scan.bearing_sensor and scan.step_s == pytest.approx(0.1)  # 10 Hz, Sec. 7
