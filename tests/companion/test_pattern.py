"""The antenna-pattern fit (companion/pattern.py) against its model, read plainly.

The module fits every neighbour of a sweep at once with matrix products; here the same model
is written step by step for one neighbour (a reading is L + G(p - b), the least-squares L,
the censored steps' excess over the floor, a coarse grid, a fine grid round its best, a
parabola through the fine cost, sigma_b^2 = 2 sigma^2 / cost''), and the two must agree on
seeded random sweeps. Without noise, and with the pans inside the pattern's quadratic part,
the cost is exactly a parabola in b, so the fit recovers the bearing and the level exactly and
the confidence is known in closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from companion.pattern import FloatArray, PatternFit, fit, gain_db

BEAM_RAD = math.radians(60.0)
BACK_DB = 20.0
COARSE_RAD = math.radians(10.0)
FINE_RAD = math.radians(1.0)
NOISE_FLOOR_DB = 0.5
SCALE_RAD = math.radians(10.0)


def gain(off_rad: float) -> float:
    """G: -12 (phi / beam)^2 dB off boresight, no lower than the front-to-back ratio."""
    phi = math.remainder(off_rad, math.tau)
    return max(-12.0 * phi * phi / (BEAM_RAD * BEAM_RAD), -BACK_DB)


def cost_of(b: float, pans: list[float], rssi: list[float], floor: float | None) -> float:
    """The fit's cost of bearing b for one neighbour, and its level, step by step."""
    heard = [(p, r) for p, r in zip(pans, rssi, strict=True) if r == r]
    level = sum(r - gain(p - b) for p, r in heard) / max(len(heard), 1)
    total = sum((r - gain(p - b) - level) ** 2 for p, r in heard)
    if floor is not None:
        for p, r in zip(pans, rssi, strict=True):
            if r != r:  # censored: the model should lie below the floor
                total += max(level + gain(p - b) - floor, 0.0) ** 2
    return total


def level_of(b: float, pans: list[float], rssi: list[float]) -> float:
    heard = [(p, r) for p, r in zip(pans, rssi, strict=True) if r == r]
    return sum(r - gain(p - b) for p, r in heard) / max(len(heard), 1)


def reference(
    pans: list[float], rssi: list[float], floor: float | None
) -> tuple[float, float, float]:
    """(bearing, level, confidence) of one neighbour, by the search the module docstring names."""
    k = max(round(math.tau / COARSE_RAD), 8)
    coarse = [-math.pi + i * math.tau / k for i in range(k)]
    costs = [cost_of(b, pans, rssi, floor) for b in coarse]
    best = coarse[costs.index(min(costs))]
    steps = max(round(COARSE_RAD / FINE_RAD), 1)
    fine = [best + i * FINE_RAD for i in range(-steps, steps + 1)]
    fine_costs = [cost_of(b, pans, rssi, floor) for b in fine]
    j = min(max(fine_costs.index(min(fine_costs)), 1), len(fine) - 2)
    c0, c1, c2 = fine_costs[j - 1], fine_costs[j], fine_costs[j + 1]
    second = c0 - 2.0 * c1 + c2
    shift = 0.5 * FINE_RAD * (c0 - c2) / second if second > 0 else 0.0
    bearing = fine[j] + min(max(shift, -FINE_RAD), FINE_RAD)
    heard = sum(1 for r in rssi if r == r)
    sigma2 = max(cost_of(bearing, pans, rssi, floor) / max(heard - 2, 1), NOISE_FLOOR_DB**2)
    if second > 0:
        sigma_b2 = 2.0 * sigma2 / (second / FINE_RAD**2)
        confidence = 1.0 / (1.0 + sigma_b2 / SCALE_RAD**2)
    else:
        confidence = 0.0
    return bearing, level_of(bearing, pans, rssi), confidence


def run_fit(pans: FloatArray, rssi: FloatArray, floor: float | None) -> PatternFit:
    return fit(
        pans,
        rssi,
        beam_rad=BEAM_RAD,
        front_to_back_db=BACK_DB,
        floor_dbm=floor,
        coarse_rad=COARSE_RAD,
        fine_rad=FINE_RAD,
        noise_floor_db=NOISE_FLOOR_DB,
        confidence_scale_rad=SCALE_RAD,
    )


