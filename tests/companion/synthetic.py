"""Synthetic sweeps from the simulator's antenna model, for the DOA and tracker tests.

The readings are what sitl's engine computes for one neighbour: the boresight level plus
`sitl.radio.Antenna`'s gain toward it at each pan angle of `sitl.sensors.ScanConfig`, plus
optional Gaussian noise, dropped below the adapter's floor.
"""

from __future__ import annotations

import math

import numpy as np

from companion.sweep import Sweep, SweepStep
from sitl.radio import Antenna
from sitl.sensors import ScanConfig, pan_order


def sweep_of(
    bearings_deg: dict[int, float],
    *,
    sweep_deg: int = 180,
    level_dbm: float = -60.0,
    noise_db: float = 0.0,
    floor_dbm: float = -95.0,
    turn_deg: float = 0.0,
    rng: np.random.Generator | None = None,
    sweep_index: int = 0,
    antenna: Antenna | None = None,
) -> Sweep:
    """A sweep hearing each neighbour at its bearing (relative to the body at the end of the
    sweep); with `turn_deg` the rover turns steadily by that much during the sweep."""
    ant = antenna or Antenna()
    scan = ScanConfig(sweep_deg=sweep_deg)
    pans = pan_order(scan, sweep_index)
    gen = rng or np.random.default_rng(0)
    yaw_end = 0.3
    turn = math.radians(turn_deg)
    steps = []
    for k, pan in enumerate(pans):
        frac = k / (len(pans) - 1)
        yaw_k = yaw_end - turn + turn * frac  # the body's yaw at this step
        readings = {}
        for neighbour, bearing_deg in bearings_deg.items():
            world = yaw_end + math.radians(bearing_deg)  # the neighbour's fixed direction
            off = pan - (world - yaw_k)  # antenna direction minus the neighbour's, body frame
            rssi = level_dbm + ant.gain_db(off)
            if noise_db > 0:
                rssi += float(gen.normal(0.0, noise_db))
            if rssi >= floor_dbm:
                readings[neighbour] = rssi
        steps.append(SweepStep(k * scan.step_s, pan, readings))
    return Sweep(1, 0.0, (len(pans) - 1) * scan.step_s, tuple(steps), yaw_end - turn, yaw_end)
