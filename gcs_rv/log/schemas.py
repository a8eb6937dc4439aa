"""JSON schemas of every JSON channel of a run log (pure: data in, dicts out).

Why this exists: Foxglove reads a JSON channel through its schema, and the tests validate every
recorded message against it. MAVLink schemas are derived from the dialect's generated message
classes (field names, C types, array lengths, units), one per message type; the station's own
topics have hand-written schemas here; events and ground truth use Foxglove's well-known
`foxglove.Log`, `foxglove.PosesInFrame` and `foxglove.SceneUpdate` (the fields we fill).
"""

from __future__ import annotations

from functools import cache
from typing import Any

from gcs_rv.core.model import RoverState

Schema = dict[str, Any]

_INT_RANGES = {
    "int8_t": (-(2**7), 2**7 - 1),
    "uint8_t": (0, 2**8 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
    "uint64_t": (0, 2**64 - 1),
    "uint8_t_mavlink_version": (0, 2**8 - 1),
}
# NaN and infinities are not JSON: the recorder writes them as null.
NUMBER: Schema = {"type": ["number", "null"]}
INT: Schema = {"type": "integer"}
ROVER: Schema = {"type": "integer", "minimum": 0, "maximum": 255}
ROVER_OR_NULL: Schema = {"type": ["integer", "null"], "minimum": 0, "maximum": 255}
TIME: Schema = {
    "type": "object",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
    "required": ["sec", "nsec"],
}
HEADER: Schema = {
    "type": "object",
    "description": "MAVLink header: who sent the frame",
    "properties": {
        "system_id": ROVER,
        "component_id": ROVER,
        "seq": ROVER,
        "msg_id": {"type": "integer", "minimum": 0},
    },
    "required": ["system_id", "component_id", "seq", "msg_id"],
}


def _field_schema(c_type: str, array_length: int, units: str) -> Schema:
    base = c_type.split("[")[0]
    if base == "char":
        item: Schema = {"type": "string", "maxLength": max(array_length, 1)}
        return item
    if base in ("float", "double"):
        item = dict(NUMBER)
    else:
        lo, hi = _INT_RANGES[base]
        item = {"type": "integer", "minimum": lo, "maximum": hi}
    if units:
        item["description"] = units
    if array_length:
        return {"type": "array", "items": item, "maxItems": array_length}
    return item


def field_plan(msg_class: Any) -> tuple[tuple[str, str, int, str], ...]:
    """(name, base C type, array length, units) of every field, in the message's field order."""
    names: list[str] = list(getattr(msg_class, "fieldnames", []))
    types: list[str] = list(getattr(msg_class, "fieldtypes", []))
    ordered: list[str] = list(getattr(msg_class, "ordered_fieldnames", names))
    lengths: list[int] = list(getattr(msg_class, "array_lengths", [0] * len(ordered)))
    units: dict[str, str] = dict(getattr(msg_class, "fieldunits_by_name", {}))
    by_name = dict(zip(ordered, lengths, strict=False))
    return tuple(
        (name, c_type.split("[")[0], by_name.get(name, 0), units.get(name, ""))
        for name, c_type in zip(names, types, strict=False)
    )


@cache
def _mavlink_schema_cached(msg_type: str, msg_class: Any) -> Schema:
    props: Schema = {"header": HEADER}
    for name, c_type, length, units in field_plan(msg_class):
        props[name] = _field_schema(c_type, length, units)
    return {
        "title": f"mavlink.{msg_type}",
        "description": f"MAVLink {msg_type}, decoded (fields as on the wire, wire units)",
        "type": "object",
        "properties": props,
        "required": ["header"],
    }


def mavlink_schema(msg_type: str, msg_class: Any) -> Schema:
    """The schema of one MAVLink message type, from its generated pymavlink class."""
    return _mavlink_schema_cached(msg_type, msg_class)


def _obj(props: Schema, required: list[str] | None = None, **extra: Any) -> Schema:
    out: Schema = {"type": "object", "properties": props, **extra}
    out["required"] = list(props) if required is None else required
    return out


def _array(item: Schema) -> Schema:
    return {"type": "array", "items": item}


STATE: Schema = {"type": "string", "enum": [s.value for s in RoverState]}
EDGE: Schema = {
    "type": "array",
    "prefixItems": [ROVER, ROVER, NUMBER],
    "minItems": 3,
    "maxItems": 3,
}
TOPOLOGY: Schema = _obj({"nodes": _array(ROVER), "edges": _array(EDGE)})

CORE_INPUT: Schema = _obj(
    {
        "kind": {
            "type": "string",
            "enum": [
                "report",
                "telemetry",
                "advice",
                "forwarded",
                "start",
                "root",
                "goal",
                "pause",
                "step",
            ],
        },
        "t_s": NUMBER,
        "payload": {"type": "object"},
    },
    title="gcsrv.CoreInput",
    description="One input of the rendezvous core, as CoreFeed handed it (replay --rerun)",
)

DECISION: Schema = _obj(
    {
        "t_s": NUMBER,
        "root": ROVER,
        "parent": {"type": "object", "additionalProperties": ROVER},
        "unreachable": _array(ROVER),
        "states": {"type": "object", "additionalProperties": STATE},
        "targets": {"type": "object", "additionalProperties": ROVER_OR_NULL},
        "commands": {
            "type": "object",
            "additionalProperties": {
                "type": "array",
                "prefixItems": [NUMBER, NUMBER, {"type": "boolean"}],
                "minItems": 3,
                "maxItems": 3,
            },
        },
        "gathered": {"type": "boolean"},
        "rebuilt": {"type": "boolean"},
        "topology": {"oneOf": [{"type": "null"}, TOPOLOGY]},
    },
    title="gcsrv.Decision",
    description="What the core decided at one control tick",
)

TOPOLOGY_MSG: Schema = _obj(
    {
        "t_s": NUMBER,
        "nodes": _array(ROVER),
        "edges": _array(_obj({"a": ROVER, "b": ROVER, "weight": NUMBER})),
    },
    title="gcsrv.Topology",
    description="The graph G the tree was (re)built on",
)
TREE_MSG: Schema = _obj(
    {
        "t_s": NUMBER,
        "root": ROVER,
        "parent": _array(_obj({"rover": ROVER, "parent": ROVER})),
        "unreachable": _array(ROVER),
    },
    title="gcsrv.Tree",
    description="The shortest-path tree to the leader",
)
STATES_MSG: Schema = _obj(
    {
        "t_s": NUMBER,
        "rovers": _array(
            _obj({"rover": ROVER, "state": STATE, "target": ROVER_OR_NULL, "parent": ROVER_OR_NULL})
        ),
    },
    title="gcsrv.HierarchyStates",
    description="Each rover's role in Algorithm 1",
)
COMMANDS_MSG: Schema = _obj(
    {
        "t_s": NUMBER,
        "commands": _array(
            _obj(
                {
                    "rover": ROVER,
                    "vx_m_s": NUMBER,
                    "vy_m_s": NUMBER,
                    "speed_m_s": NUMBER,
                    "avoiding_obstacle": {"type": "boolean"},
                }
            )
        ),
    },
    title="gcsrv.Commands",
    description="Body-frame velocity the core commanded each rover (x forward, y right)",
)
EVENT_MSG: Schema = _obj(
    {
        "t_s": NUMBER,
        "kind": {"type": "string"},
        "rover_id": ROVER_OR_NULL,
        "other_id": ROVER_OR_NULL,
        "detail": {"type": "string"},
        "warning": {"type": "boolean"},
    },
    title="gcsrv.StationEvent",
    description="A line of the station's event log",
)
TRUTH_FRAME: Schema = _obj(
    {
        "t_s": NUMBER,
        "rovers": _array(
            _obj(
                {
                    "id": ROVER,
                    "x_m": NUMBER,
                    "y_m": NUMBER,
                    "yaw_rad": NUMBER,
                    "speed_m_s": NUMBER,
                    "powered": {"type": "boolean"},
                },
                required=["id", "x_m", "y_m"],
            )
        ),
        "obstacles": _array({"type": "object"}),
        "links": _array(_obj({"a": ROVER, "b": ROVER}, required=["a", "b"])),
    },
    required=["t_s", "rovers"],
    title="gcsrv.TruthFrame",
    description="The simulator's ground truth (x north, y east, NED; display and report only)",
)

LOG: Schema = _obj(
    {
        "timestamp": TIME,
        "level": {"type": "integer", "enum": [0, 1, 2, 3, 4, 5]},
        "message": {"type": "string"},
        "name": {"type": "string"},
        "file": {"type": "string"},
        "line": {"type": "integer", "minimum": 0},
    },
    title="foxglove.Log",
    description="A log message",
)
VECTOR3: Schema = _obj({"x": NUMBER, "y": NUMBER, "z": NUMBER})
QUATERNION: Schema = _obj({"x": NUMBER, "y": NUMBER, "z": NUMBER, "w": NUMBER})
POSE: Schema = _obj({"position": VECTOR3, "orientation": QUATERNION})
POSES_IN_FRAME: Schema = _obj(
    {"timestamp": TIME, "frame_id": {"type": "string"}, "poses": _array(POSE)},
    title="foxglove.PosesInFrame",
    description="An array of timestamped poses for an object or reference frame in 3D space",
)
_PRIMITIVES = ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models")
SCENE_UPDATE: Schema = _obj(
    {
        "deletions": _array({"type": "object"}),
        "entities": _array(
            _obj(
                {
                    "timestamp": TIME,
                    "frame_id": {"type": "string"},
                    "id": {"type": "string"},
                    "lifetime": TIME,
                    "frame_locked": {"type": "boolean"},
                    "metadata": _array({"type": "object"}),
                    **{p: _array({"type": "object"}) for p in _PRIMITIVES},
                }
            )
        ),
    },
    title="foxglove.SceneUpdate",
    description="An update to the entities displayed in a 3D scene",
)

# schema name -> schema, for the station's own topics (MAVLink schemas are made per type)
NAMED: dict[str, Schema] = {
    "gcsrv.CoreInput": CORE_INPUT,
    "gcsrv.Decision": DECISION,
    "gcsrv.Topology": TOPOLOGY_MSG,
    "gcsrv.Tree": TREE_MSG,
    "gcsrv.HierarchyStates": STATES_MSG,
    "gcsrv.Commands": COMMANDS_MSG,
    "gcsrv.StationEvent": EVENT_MSG,
    "gcsrv.TruthFrame": TRUTH_FRAME,
    "foxglove.Log": LOG,
    "foxglove.PosesInFrame": POSES_IN_FRAME,
    "foxglove.SceneUpdate": SCENE_UPDATE,
}