def test_the_gain_is_the_pattern_wrapped_and_floored() -> None:
    offs = np.array([0.0, 0.3, -0.3, math.tau + 0.3, math.pi, -math.pi + 0.01, 2.0])
    assert gain_db(offs.copy(), BEAM_RAD, BACK_DB).tolist() == pytest.approx(
        [gain(x) for x in offs.tolist()], rel=1e-12, abs=1e-12
    )


@pytest.mark.parametrize("true_rad", [0.3217, -1.234, 2.9, -3.05])
def test_without_noise_the_bearing_and_level_come_back_exactly(true_rad: float) -> None:
    """Pans within 70 deg of the bearing keep the pattern quadratic (above -20 dB until 77 deg):
    the residuals are -2c (b - b*) (p - mean p), the cost 4 c^2 S (b - b*)^2 with S the pans'
    spread, so the parabola is exact, and cost'' = 8 c^2 S."""
    pans = true_rad + np.radians(np.arange(-70.0, 70.1, 10.0))
    level = -61.5
    rssi = np.array([level + gain(p - true_rad) for p in pans.tolist()])[None, :]
    got = run_fit(pans, rssi, floor=None)
    assert got.bearing_rad[0] == pytest.approx(true_rad, abs=1e-9)
    assert got.level_dbm[0] == pytest.approx(level, abs=1e-9)
    c = 12.0 / BEAM_RAD**2
    spread = float(((pans - pans.mean()) ** 2).sum())
    sigma_b2 = 2.0 * NOISE_FLOOR_DB**2 / (8.0 * c * c * spread)  # no residual: the floor
    assert got.confidence[0] == pytest.approx(1.0 / (1.0 + sigma_b2 / SCALE_RAD**2), rel=1e-6)
    assert got.fitted.tolist() == [True]


@pytest.mark.parametrize("floor", [None, -80.0])
@pytest.mark.parametrize("seed", range(6))
def test_every_neighbour_is_fitted_as_the_plain_model_fits_it(
    seed: int, floor: float | None
) -> None:
    """Seeded sweeps of several neighbours, 180 or 360 deg, some steps not heard (censored
    against the floor when there is one): each row as the step-by-step reference gives it."""
    rng = np.random.default_rng(seed)
    span_deg = 360.0 if seed % 2 else 180.0
    pans = np.radians(np.arange(-span_deg / 2, span_deg / 2, 10.0))
    n = 7
    truth = rng.uniform(-math.pi, math.pi, n)
    rssi = np.array(
        [[-50.0 - 4.0 * i + gain(p - b) for p in pans.tolist()] for i, b in enumerate(truth)]
    )
    rssi += rng.normal(0.0, 1.5 + seed / 2, rssi.shape)
    rssi[rng.uniform(size=rssi.shape) < 0.25] = np.nan  # missed steps
    if floor is not None:
        rssi[rssi < floor] = np.nan  # below the adapter's floor
    rssi[3, :] = np.nan  # one never heard at all
    rssi[5, :] = np.nan  # one heard at one step only: without a floor, any bearing fits it
    rssi[5, 4] = -70.0
    got = run_fit(pans, rssi, floor)
    assert got.fitted.tolist() == [i not in (3,) for i in range(n)]
    for i in range(n):
        if i == 5 and floor is None:  # a cost of zero, but for rounding, at every bearing
            assert got.confidence[i] < 1e-6
            continue
        bearing, level, confidence = reference(pans.tolist(), rssi[i].tolist(), floor)
        assert got.bearing_rad[i] == pytest.approx(bearing, abs=1e-9), i
        if i != 3:
            assert got.level_dbm[i] == pytest.approx(level, abs=1e-9), i
        assert got.confidence[i] == pytest.approx(confidence, rel=1e-7, abs=1e-12), i


def test_a_sweep_of_one_neighbour_and_of_many_agree() -> None:
    """The fit of a row does not depend on the rows beside it (one row takes the matrix
    products' way, several the per-row way)."""
    rng = np.random.default_rng(7)
    pans = np.radians(np.arange(-180.0, 180.0, 10.0))
    rssi = rng.normal(-70.0, 3.0, (4, len(pans)))
    rssi[rng.uniform(size=rssi.shape) < 0.3] = np.nan
    together = run_fit(pans, rssi, floor=-80.0)
    for i in range(4):
        alone = run_fit(pans, rssi[i : i + 1], floor=-80.0)
        assert alone.bearing_rad[0] == pytest.approx(together.bearing_rad[i], abs=1e-9)
        assert alone.confidence[0] == pytest.approx(together.confidence[i], rel=1e-9)
