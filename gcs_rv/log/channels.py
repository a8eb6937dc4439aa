"""The writer thread's table of MCAP schemas and channels, registered once each.

Why this exists: a channel must be registered (with its schema) before its first message,
exactly once per file. The station's own topics are registered when the recorder starts;
each MAVLink type gets its channel (and a schema derived from its generated class) the first
time a message of that type is recorded, so a file lists only the types the run saw.
"""

from __future__ import annotations

import json
from typing import Any

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import Writer

from gcs_rv.log import schemas, topics

# The station's own JSON topics and their schema names: registered at start.
STATION_TOPICS = {
    topics.CORE_INPUT: "gcsrv.CoreInput",
    topics.CORE_DECISION: "gcsrv.Decision",
    topics.TOPOLOGY: "gcsrv.Topology",
    topics.TREE: "gcsrv.Tree",
    topics.STATES: "gcsrv.HierarchyStates",
    topics.COMMANDS: "gcsrv.Commands",
    topics.EVENTS: "foxglove.Log",
    topics.EVENT: "gcsrv.StationEvent",
    topics.TRUTH_FRAME: "gcsrv.TruthFrame",
    topics.TRUTH_POSES: "foxglove.PosesInFrame",
    topics.TRUTH_SCENE: "foxglove.SceneUpdate",
}


def schema_bytes(schema: dict[str, Any]) -> bytes:
    return json.dumps(schema, separators=(",", ":"), sort_keys=True).encode()


class Channels:
    def __init__(self, writer: Writer) -> None:
        self._writer = writer
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        for topic, schema in STATION_TOPICS.items():
            self.json(topic, schema)
        for direction in ("in", "out"):
            self.raw(direction)

    def _schema(self, name: str, schema: dict[str, Any]) -> int:
        sid = self._schemas.get(name)
        if sid is None:
            sid = self._writer.register_schema(
                name, SchemaEncoding.JSONSchema, schema_bytes(schema)
            )
            self._schemas[name] = sid
        return sid

    def json(self, topic: str, schema_name: str) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            sid = self._schema(schema_name, schemas.NAMED[schema_name])
            cid = self._writer.register_channel(topic, MessageEncoding.JSON, sid)
            self._channels[topic] = cid
        return cid

    def mavlink(self, direction: str, msg_type: str, msg_class: type) -> int:
        topic = topics.mavlink_topic(direction, msg_type)
        cid = self._channels.get(topic)
        if cid is None:
            sid = self._schema(f"mavlink.{msg_type}", schemas.mavlink_schema(msg_type, msg_class))
            meta = {"direction": direction, "mavlink_type": msg_type}
            cid = self._writer.register_channel(topic, MessageEncoding.JSON, sid, meta)
            self._channels[topic] = cid
        return cid

    def raw(self, direction: str) -> int:
        topic = topics.raw_topic(direction)
        cid = self._channels.get(topic)
        if cid is None:
            meta = {"direction": direction, "content": "MAVLink 2 frames, as sent or received"}
            cid = self._writer.register_channel(topic, topics.RAW_ENCODING, 0, meta)
            self._channels[topic] = cid
        return cid
