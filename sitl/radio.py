"""Radio: log-distance path loss, shadowing, line-of-sight loss and the directional antenna.

RSSI(d) = P(1 m) - 10 n log10(d) + X - L_los + G(phi), where X is shadowing (a static offset
per link, drawn once from the seeded generator, plus fast noise per sample, both in dB),
L_los the loss through a large obstacle, and G the receiving antenna's gain toward the
transmitter, phi off its boresight (0 dB on boresight). A scenario calibrates P(1 m) and n from
two points, as the paper does: RSSI at epsilon is the encounter threshold and RSSI at R_m the
sensing threshold (field defaults: -22 dBm at 2 m, -80 dBm at 40 m).

The antenna is a directional pattern (the paper's Yagi: 60 deg half-power beam) of the common
parabolic form G(phi) = -12 (phi / theta_3dB)^2 dB, floored at minus the front-to-back ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from gcs_rv.core.model import wrap_rad


@dataclass(frozen=True, slots=True)
class PathLoss:
    ref_dbm: float  # RSSI at 1 m on boresight, no shadowing
    exponent: float

    @classmethod
    def calibrated(cls, near_m: float, near_dbm: float, far_m: float, far_dbm: float) -> PathLoss:
        if not 0 < near_m < far_m or near_dbm <= far_dbm:
            raise ValueError("calibration needs near_m < far_m and near_dbm > far_dbm")
        exponent = (near_dbm - far_dbm) / (10.0 * math.log10(far_m / near_m))
        return cls(ref_dbm=near_dbm + 10.0 * exponent * math.log10(near_m), exponent=exponent)

    def rssi_dbm(self, distance_m: float) -> float:
        return self.ref_dbm - 10.0 * self.exponent * math.log10(max(distance_m, 0.01))

    def rssi_many_dbm(self, distance_m: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """`rssi_dbm` over an array of distances."""
        out: npt.NDArray[np.float64] = self.ref_dbm - 10.0 * self.exponent * np.log10(
            np.maximum(distance_m, 0.01)
        )
        return out

    def distance_m(self, rssi_dbm: float) -> float:
        """The distance at which the mean RSSI is `rssi_dbm` (the inverse of rssi_dbm)."""
        return float(10.0 ** ((self.ref_dbm - rssi_dbm) / (10.0 * self.exponent)))


@dataclass(frozen=True, slots=True)
class Antenna:
    half_power_beam_rad: float = math.radians(60.0)
    front_to_back_db: float = 20.0

    def gain_db(self, off_boresight_rad: float) -> float:
        phi = wrap_rad(off_boresight_rad)
        return max(-12.0 * (phi / self.half_power_beam_rad) ** 2, -self.front_to_back_db)


@dataclass(frozen=True, slots=True)
class RadioConfig:
    path_loss: PathLoss
    shadowing_db: float = 0.0  # sigma of the static per-link offset
    noise_db: float = 0.0  # sigma of the per-sample fading
    los_loss_db: float = 30.0
    antenna: Antenna = field(default_factory=Antenna)


@dataclass(slots=True)
class Radio:
    """RSSI between rovers; the shadowing of each link is drawn once and kept (symmetric)."""

    config: RadioConfig
    rng: np.random.Generator
    _shadow: dict[tuple[int, int], float] = field(default_factory=dict)

    def shadow_db(self, a: int, b: int) -> float:
        key = (min(a, b), max(a, b))
        if key not in self._shadow:
            sigma = self.config.shadowing_db
            self._shadow[key] = float(self.rng.normal(0.0, sigma)) if sigma > 0 else 0.0
        return self._shadow[key]

    def mean_rssi_many_dbm(
        self,
        pairs: list[tuple[int, int]],
        distance_m: npt.NDArray[np.float64],
        los: npt.NDArray[np.bool_],
    ) -> npt.NDArray[np.float64]:
        """Boresight RSSI without fast noise, per link: what decides whether it is up. A
        link's shadowing is drawn the first time it is asked for, in the order given."""
        cfg = self.config
        rssi = cfg.path_loss.rssi_many_dbm(distance_m)
        if cfg.shadowing_db > 0:
            rssi = rssi + np.array([self.shadow_db(a, b) for a, b in pairs])
        out: npt.NDArray[np.float64] = rssi - np.where(los, 0.0, cfg.los_loss_db)
        return out

    def sample_dbm(self, mean_dbm: float, off_boresight_rad: float = 0.0) -> float:
        """One measurement through the directional antenna, with fast noise."""
        cfg = self.config
        noise = float(self.rng.normal(0.0, cfg.noise_db)) if cfg.noise_db > 0 else 0.0
        return mean_dbm + cfg.antenna.gain_db(off_boresight_rad) + noise

    def sample_many_dbm(
        self, mean_dbm: npt.NDArray[np.float64], off_boresight_rad: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """`sample_dbm` over arrays, drawing the same noise in the same order."""
        cfg = self.config
        k = len(mean_dbm)
        noise = self.rng.normal(0.0, cfg.noise_db, k) if cfg.noise_db > 0 else np.zeros(k)
        ant = cfg.antenna
        phi = np.remainder(off_boresight_rad + math.pi, math.tau) - math.pi
        gain = np.maximum(-12.0 * (phi / ant.half_power_beam_rad) ** 2, -ant.front_to_back_db)
        out: npt.NDArray[np.float64] = mean_dbm + gain + noise
        return out
