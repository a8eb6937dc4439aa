"""Direction of arrival of each neighbour's signal from one antenna sweep (pure, numpy).

Why this exists: the bearing the whole rendezvous steers by is estimated here, from the RSSI
the rotating directional antenna heard at each pan angle. Three estimators, one interface
(`estimate`), each with a confidence in [0, 1] that becomes the neighbour's quality:

- `centroid`, the paper's weighted centroid (Sec. 5.2.1): w_k = 10^(RSSI_k / gamma1) (eq. 6)
  and alpha = sum(w_k theta_k) / sum(w_k) (eq. 7), exactly as written for a 180 deg sweep
  (a linear mean of the pan angles). For a 360 deg sweep a linear mean of angles is biased
  near the wrap (a target at 180 deg averages to 0), so there it is the circular weighted
  mean atan2(sum w sin theta, sum w cos theta). The weights are computed relative to the
  strongest reading (10^((RSSI_k - max) / gamma1)): the same ratio, so the same alpha, without
  underflow. Confidence: the weights' mean resultant length.
- `peak`: the strongest reading refined by a parabola through it and its two neighbours (in
  dB); no interpolation at the edge of a 180 deg sweep. Confidence: the peak's contrast over
  the median reading.
- `pattern` (ours, pattern.py): matches the known antenna pattern
  G(phi) = max(-12 (phi/theta3)^2, -FB) against the readings, least squares over the bearing
  and the level; steps where the neighbour was not heard count as below `floor_dbm` (a
  censored reading). It is unbiased at the edges of a 180 deg sweep, where a centroid is
  pulled inward, and its level estimates the boresight RSSI without the upward bias of taking
  the loudest of several noisy readings. Confidence: from the bearing's standard error.

Pans are first expressed in the rover's body frame at the end of the sweep (sweep.py), which
corrects for the rover's own turn during the sweep; every bearing returned is relative to
that body, clockwise positive, in (-pi, pi].
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from companion.pattern import fit as pattern_fit
from companion.pattern import gain_db
from companion.sweep import Sweep, body_pans_rad

FloatArray = npt.NDArray[np.float64]


class Estimator(enum.StrEnum):
    CENTROID = "centroid"  # the paper, eqs. (6)-(7)
    PEAK = "peak"
    PATTERN = "pattern"


@dataclass(frozen=True, slots=True)
class AntennaModel:
    """The receiving antenna's horizontal pattern: 0 dB on boresight."""

    half_power_beam_rad: float = math.radians(60.0)
    front_to_back_db: float = 20.0

    def gain_db(self, off_boresight_rad: FloatArray) -> FloatArray:
        return gain_db(off_boresight_rad, self.half_power_beam_rad, self.front_to_back_db)


@dataclass(frozen=True, slots=True)
class DoaConfig:
    estimator: Estimator = Estimator.PATTERN
    gamma1_db: float = 2.0  # eq. (6)
    antenna: AntennaModel = field(default_factory=AntennaModel)
    floor_dbm: float | None = -95.0  # a step without a reading was below this (None: unknown)
    min_peak_dbm: float = -86.0  # loudest reading below this: no bearing estimated
    confidence_scale_rad: float = math.radians(10.0)  # a bearing error this big -> 0.5
    noise_floor_db: float = 0.5  # the least noise assumed in a reading (for the confidence)


@dataclass(frozen=True, slots=True)
class DoaEstimate:
    bearing_rad: float  # relative to the body at the end of the sweep, clockwise positive
    rssi_dbm: float  # the neighbour's level on boresight, as this estimator sees it
    confidence: float  # 0..1


def wrap_rad(angle_rad: float) -> float:
    wrapped = math.remainder(angle_rad, math.tau)
    return math.pi if wrapped <= -math.pi else wrapped


def _heard(rssi_dbm: FloatArray) -> npt.NDArray[np.bool_]:
    mask: npt.NDArray[np.bool_] = np.isfinite(rssi_dbm)
    return mask


def centroid(
    pans_rad: FloatArray, rssi_dbm: FloatArray, gamma1_db: float, full_circle: bool
) -> DoaEstimate | None:
    """Eqs. (6)-(7); a circular mean for a full-circle sweep. None if nothing was heard."""
    heard = _heard(rssi_dbm)
    if not heard.any():
        return None
    theta, rssi = pans_rad[heard], rssi_dbm[heard]
    peak = float(rssi.max())
    w = 10.0 ** ((rssi - peak) / gamma1_db)
    total = float(w.sum())
    c, s = float((w * np.cos(theta)).sum()), float((w * np.sin(theta)).sum())
    bearing = math.atan2(s, c) if full_circle else float((w * theta).sum()) / total
    resultant = math.hypot(c, s) / total
    return DoaEstimate(wrap_rad(bearing), peak, min(max(resultant, 0.0), 1.0))


def _parabola_vertex(
    x: tuple[float, float, float], y: tuple[float, float, float]
) -> tuple[float, float] | None:
    """Vertex (x, y) of the parabola through three points; None if they are collinear."""
    (x0, x1, x2), (y0, y1, y2) = x, y
    denom = (x0 - x1) * (x0 - x2) * (x1 - x2)
    if denom == 0:
        return None
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom
    if a == 0:
        return None
    xv = -b / (2 * a)
    c = y0 - a * x0 * x0 - b * x0
    return xv, a * xv * xv + b * xv + c


