"""What the station hands the recorder, turned into the JSON each topic carries (pure).

Why this exists: the recorder's writer thread calls these, and tests call them directly. A
MAVLink message becomes its fields (as on the wire, wire units) plus a header with the
sender's system and component id; a decision is split into the tree, the hierarchy states,
the commands and (when rebuilt) the topology; an event becomes a `foxglove.Log`; a ground
truth frame becomes `foxglove.PosesInFrame` and `foxglove.SceneUpdate` in an east-north-up
world frame (the simulator's frame is north-east-down: x north, y east, yaw clockwise from
north). JSON has no NaN: non-finite floats are written as null.
"""

from __future__ import annotations

import json
import math
from typing import Any

import orjson

from gcs_rv.core.model import NeighbourReport
from gcs_rv.labels import rover_label
from gcs_rv.log.schemas import field_plan
from gcs_rv.log.topics import WORLD_FRAME
from gcs_rv.station.recording import report_payload

_DUMPS = json.JSONEncoder(separators=(",", ":"), allow_nan=False).encode


def finite(obj: Any) -> Any:
    """The same JSON value with every NaN or infinity replaced by None."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite(v) for v in obj]
    return obj


def json_bytes(obj: Any) -> bytes:
    """Compact JSON, as orjson writes it: NaN and infinities as null and int keys as their
    strings, which is what the standard library's encoder writes after `finite` (the
    station records a JSON message for each of some 2,000 messages a second at 60 rovers,
    and orjson writes them several times faster; `tests/log/test_json_bytes.py` holds the two
    equal as parsed). What orjson refuses (an int beyond 64 bits, a float subclass) goes
    the standard library's way."""
    try:
        return orjson.dumps(obj, option=orjson.OPT_NON_STR_KEYS)
    except orjson.JSONEncodeError:
        pass
    try:
        return _DUMPS(obj).encode()
    except ValueError:
        return _DUMPS(finite(obj)).encode()


def report_input_bytes(t_s: float, report: NeighbourReport) -> bytes:
    """The core input {"kind": "report", "t_s", "payload"} of a neighbour report."""
    return json_bytes({"kind": "report", "t_s": t_s, "payload": report_payload(report)})


_PLANS: dict[Any, tuple[tuple[str, bool, bool], ...]] = {}


def _plan(msg_class: Any) -> tuple[tuple[str, bool, bool], ...]:
    """(name, is_char, is_array) per field of a generated message class (cached)."""
    plan = _PLANS.get(msg_class)
    if plan is None:
        plan = tuple((name, c == "char", n > 0) for name, c, n, _ in field_plan(msg_class))
        _PLANS[msg_class] = plan
    return plan


def mavlink_dict(msg: Any) -> dict[str, Any]:
    """A decoded MAVLink message as JSON: header plus its fields."""
    header = msg.get_header()
    out: dict[str, Any] = {
        "header": {
            "system_id": header.srcSystem,
            "component_id": header.srcComponent,
            "seq": header.seq,
            "msg_id": header.msgId,
        }
    }
    for name, is_char, is_array in _plan(type(msg)):
        value = getattr(msg, name, None)
        if isinstance(value, bytes | bytearray):
            if is_char:
                value = bytes(value).decode(errors="backslashreplace").rstrip("\x00")
            else:
                value = list(value)
        elif is_array and isinstance(value, tuple):
            value = list(value)
        out[name] = value
    return out


def stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


LEVEL_INFO, LEVEL_WARNING = 2, 3


def log_message(t_ns: int, event: dict[str, Any]) -> dict[str, Any]:
    """A station event as foxglove.Log: the kind names it, the text is what the TUI shows."""
    who = "" if event.get("rover_id") is None else f"{rover_label(int(event['rover_id']))} "
    other = "" if event.get("other_id") is None else f"-> {rover_label(int(event['other_id']))} "
    kind = str(event.get("kind", "event"))
    text = f"{who}{kind.replace('_', ' ')} {other}{event.get('detail', '')}".strip()
    return {
        "timestamp": stamp(t_ns),
        "level": LEVEL_WARNING if event.get("warning") else LEVEL_INFO,
        "message": text,
        "name": f"station.{kind}",
        "file": "",
        "line": 0,
    }


def tree_msg(decision: dict[str, Any]) -> dict[str, Any]:
    parent = decision.get("parent", {})
    return {
        "t_s": decision["t_s"],
        "root": decision["root"],
        "parent": [{"rover": int(k), "parent": v} for k, v in parent.items()],
        "unreachable": list(decision.get("unreachable", [])),
    }


def states_msg(decision: dict[str, Any]) -> dict[str, Any]:
    targets, parent = decision.get("targets", {}), decision.get("parent", {})
    return {
        "t_s": decision["t_s"],
        "rovers": [
            {"rover": int(k), "state": s, "target": targets.get(k), "parent": parent.get(k)}
            for k, s in decision.get("states", {}).items()
        ],
    }


