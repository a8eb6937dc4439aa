"""Recording sweeps to MCAP, and reading them back (for `--record` and `replay:FILE.mcap`).

Why this exists: a field run's raw sweeps are the one input the DOA, the filters and the
hysteresis cannot be re-tuned without; recorded, they can be replayed through the companion
(`replay:FILE.mcap`) or a benchmark. Each sweep is one JSON message (`companion.sweep`'s
recorded form, with a JSON schema) on the topic `/companion/{rover id}/sweep`, log time in
integer nanoseconds of the companion's clock. The writer has one owner (the process that
hosts the companions): it starts and registers the schema at open, a channel per rover at its
first sweep, and finishes in `finally`; it writes to any binary stream, so tests use BytesIO.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import IO, Any

from mcap.reader import make_reader
from mcap.writer import Writer

from companion.sweep import Sweep, SweepFormatError, from_json_dict, to_json_dict

SCHEMA_NAME = "gcsrv.companion.Sweep"
SWEEP_SCHEMA: dict[str, Any] = {
    "title": SCHEMA_NAME,
    "description": "One sweep of the rover's directional antenna: RSSI per neighbour at each "
    "pan angle (rad, relative to the rover's forward axis, clockwise), the rover's yaw at its "
    "start and end (rad, clockwise from north, null when unknown), ranges where sensed.",
    "type": "object",
    "required": ["rover_id", "t_start_s", "t_end_s", "steps"],
    "properties": {
        "rover_id": {"type": "integer", "minimum": 1, "maximum": 250},
        "t_start_s": {"type": "number"},
        "t_end_s": {"type": "number"},
        "yaw_start_rad": {"type": ["number", "null"]},
        "yaw_end_rad": {"type": ["number", "null"]},
        "steps": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["t_s", "pan_rad", "rssi_dbm"],
                "properties": {
                    "t_s": {"type": "number"},
                    "pan_rad": {"type": "number"},
                    "rssi_dbm": {"type": "object", "additionalProperties": {"type": "number"}},
                },
            },
        },
        "ranges_m": {"type": "object", "additionalProperties": {"type": "number"}},
    },
}


def topic(rover_id: int) -> str:
    return f"/companion/{rover_id}/sweep"


class SweepRecorder:
    """start() -> add(sweep, log_time_ns)... -> finish(); see the module docstring."""

    def __init__(self, stream: IO[bytes]) -> None:
        self._writer = Writer(stream)
        self._schema_id: int | None = None
        self._channels: dict[int, int] = {}
        self._sequence = 0
        self.finished = False

    def start(self) -> None:
        self._writer.start(profile="", library="gcs-rv rv-companion")
        self._schema_id = self._writer.register_schema(
            SCHEMA_NAME, "jsonschema", json.dumps(SWEEP_SCHEMA).encode()
        )

    def add(self, sweep: Sweep, log_time_ns: int) -> None:
        if self._schema_id is None or self.finished:
            raise RuntimeError("the recorder is not started, or already finished")
        channel = self._channels.get(sweep.rover_id)
        if channel is None:
            channel = self._channels[sweep.rover_id] = self._writer.register_channel(
                topic(sweep.rover_id), "json", self._schema_id
            )
        self._sequence += 1
        data = json.dumps(to_json_dict(sweep), separators=(",", ":")).encode()
        self._writer.add_message(channel, log_time_ns, data, log_time_ns, self._sequence)

    def finish(self) -> None:
        if not self.finished:
            self.finished = True
            self._writer.finish()  # type: ignore[no-untyped-call]


def read_sweeps(stream: IO[bytes], rover_id: int) -> Iterator[tuple[int, Sweep]]:
    """(log_time_ns, sweep) of one rover, in log-time order; malformed messages raise
    SweepFormatError."""
    reader = make_reader(stream)
    for _schema, _channel, message in reader.iter_messages(topics=[topic(rover_id)]):
        try:
            data = json.loads(message.data)
        except ValueError as exc:
            raise SweepFormatError(f"not JSON at log time {message.log_time}: {exc}") from None
        if not isinstance(data, dict):
            raise SweepFormatError(f"not a sweep at log time {message.log_time}")
        yield message.log_time, from_json_dict(data)