def peak(pans_rad: FloatArray, rssi_dbm: FloatArray, full_circle: bool) -> DoaEstimate | None:
    """The loudest step, refined by a parabola through it and its neighbours (in dB)."""
    order = np.argsort(pans_rad)
    pans, rssi = pans_rad[order], rssi_dbm[order]
    heard = _heard(rssi)
    if not heard.any():
        return None
    i = int(np.nanargmax(rssi))
    n = len(pans)
    bearing, level = float(pans[i]), float(rssi[i])
    if full_circle or 0 < i < n - 1:
        j, k = (i - 1) % n, (i + 1) % n
        if heard[j] and heard[k] and n >= 3:
            xj = float(pans[j]) - (math.tau if j > i else 0.0)
            xk = float(pans[k]) + (math.tau if k < i else 0.0)
            vertex = _parabola_vertex((xj, bearing, xk), (float(rssi[j]), level, float(rssi[k])))
            if vertex is not None and xj <= vertex[0] <= xk:
                bearing, level = vertex
    contrast_db = level - float(np.median(rssi[heard]))
    return DoaEstimate(wrap_rad(bearing), level, min(max(contrast_db / 10.0, 0.0), 1.0))


def pattern(pans_rad: FloatArray, rssi_dbm: FloatArray, cfg: DoaConfig) -> DoaEstimate | None:
    """Match the antenna pattern (see pattern.py); None if nothing was heard."""
    return _pattern_rows(pans_rad, rssi_dbm[None, :], cfg)[0]


def _pattern_rows(
    pans_rad: FloatArray, rssi_dbm: FloatArray, cfg: DoaConfig
) -> list[DoaEstimate | None]:
    result = pattern_fit(
        pans_rad,
        rssi_dbm,
        beam_rad=cfg.antenna.half_power_beam_rad,
        front_to_back_db=cfg.antenna.front_to_back_db,
        floor_dbm=cfg.floor_dbm,
        noise_floor_db=cfg.noise_floor_db,
        confidence_scale_rad=cfg.confidence_scale_rad,
    )
    return [
        DoaEstimate(wrap_rad(float(b)), float(lv), float(c)) if ok else None
        for b, lv, c, ok in zip(
            result.bearing_rad, result.level_dbm, result.confidence, result.fitted, strict=True
        )
    ]


def sweep_matrix(sweep: Sweep) -> tuple[FloatArray, list[int], FloatArray]:
    """Body-frame pans (K,), the neighbours heard (N, by id) and their RSSI at every step
    (N, K; NaN where not heard)."""
    pans = np.asarray(body_pans_rad(sweep), dtype=np.float64)
    columns: dict[int, list[float]] = {}
    count = len(sweep.steps)
    for k, step in enumerate(sweep.steps):
        for neighbour, rssi in step.rssi_dbm.items():
            column = columns.get(neighbour)
            if column is None:
                column = columns[neighbour] = [math.nan] * count
            column[k] = rssi
    ids = sorted(columns)
    matrix = np.array([columns[n] for n in ids], dtype=np.float64).reshape(len(ids), count)
    return pans, ids, matrix


def estimate(
    sweep: Sweep, cfg: DoaConfig, estimator: Estimator | None = None
) -> Mapping[int, DoaEstimate]:
    """The DOA of every neighbour heard in the sweep, by the configured estimator.

    A neighbour whose loudest reading is below `cfg.min_peak_dbm` gets its loudest step and
    level with confidence 0, without running an estimator: it cannot be a neighbour, but its
    level still tells the tracker that it is weak.
    """
    if sweep.bearings_rad:
        return from_bearing_sensor(sweep, cfg)
    kind = cfg.estimator if estimator is None else estimator
    pans, ids, readings = sweep_matrix(sweep)
    if not ids:
        return {}
    loudest, at = np.nanmax(readings, axis=1), np.nanargmax(readings, axis=1)
    weak = loudest < cfg.min_peak_dbm
    out = {
        ids[i]: DoaEstimate(wrap_rad(float(pans[at[i]])), float(loudest[i]), 0.0)
        for i in np.flatnonzero(weak)
    }
    strong = np.flatnonzero(~weak)
    if kind is Estimator.PATTERN:
        rows = _pattern_rows(pans, readings[strong], cfg) if len(strong) else []
        out.update({ids[i]: e for i, e in zip(strong, rows, strict=True) if e is not None})
        return out
    full = sweep.full_circle
    for i in strong:
        est = (
            centroid(pans, readings[i], cfg.gamma1_db, full)
            if kind is Estimator.CENTROID
            else peak(pans, readings[i], full)
        )
        if est is not None:
            out[ids[i]] = est
    return out


def from_bearing_sensor(sweep: Sweep, cfg: DoaConfig) -> Mapping[int, DoaEstimate]:
    """A bearing sensor's readings (the paper's Sec. 7) need no estimator: each neighbour's
    bearing as measured, its loudest RSSI of the sweep, full confidence unless it is below
    `cfg.min_peak_dbm` (then 0, as for a weak neighbour of a sweep)."""
    loudest: dict[int, float] = {}
    for step in sweep.steps:
        for n, v in step.rssi_dbm.items():
            loudest[n] = max(v, loudest.get(n, -math.inf))
    return {
        n: DoaEstimate(wrap_rad(b), loudest[n], 1.0 if loudest[n] >= cfg.min_peak_dbm else 0.0)
        for n, b in sweep.bearings_rad.items()
        if n in loudest
    }
