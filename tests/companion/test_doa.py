"""DOA on synthetic sweeps from the simulator's antenna model (60 deg beam, 20 dB floor).

Without noise every estimator must recover the bearing within one scan step (10 deg) over
the whole sweep: the edges of a 180 deg sweep (where a centroid is pulled inward) and the
wrap of a 360 deg one (where a linear mean of angles would fail). The paper's centroid is
checked at its configured gamma1; the pattern match is held to a much tighter bound.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from companion.doa import DoaConfig, Estimator, centroid, estimate, peak, wrap_rad
from companion.sweep import Sweep, SweepStep, body_pans_rad
from tests.companion.synthetic import sweep_of

STEP_DEG = 10.0
ALL = tuple(Estimator)
CFG = DoaConfig()


def error_deg(estimated_rad: float, true_deg: float) -> float:
    return abs(math.degrees(wrap_rad(estimated_rad - math.radians(true_deg))))


def bearing(sweep: Sweep, kind: Estimator, cfg: DoaConfig = CFG) -> float:
    return estimate(sweep, cfg, kind)[2].bearing_rad


@settings(max_examples=60, deadline=None)
@given(true_deg=st.floats(-90.0, 90.0), kind=st.sampled_from(ALL), back=st.booleans())
def test_a_180_sweep_recovers_the_bearing_within_a_step_edges_included(
    true_deg: float, kind: Estimator, back: bool
) -> None:
    sweep = sweep_of({2: true_deg}, sweep_deg=180, sweep_index=1 if back else 0)
    assert error_deg(bearing(sweep, kind), true_deg) <= STEP_DEG


@settings(max_examples=60, deadline=None)
@given(true_deg=st.floats(-180.0, 180.0), kind=st.sampled_from(ALL))
def test_a_360_sweep_recovers_the_bearing_within_a_step_across_the_wrap(
    true_deg: float, kind: Estimator
) -> None:
    sweep = sweep_of({2: true_deg}, sweep_deg=360)
    assert error_deg(bearing(sweep, kind), true_deg) <= STEP_DEG


@pytest.mark.parametrize("true_deg", [-90.0, -85.0, 85.0, 90.0, 179.0, -179.0, 180.0])
def test_the_pattern_match_is_unbiased_at_the_edges_and_the_wrap(true_deg: float) -> None:
    sweep_deg = 180 if abs(true_deg) <= 90 else 360
    sweep = sweep_of({2: true_deg}, sweep_deg=sweep_deg)
    est = estimate(sweep, CFG, Estimator.PATTERN)[2]
    assert error_deg(est.bearing_rad, true_deg) < 0.5
    assert est.rssi_dbm == pytest.approx(-60.0, abs=0.1)  # the boresight level
    assert est.confidence > 0.9


def test_the_paper_centroid_is_pulled_inward_at_the_edge_more_as_gamma1_grows() -> None:
    """Eq. (7) as written: at +90 deg only half the beam is in the sweep."""
    sweep = sweep_of({2: 90.0}, sweep_deg=180)
    errors = [
        error_deg(bearing(sweep, Estimator.CENTROID, DoaConfig(gamma1_db=g)), 90.0)
        for g in (1.0, 2.0, 5.0, 10.0)
    ]
    assert errors == sorted(errors)
    assert errors[0] < STEP_DEG < errors[-1]  # 10 dB (a power-weighted mean) misses by > 10 deg


def test_at_the_wrap_a_linear_mean_would_point_backwards_the_circular_one_does_not() -> None:
    pans = np.radians(np.arange(-180.0, 180.0, 10.0))
    rssi = np.where(np.abs(pans) > math.radians(150), -60.0, -90.0)  # heard only behind
    linear = centroid(pans, rssi, 2.0, full_circle=False)
    circular = centroid(pans, rssi, 2.0, full_circle=True)
    assert linear is not None and circular is not None
    assert error_deg(linear.bearing_rad, 180.0) > 90.0
    assert error_deg(circular.bearing_rad, 180.0) < 1.0


@pytest.mark.parametrize("kind", ALL)
def test_the_rovers_own_turn_during_the_sweep_is_corrected(kind: Estimator) -> None:
    """Turning right 40 deg during a sweep smears a fixed neighbour over the pans; the
    bearing is reported relative to the body at the end of the sweep."""
    turned = sweep_of({2: 20.0}, sweep_deg=360, turn_deg=40.0)
    assert error_deg(bearing(turned, kind), 20.0) <= 2.0
    unknown = Sweep(turned.rover_id, turned.t_start_s, turned.t_end_s, turned.steps)
    assert error_deg(bearing(unknown, Estimator.PATTERN), 20.0) > 10.0  # what it corrects


def test_body_pans_interpolate_the_yaw_the_short_way_round() -> None:
    steps = (SweepStep(0.0, 0.0, {}), SweepStep(1.0, 0.0, {}), SweepStep(2.0, 0.0, {}))
    sweep = Sweep(
        1, 0.0, 2.0, steps, yaw_start_rad=math.radians(170), yaw_end_rad=math.radians(-170)
    )
    # +20 deg of turn across the +-180 wrap: the first pan looked 20 deg further left
    assert np.degrees(body_pans_rad(sweep)) == pytest.approx([-20.0, -10.0, 0.0])


def test_noise_lowers_the_confidence_and_the_pattern_beats_the_peak_under_noise() -> None:
    rng = np.random.default_rng(7)
    truth = rng.uniform(-80, 80, 200)
    errors: dict[Estimator, list[float]] = {k: [] for k in ALL}
    clean = estimate(sweep_of({2: 0.0}), CFG)[2].confidence
    noisy_conf = []
    for t in truth:
        sweep = sweep_of({2: float(t)}, noise_db=2.0, level_dbm=-70.0, rng=rng)
        for kind in ALL:
            est = estimate(sweep, CFG, kind)[2]
            errors[kind].append(error_deg(est.bearing_rad, float(t)))
            if kind is Estimator.PATTERN:
                noisy_conf.append(est.confidence)
    assert float(np.median(noisy_conf)) < clean
    assert np.median(errors[Estimator.PATTERN]) < np.median(errors[Estimator.PEAK])


def test_several_neighbours_in_one_sweep_and_weak_ones_get_no_confidence() -> None:
    sweep = sweep_of({2: -40.0, 3: 30.0, 4: 70.0}, sweep_deg=180)
    weak = sweep_of({5: 0.0}, sweep_deg=180, level_dbm=-91.0)
    merged = Sweep(
        1,
        0.0,
        sweep.t_end_s,
        tuple(
            SweepStep(a.t_s, a.pan_rad, {**a.rssi_dbm, **b.rssi_dbm})
            for a, b in zip(sweep.steps, weak.steps, strict=True)
        ),
        sweep.yaw_start_rad,
        sweep.yaw_end_rad,
    )
    out = estimate(merged, CFG)
    assert sorted(out) == [2, 3, 4, 5]
    for n, t in ((2, -40.0), (3, 30.0), (4, 70.0)):
        assert error_deg(out[n].bearing_rad, t) < 0.5
    assert out[5].confidence == 0.0 and out[5].rssi_dbm == pytest.approx(-91.0)


def test_a_neighbour_heard_at_one_step_only_is_still_estimated() -> None:
    pans = np.radians(np.arange(-90.0, 91.0, 10.0))
    rssi = np.full(len(pans), np.nan)
    rssi[12] = -75.0
    assert peak(pans, rssi, False) is not None
    steps = tuple(
        SweepStep(i * 0.05, float(p), {} if math.isnan(r) else {2: float(r)})
        for i, (p, r) in enumerate(zip(pans, rssi, strict=True))
    )
    for kind in ALL:
        est = estimate(Sweep(1, 0.0, 1.0, steps), CFG, kind)[2]
        assert error_deg(est.bearing_rad, 30.0) <= STEP_DEG
