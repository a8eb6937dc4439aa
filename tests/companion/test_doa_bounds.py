"""The DOA estimators' arithmetic, exactly, where the synthetic sweeps of test_doa.py only
bound the error by a step: the parabola's vertex, where the peak is refined (inside a 180 deg
sweep, across the wrap of a 360 deg one) and where not (at a 180 deg sweep's edges, on a flat
top), the confidences' formulas, the wrap to (-pi, pi], and the weak-neighbour bound."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest

from companion.doa import (
    DoaConfig,
    Estimator,
    _parabola_vertex,
    centroid,
    estimate,
    from_bearing_sensor,
    peak,
    wrap_rad,
)
from companion.sweep import Sweep, SweepStep

HALF = np.radians(np.arange(-90.0, 91.0, 10.0))  # a 180 deg sweep, 19 steps
FULL = np.radians(np.arange(-180.0, 180.0, 10.0))  # a 360 deg sweep, 36 steps


def dome(pans_rad: npt.NDArray[np.float64], top_deg: float) -> npt.NDArray[np.float64]:
    """RSSI a parabola in dB round `top_deg` (the angle to it wrapped): the peak's parabola
    through three steps round the top finds it exactly."""
    off = np.degrees([math.remainder(float(p) - math.radians(top_deg), math.tau) for p in pans_rad])
    return np.asarray(-60.0 - 0.01 * off**2, dtype=np.float64)


def test_the_parabolas_vertex() -> None:
    xs = (-1.0, 0.5, 3.0)
    vertex = _parabola_vertex(xs, (5.0 - (-2.0) ** 2, 5.0 - 0.25, 5.0 - 4.0))
    assert vertex == pytest.approx((1.0, 5.0))  # y = 5 - (x - 1)^2
    assert _parabola_vertex((0.0, 1.0, 2.0), (3.0, 3.0, 3.0)) is None  # flat: no vertex


def test_inside_a_180_sweep_the_peak_is_refined_between_steps() -> None:
    est = peak(HALF, dome(HALF, 23.0), False)
    assert est is not None and math.degrees(est.bearing_rad) == pytest.approx(23.0)


@pytest.mark.parametrize(("top_deg", "edge"), [(-100.0, 0), (100.0, -1)])
def test_at_a_180_sweeps_edge_the_peak_is_not_extrapolated(top_deg: float, edge: int) -> None:
    est = peak(HALF, dome(HALF, top_deg), False)
    assert est is not None and est.bearing_rad == HALF[edge]


@pytest.mark.parametrize("top_deg", [173.0, -178.0])
def test_across_a_360_sweeps_wrap_the_peak_is_refined(top_deg: float) -> None:
    """The loudest step is the last (170 deg) or the first (-180 deg): its other neighbour
    is across the wrap."""
    est = peak(FULL, dome(FULL, top_deg), True)
    assert est is not None and math.degrees(est.bearing_rad) == pytest.approx(top_deg)


def test_three_steps_round_a_circle_are_enough_to_refine_the_peak() -> None:
    pans = np.radians([-120.0, 0.0, 120.0])
    est = peak(pans, dome(pans, 10.0), True)
    assert est is not None and math.degrees(est.bearing_rad) == pytest.approx(10.0)


def test_a_flat_top_is_not_refined() -> None:
    """Heard as loud at every step of a 360 deg sweep: no parabola, the first step stands."""
    est = peak(FULL, np.full(len(FULL), -60.0), True)
    assert est is not None and est.bearing_rad == wrap_rad(float(FULL[0]))
    assert est.confidence == 0.0


def test_the_peaks_confidence_is_its_contrast_over_the_median_in_tens_of_db() -> None:
    rssi = np.full(len(HALF), -65.0)
    rssi[9] = -60.0  # 5 dB over the median, at 0 deg
    est = peak(HALF, rssi, False)
    assert est is not None and est.bearing_rad == pytest.approx(0.0)
    assert est.rssi_dbm == pytest.approx(-60.0) and est.confidence == pytest.approx(0.5)


def test_the_centroids_confidence_is_the_weights_mean_resultant_length() -> None:
    rssi = np.full(len(FULL), np.nan)
    rssi[[18, 27]] = -60.0  # heard alike at 0 and 90 deg: half way, resultant 1/sqrt(2)
    est = centroid(FULL, rssi, 2.0, True)
    assert est is not None and math.degrees(est.bearing_rad) == pytest.approx(45.0)
    assert est.confidence == pytest.approx(math.sqrt(0.5))


def test_the_wrap_is_to_minus_pi_excluded_pi_included() -> None:
    assert wrap_rad(-math.pi) == math.pi and wrap_rad(math.pi) == math.pi
    assert wrap_rad(3 * math.pi) == math.pi


def sweep(rssi_dbm: list[float], bearings: dict[int, float] | None = None) -> Sweep:
    """Rover 1's 180 deg sweep hearing neighbour 2 at these levels, step by step."""
    steps = tuple(
        SweepStep(0.05 * k, float(pan), {2: level})
        for k, (pan, level) in enumerate(zip(HALF, rssi_dbm, strict=True))
    )
    return Sweep(1, 0.0, 1.0, steps, bearings_rad=bearings or {})


def test_a_neighbour_at_exactly_the_least_peak_is_estimated() -> None:
    cfg = DoaConfig()
    levels = [cfg.min_peak_dbm - 4.0] * len(HALF)
    levels[9] = cfg.min_peak_dbm
    assert estimate(sweep(levels), cfg, Estimator.PEAK)[2].confidence == pytest.approx(0.4)
    levels[9] = cfg.min_peak_dbm - 0.5  # below it: its loudest step, no confidence
    assert estimate(sweep(levels), cfg, Estimator.PEAK)[2].confidence == 0.0


def test_a_bearing_sensor_answers_for_the_neighbours_heard_at_the_least_peak_and_up() -> None:
    cfg = DoaConfig()
    levels = [cfg.min_peak_dbm] * len(HALF)
    got = from_bearing_sensor(sweep(levels, {2: 0.25, 3: -0.5}), cfg)
    assert list(got) == [2]  # 3 was never heard: no RSSI to give it
    assert got[2].bearing_rad == 0.25 and got[2].confidence == 1.0
