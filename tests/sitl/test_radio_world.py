"""Radio and world: path loss as calibrated, obstacles cut links, the antenna peaks on target."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from gcs_rv.protocol import load_dialect
from sitl.engine import Simulation
from sitl.radio import Antenna, PathLoss, Radio, RadioConfig
from sitl.scenario import FIELD_RADIO, RoverSpec, Scenario
from sitl.sensors import ScanConfig
from sitl.world import Circle, Polygon, World


def test_path_loss_passes_through_both_calibration_points() -> None:
    pl = PathLoss.calibrated(2.0, -22.0, 40.0, -80.0)
    assert pl.rssi_dbm(2.0) == pytest.approx(-22.0)
    assert pl.rssi_dbm(40.0) == pytest.approx(-80.0)
    assert pl.distance_m(-80.0) == pytest.approx(40.0)
    samples = [pl.rssi_dbm(d) for d in (1, 2, 5, 10, 20, 40, 80)]
    assert samples == sorted(samples, reverse=True)


def test_shadowing_is_fixed_per_link_and_seeded() -> None:
    cfg = RadioConfig(PathLoss.calibrated(2.0, -22.0, 40.0, -80.0), shadowing_db=4.0)
    a, b = Radio(cfg, np.random.default_rng(5)), Radio(cfg, np.random.default_rng(5))
    assert a.shadow_db(1, 2) == a.shadow_db(2, 1) == b.shadow_db(1, 2)
    assert a.shadow_db(1, 2) != a.shadow_db(1, 3)


def test_antenna_pattern_is_3_db_down_at_half_the_beam_and_floored_behind() -> None:
    ant = Antenna(math.radians(60.0), front_to_back_db=20.0)
    assert ant.gain_db(0.0) == 0.0
    assert ant.gain_db(math.radians(30.0)) == pytest.approx(-3.0)
    assert ant.gain_db(math.radians(180.0)) == -20.0


def test_world_line_of_sight_collisions_and_rays() -> None:
    wall = Polygon(((5.0, -1.0), (6.0, -1.0), (6.0, 1.0), (5.0, 1.0)))
    bollard = Circle((0.0, 5.0), 0.5, blocks_los=False)
    world = World((wall, bollard))
    assert not world.line_of_sight((0.0, 0.0), (10.0, 0.0))
    assert world.line_of_sight((0.0, 0.0), (0.0, 10.0))  # the bollard does not block radio
    assert world.collides((0.0, 4.3), radius_m=0.3)
    assert not world.collides((0.0, 3.9), radius_m=0.3)
    assert world.ray((0.0, 0.0), 0.0, 20.0) == pytest.approx(5.0)
    assert world.ray((0.0, 0.0), math.pi / 2, 20.0) == pytest.approx(4.5)
    assert world.ray((0.0, 0.0), math.pi, 20.0) == 20.0


def two_rovers(
    distance_m: float, obstacles: tuple[Circle | Polygon, ...] = (), **radio: float
) -> Simulation:
    spec = replace(FIELD_RADIO, **radio)
    scenario = Scenario(
        name="pair",
        description="",
        rovers=(RoverSpec(1, 0.0, 0.0, 0.0), RoverSpec(2, distance_m, 0.0, 180.0)),
        leader=1,
        sensing_range_m=40.0,
        encounter_m=2.0,
        max_speed_m_s=0.2,
        radio=spec,
        obstacles=obstacles,
    )
    return Simulation(scenario, load_dialect(), seed=1)


def test_rssi_falls_with_distance_and_the_link_drops_past_r_m() -> None:
    rssi = []
    for d in (5.0, 20.0, 39.0, 41.0):
        sim = two_rovers(d, noise_db=0.0)
        link = sim.link(1, 2)
        assert link is not None
        rssi.append(link.rssi_dbm)
        assert link.up is (d <= 40.0)
    assert rssi == sorted(rssi, reverse=True)


def test_a_link_carries_its_own_fixed_shadowing() -> None:
    sim = two_rovers(20.0, shadowing_db=6.0, noise_db=0.0)
    link = sim.link(1, 2)
    assert link is not None
    shadow = sim.radio.shadow_db(1, 2)
    assert shadow != 0.0
    assert link.rssi_dbm == pytest.approx(sim.scenario.radio.path_loss.rssi_dbm(20.0) + shadow)
    sim.step(0.05)  # recomputed after a step: the same draw, not a new one
    again = sim.link(1, 2)
    assert again is not None and again.rssi_dbm == pytest.approx(link.rssi_dbm)


def test_a_large_obstacle_cuts_the_link_a_small_one_does_not() -> None:
    big = Polygon(((9.0, -3.0), (11.0, -3.0), (11.0, 3.0), (9.0, 3.0)))
    small = Circle((10.0, 0.0), 0.3, blocks_los=False)
    assert two_rovers(20.0, (small,)).link_up(1, 2)
    blocked = two_rovers(20.0, (big,))
    assert not blocked.link_up(1, 2)
    link = blocked.link(1, 2)
    assert link is not None and not link.los


@pytest.mark.parametrize("bearing_deg", [-90.0, -63.0, -20.0, 0.0, 14.0, 55.0, 90.0])
def test_the_antenna_sweep_peaks_within_one_step_of_the_true_bearing(bearing_deg: float) -> None:
    sim = two_rovers(20.0, noise_db=0.0)
    b = math.radians(bearing_deg)
    sim.rovers[2].body.x_m, sim.rovers[2].body.y_m = 20.0 * math.cos(b), 20.0 * math.sin(b)
    sim._update_links()
    rover = sim.rovers[1]
    while not rover.sweeps:
        sim._sense(rover)
        sim.now_s += 0.01
    sweep = rover.sweeps[0]
    assert len(sweep.steps) == len(ScanConfig().pans_rad)
    best = max(sweep.steps, key=lambda s: s.rssi_dbm.get(2, -999.0))
    assert abs(math.degrees(best.pan_rad) - bearing_deg) <= 10.0 + 1e-9
