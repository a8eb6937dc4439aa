"""The antenna-pattern estimator of the DOA, for every neighbour of a sweep at once (numpy).

Why this exists: a sweep in a dense fleet hears dozens of access points, and the companion
host runs 60 companions on one core; fitting neighbour by neighbour in Python loops is what
would not fit. Here the fit of all neighbours is one set of array operations.

The model of a reading at pan p from a neighbour at bearing b with boresight level L is
L + G(p - b), G the antenna's pattern (doa.AntennaModel). For a candidate b the least-squares
L is the mean of (reading - G) over the steps where the neighbour was heard; the cost is the
sum of squared residuals, plus, for the steps where it was not heard, the square of how far
the model lies above the adapter's floor (a censored reading: "below the floor"). The
bearing is searched on a coarse grid over the whole circle, then on a fine grid around the
coarse best, then refined by a parabola through the fine cost. Confidence: the bearing's
standard error from the cost's curvature, sigma_b^2 = 2 sigma^2 / cost'', with sigma^2 the
residual variance (at least the noise floor), mapped to 1 / (1 + (sigma_b / scale)^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class PatternFit:
    bearing_rad: FloatArray  # (N,), unwrapped
    level_dbm: FloatArray  # (N,)
    confidence: FloatArray  # (N,)
    fitted: BoolArray  # (N,): False where the neighbour was never heard


def gain_db(off_rad: FloatArray, beam_rad: float, front_to_back_db: float) -> FloatArray:
    phi = off_rad - math.tau * np.rint(off_rad * (1.0 / math.tau))
    phi *= phi
    phi *= -12.0 / (beam_rad * beam_rad)
    gain: FloatArray = np.maximum(phi, -front_to_back_db, out=phi)
    return gain


@dataclass(frozen=True, slots=True)
class _Problem:
    pans: FloatArray  # (K,)
    readings: FloatArray  # (N, K), 0 where not heard
    heard: FloatArray  # (N, K), 1.0 / 0.0
    count: FloatArray  # (N,), steps heard (at least 1)
    beam_rad: float
    front_to_back_db: float
    floor_dbm: float | None

    def cost(self, candidates: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(cost, level), each (N, C), for candidate bearings (N or 1, C).

        Sum over heard steps of (r - g - L)^2 = sum h r^2 - 2 sum h r g + sum h g^2 - n L^2,
        L = (sum h r - sum h g) / n: products over the steps, no (N, C, K) temporaries but g.
        """
        g = gain_db(
            self.pans[None, None, :] - candidates[:, :, None], self.beam_rad, self.front_to_back_db
        )
        r, h = self.readings, self.heard
        if g.shape[0] == 1:
            rg, hg, hg2 = r @ g[0].T, h @ g[0].T, h @ (g[0] * g[0]).T
        else:
            rg = np.einsum("nk,nck->nc", r, g)
            hg = np.einsum("nk,nck->nc", h, g)
            hg2 = np.einsum("nk,nck->nc", h, g * g)
        n = self.count[:, None]
        level = (r.sum(axis=1)[:, None] - hg) / n
        cost = (r * r).sum(axis=1)[:, None] - 2.0 * rg + hg2 - n * level * level
        missing = h < 0.5
        if self.floor_dbm is not None and missing.any():
            rows = np.flatnonzero(missing.any(axis=1))
            gm = g if g.shape[0] == 1 else g[rows]
            above = np.maximum(level[rows][:, :, None] + gm - self.floor_dbm, 0.0)
            above *= missing[rows][:, None, :]
            cost[rows] += (above * above).sum(axis=-1)
        return np.maximum(cost, 0.0), level


def fit(
    pans_rad: FloatArray,
    rssi_dbm: FloatArray,
    *,
    beam_rad: float,
    front_to_back_db: float,
    floor_dbm: float | None,
    coarse_rad: float = math.radians(10.0),
    fine_rad: float = math.radians(1.0),
    noise_floor_db: float = 0.5,
    confidence_scale_rad: float = math.radians(10.0),
) -> PatternFit:
    """Fit every row of `rssi_dbm` (N, K; NaN where not heard) against `pans_rad` (K,)."""
    heard = np.isfinite(rssi_dbm)
    n_heard = heard.sum(axis=1)
    problem = _Problem(
        pans=pans_rad,
        readings=np.where(heard, rssi_dbm, 0.0),
        heard=heard.astype(np.float64),
        count=np.maximum(n_heard, 1).astype(np.float64),
        beam_rad=beam_rad,
        front_to_back_db=front_to_back_db,
        floor_dbm=floor_dbm,
    )
    rows = np.arange(len(rssi_dbm))
    coarse = np.linspace(-math.pi, math.pi, max(round(math.tau / coarse_rad), 8), endpoint=False)
    coarse_cost, _ = problem.cost(coarse[None, :])
    best = coarse[np.argmin(coarse_cost, axis=1)]
    steps = max(round(coarse_rad / fine_rad), 1)
    offsets = np.arange(-steps, steps + 1) * fine_rad
    fine = best[:, None] + offsets[None, :]
    fine_cost, _ = problem.cost(fine)
    j = np.clip(np.argmin(fine_cost, axis=1), 1, len(offsets) - 2)
    c0, c1, c2 = fine_cost[rows, j - 1], fine_cost[rows, j], fine_cost[rows, j + 1]
    second = c0 - 2.0 * c1 + c2
    curved = second > 0
    shift = np.where(curved, 0.5 * fine_rad * (c0 - c2) / np.where(curved, second, 1.0), 0.0)
    bearing = fine[rows, j] + np.clip(shift, -fine_rad, fine_rad)
    cost, level = problem.cost(bearing[:, None])
    dof = np.maximum(n_heard - 2, 1)
    sigma2 = np.maximum(cost[:, 0] / dof, noise_floor_db**2)
    curvature = second / (fine_rad * fine_rad)
    sigma_b2 = np.where(curved, 2.0 * sigma2 / np.where(curved, curvature, 1.0), np.inf)
    confidence = np.where(curved, 1.0 / (1.0 + sigma_b2 / confidence_scale_rad**2), 0.0)
    return PatternFit(bearing, level[:, 0], confidence, n_heard > 0)
