"""Where the simulator's sockets are, and the sensor feed's wire format.

Every rover has, as on a real one:
- its autopilot's MAVLink link to the ground station (`--gcs`, default udpout:127.0.0.1:14550,
  one socket per rover, so a ground station sees separate system ids);
- its autopilot's MAVLink link to its companion: the simulator listens on
  `autopilot_port(id)`, the companion connects there (udpout), as to a telemetry port;
- the companion's sensors (the antenna's sweeps, in place of `iw` and the pan servo): the
  simulator sends one JSON datagram per sweep to `feed_port(id)`, where the companion listens;
- the companion's radio to the other companions (Algorithm 2): companions send MAVLink to
  `air_port()`; the simulator delivers each frame to `air_out_port(id)` of every companion
  whose radio link with the sender is up ("the air").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import orjson

from sitl.sensors import ScanStep, Sweep

DEFAULT_BASE_PORT = 15000


@dataclass(frozen=True, slots=True)
class SimPorts:
    base: int = DEFAULT_BASE_PORT
    host: str = "127.0.0.1"

    def autopilot_port(self, system_id: int) -> int:
        return self.base + system_id

    def feed_port(self, system_id: int) -> int:
        return self.base + 300 + system_id

    def air_port(self) -> int:
        return self.base + 299

    def air_out_port(self, system_id: int) -> int:
        return self.base + 600 + system_id


def sweep_to_json(sweep: Sweep) -> bytes:
    """One feed datagram: the sweep as JSON, neighbour ids as the keys' strings.

    Encoded by orjson as the values are (float64, shortest round-trip text), not rounded:
    `json.dumps` with a `round` per value cost rv-sitl a quarter of its CPU at 60 rovers (600
    sweeps of 59 neighbours a second); orjson writes the same schema 9-15x faster
    (bench/bench_sensor_feed.py). A non-finite value is written as null, which
    `sweep_from_json` rejects.
    """
    return orjson.dumps(
        {
            "type": "sweep",
            "rover": sweep.rover_id,
            "t_start_s": sweep.t_start_s,
            "t_end_s": sweep.t_end_s,
            "yaw_start_rad": sweep.yaw_start_rad,
            "yaw_end_rad": sweep.yaw_end_rad,
            "steps": [[s.t_s, s.pan_rad, s.rssi_dbm] for s in sweep.steps],
            "ranges_m": sweep.ranges_m,
            **({"bearings_rad": sweep.bearings_rad} if sweep.bearings_rad else {}),
        },
        option=orjson.OPT_NON_STR_KEYS,
    )


class FeedError(ValueError):
    """A sensor-feed datagram that is not a sweep."""


def sweep_from_json(data: bytes) -> Sweep:
    """Parse one feed datagram; raises FeedError on anything malformed."""
    try:
        d: Any = orjson.loads(data)
        if not isinstance(d, dict) or d.get("type") != "sweep":
            raise FeedError("not a sweep")
        steps = tuple(
            ScanStep(float(t), float(pan), _id_map(readings)) for t, pan, readings in d["steps"]
        )
        sweep = Sweep(
            rover_id=int(d["rover"]),
            t_start_s=float(d["t_start_s"]),
            t_end_s=float(d["t_end_s"]),
            yaw_start_rad=float(d["yaw_start_rad"]),
            yaw_end_rad=float(d["yaw_end_rad"]),
            steps=steps,
            ranges_m=_id_map(d.get("ranges_m", {})),
            bearings_rad=_id_map(d.get("bearings_rad", {})),
        )
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise FeedError(f"malformed sweep: {exc}") from None
    values = [sweep.t_start_s, sweep.t_end_s, sweep.yaw_start_rad, sweep.yaw_end_rad]
    values += [s.pan_rad for s in steps] + [v for s in steps for v in s.rssi_dbm.values()]
    values += sweep.bearings_rad.values()
    if not steps or not all(map(math.isfinite, values)):
        raise FeedError("malformed sweep: non-finite values or no steps")
    return sweep


def _id_map(d: dict[str, Any]) -> dict[int, float]:
    """{"7": -61.5} -> {7: -61.5}; raises ValueError or TypeError on a key or value that is
    not a number (int() and float() over the whole map at C speed)."""
    return dict(zip(map(int, d), map(float, d.values()), strict=True))