def commands_msg(decision: dict[str, Any]) -> dict[str, Any]:
    return {
        "t_s": decision["t_s"],
        "commands": [
            {
                "rover": int(k),
                "vx_m_s": vx,
                "vy_m_s": vy,
                "speed_m_s": math.hypot(vx, vy),
                "avoiding_obstacle": bool(avoid),
            }
            for k, (vx, vy, avoid) in decision.get("commands", {}).items()
        ],
    }


def topology_msg(t_s: float, topology: dict[str, Any]) -> dict[str, Any]:
    return {
        "t_s": t_s,
        "nodes": list(topology["nodes"]),
        "edges": [{"a": a, "b": b, "weight": w} for a, b, w in topology["edges"]],
    }


# -- ground truth -----------------------------------------------------------------------------


def enu(x_north_m: float, y_east_m: float) -> dict[str, float]:
    return {"x": float(y_east_m), "y": float(x_north_m), "z": 0.0}


def yaw_quaternion(yaw_ned_rad: float) -> dict[str, float]:
    """Orientation about the up axis of a heading measured clockwise from north."""
    heading = math.pi / 2 - yaw_ned_rad
    return {"x": 0.0, "y": 0.0, "z": math.sin(heading / 2), "w": math.cos(heading / 2)}


def _pose(x: float, y: float, yaw: float = 0.0) -> dict[str, Any]:
    return {"position": enu(x, y), "orientation": yaw_quaternion(yaw)}


def poses_msg(t_ns: int, frame: dict[str, Any]) -> dict[str, Any]:
    return {
        "timestamp": stamp(t_ns),
        "frame_id": WORLD_FRAME,
        "poses": [
            _pose(r["x_m"], r["y_m"], r.get("yaw_rad") or 0.0) for r in frame.get("rovers", [])
        ],
    }


IDENTITY = {
    "position": {"x": 0.0, "y": 0.0, "z": 0.0},
    "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
}


def _color(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


def _entity(t_ns: int, entity_id: str, **primitives: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {
        "timestamp": stamp(t_ns),
        "frame_id": WORLD_FRAME,
        "id": entity_id,
        "lifetime": stamp(0),
        "frame_locked": False,
        "metadata": [],
    }
    for name in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts"):
        out[name] = primitives.get(name, [])
    out["models"] = []
    return out


def _line(points: list[dict[str, float]], color: dict[str, float], loop: bool) -> dict[str, Any]:
    return {
        "type": 1 if loop else 0,  # LINE_LOOP, LINE_STRIP
        "pose": IDENTITY,
        "thickness": 0.15,
        "scale_invariant": False,
        "points": points,
        "color": color,
        "colors": [],
        "indices": [],
    }


def obstacle_entity(t_ns: int, obstacles: list[dict[str, Any]]) -> dict[str, Any]:
    cylinders, lines = [], []
    grey = _color(0.5, 0.5, 0.5, 0.8)
    for o in obstacles:
        if "circle" in o:
            x, y, r = o["circle"]
            size = {"x": 2 * r, "y": 2 * r, "z": 1.0}
            cylinders.append(
                {"pose": _pose(x, y), "size": size, "bottom_scale": 1.0, "top_scale": 1.0}
                | {"color": grey}
            )
        elif "polygon" in o:
            lines.append(_line([enu(x, y) for x, y in o["polygon"]], grey, loop=True))
    return _entity(t_ns, "obstacles", cylinders=cylinders, lines=lines)


def rover_entities(t_ns: int, frame: dict[str, Any]) -> list[dict[str, Any]]:
    rovers = frame.get("rovers", [])
    where = {int(r["id"]): (r["x_m"], r["y_m"]) for r in rovers}
    arrows, texts = [], []
    for r in rovers:
        color = _color(0.1, 0.6, 1.0) if r.get("powered", True) else _color(0.6, 0.1, 0.1)
        pose = _pose(r["x_m"], r["y_m"], r.get("yaw_rad") or 0.0)
        arrows.append(
            {
                "pose": pose,
                "shaft_length": 0.6,
                "shaft_diameter": 0.15,
                "head_length": 0.3,
                "head_diameter": 0.3,
                "color": color,
            }
        )
        texts.append(
            {
                "pose": pose,
                "billboard": True,
                "font_size": 14.0,
                "scale_invariant": True,
                "color": _color(1.0, 1.0, 1.0),
                "text": str(r.get("name") or rover_label(int(r["id"]))),
            }
        )
    links = [
        _line([enu(*where[lk["a"]]), enu(*where[lk["b"]])], _color(0.2, 0.8, 0.2, 0.6), False)
        for lk in frame.get("links", [])
        if lk["a"] in where and lk["b"] in where
    ]
    return [
        _entity(t_ns, "rovers", arrows=arrows, texts=texts),
        _entity(t_ns, "links", lines=links),
    ]


def scene_msg(t_ns: int, frame: dict[str, Any], with_obstacles: bool) -> dict[str, Any]:
    entities = rover_entities(t_ns, frame)
    if with_obstacles:
        entities.append(obstacle_entity(t_ns, frame.get("obstacles", [])))
    return {"deletions": [], "entities": entities}
