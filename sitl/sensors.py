"""The rover's sensors: the rotating directional antenna and the sonar ring.

Antenna: a pan servo steps the antenna over 180 deg (or 360 deg) in `step_rad` steps relative
to the rover's forward axis; one sweep takes `sweep_s`. At each step the Wi-Fi adapter reads the
RSSI of every neighbour access point it can hear (above `floor_dbm`). A 180 deg sweep goes back
and forth (-90 .. +90, then +90 .. -90), as a servo does; a 360 deg one goes round.

Bearing sensor (the paper's Sec. 7 simulation: "both range and bearing sensors are
available"): instead of a sweep, one reading every `sweep_s` of each neighbour's bearing (with
`bearing_noise_deg` of Gaussian noise) and its RSSI on an omnidirectional antenna; the companion
then takes the bearing as it is instead of estimating it from the RSSI over the pan angles.

Sonar: the paper's ring of 8 ultrasound sensors over the front 180 deg at 10 Hz, processed into
one distance every 10 deg (the paper's d_k, eq. 8); each is the nearest obstacle or other rover
along that bearing, with Gaussian noise, capped at `max_m`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, slots=True)
class ScanConfig:
    sweep_deg: int = 180
    step_deg: int = 10
    sweep_s: float = 1.0
    floor_dbm: float = -95.0
    bearing_sensor: bool = False  # one bearing reading per neighbour every sweep_s, no pans
    bearing_noise_deg: float = 2.0

    def __post_init__(self) -> None:
        if self.sweep_deg not in (180, 360) or self.step_deg <= 0 or self.sweep_s <= 0:
            raise ValueError("scan: sweep_deg must be 180 or 360, step_deg and sweep_s positive")
        if not self.bearing_noise_deg >= 0:
            raise ValueError("scan: bearing_noise_deg must be 0 or more")

    @property
    def pans_rad(self) -> tuple[float, ...]:
        """The pan angles of one sweep, in the order the servo visits them."""
        if self.sweep_deg == 180:
            return tuple(math.radians(a) for a in range(-90, 91, self.step_deg))
        return tuple(math.radians(a) for a in range(-180, 180, self.step_deg))

    @property
    def step_s(self) -> float:
        """The time between two readings: a pan step, or a bearing sensor's period."""
        return self.sweep_s if self.bearing_sensor else self.sweep_s / len(self.pans_rad)


@dataclass(frozen=True, slots=True)
class ScanStep:
    t_s: float
    pan_rad: float  # relative to the rover's forward axis, clockwise positive
    rssi_dbm: dict[int, float]  # neighbour system id -> RSSI through the antenna


@dataclass(frozen=True, slots=True)
class Sweep:
    """One whole sweep of the antenna, as the companion's `sim` scan source receives it."""

    rover_id: int
    t_start_s: float
    t_end_s: float
    yaw_start_rad: float
    yaw_end_rad: float
    steps: tuple[ScanStep, ...]
    ranges_m: dict[int, float] = field(default_factory=dict)  # with range sensors only
    bearings_rad: dict[int, float] = field(default_factory=dict)  # with a bearing sensor only


def pan_order(cfg: ScanConfig, sweep_index: int) -> tuple[float, ...]:
    pans = cfg.pans_rad
    return pans if cfg.sweep_deg == 360 or sweep_index % 2 == 0 else pans[::-1]


@dataclass(frozen=True, slots=True)
class SonarConfig:
    rate_hz: float = 10.0
    max_m: float = 6.0
    noise_m: float = 0.02
    sector_deg: int = 10

    @property
    def bearings_rad(self) -> tuple[float, ...]:
        return tuple(math.radians(a) for a in range(-90, 91, self.sector_deg))


def noisy_ranges(true_m: list[float], cfg: SonarConfig, rng: np.random.Generator) -> list[float]:
    noise = rng.normal(0.0, cfg.noise_m, len(true_m)) if cfg.noise_m > 0 else np.zeros(len(true_m))
    return [min(max(d + float(n), 0.0), cfg.max_m) for d, n in zip(true_m, noise, strict=True)]
