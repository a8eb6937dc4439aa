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

import json
import math
from dataclasses import dataclass
from typing import Any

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
    return json.dumps(
        {
            "type": "sweep",
            "rover": sweep.rover_id,
            "t_start_s": round(sweep.t_start_s, 6),
            "t_end_s": round(sweep.t_end_s, 6),
            "yaw_start_rad": round(sweep.yaw_start_rad, 6),
            "yaw_end_rad": round(sweep.yaw_end_rad, 6),
            "steps": [
                [
                    round(s.t_s, 6),
                    round(s.pan_rad, 6),
                    {str(k): round(v, 2) for k, v in s.rssi_dbm.items()},
                ]
                for s in sweep.steps
            ],
            "ranges_m": {str(k): round(v, 3) for k, v in sweep.ranges_m.items()},
            **(
                {"bearings_rad": {str(k): round(v, 5) for k, v in sweep.bearings_rad.items()}}
                if sweep.bearings_rad
                else {}
            ),
        },
        separators=(",", ":"),
    ).encode()


class FeedError(ValueError):
    """A sensor-feed datagram that is not a sweep."""


def sweep_from_json(data: bytes) -> Sweep:
    """Parse one feed datagram; raises FeedError on anything malformed."""
    try:
        d: Any = json.loads(data)
        if not isinstance(d, dict) or d.get("type") != "sweep":
            raise FeedError("not a sweep")
        steps = tuple(
            ScanStep(float(t), float(pan), {int(k): float(v) for k, v in readings.items()})
            for t, pan, readings in d["steps"]
        )
        sweep = Sweep(
            rover_id=int(d["rover"]),
            t_start_s=float(d["t_start_s"]),
            t_end_s=float(d["t_end_s"]),
            yaw_start_rad=float(d["yaw_start_rad"]),
            yaw_end_rad=float(d["yaw_end_rad"]),
            steps=steps,
            ranges_m={int(k): float(v) for k, v in d.get("ranges_m", {}).items()},
            bearings_rad={int(k): float(v) for k, v in d.get("bearings_rad", {}).items()},
        )
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise FeedError(f"malformed sweep: {exc}") from None
    values = [sweep.t_start_s, sweep.t_end_s, sweep.yaw_start_rad, sweep.yaw_end_rad]
    values += [s.pan_rad for s in steps] + [v for s in steps for v in s.rssi_dbm.values()]
    values += list(sweep.bearings_rad.values())
    if not all(math.isfinite(v) for v in values) or not steps:
        raise FeedError("malformed sweep: non-finite values or no steps")
    return sweep
