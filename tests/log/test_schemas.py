"""The pure side of recording: JSON schemas per channel and the conversions into them."""

from __future__ import annotations

import json
import math
from typing import Any

import jsonschema
import pytest

from gcs_rv.log import convert, schemas
from gcs_rv.protocol import (
    LinkStateAdvert,
    LinkStateEdge,
    NeighbourEntry,
    ObstacleState,
    RendezvousState,
    RendezvousStatus,
    encode_link_state,
    encode_neighbour_list,
    encode_obstacle_state,
    encode_rendezvous_status,
    load_dialect,
)

D = load_dialect()


def _wire(msg: Any, system: int = 3, component: int = 191) -> Any:
    """The message as a receiver decodes it from its own frame."""
    codec = D.MAVLink(None, system, component)
    frame = msg.pack(codec)
    parsed = D.MAVLink(None, 255, 190).parse_char(frame)
    assert parsed is not None
    return parsed


def samples() -> list[Any]:
    nan = float("nan")
    return [
        D.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3),
        D.MAVLink_param_value_message(b"WP_SPEED", 5.0, 9, 300, 12),
        D.MAVLink_statustext_message(4, b"target not received last 3secs, stopping"),
        D.MAVLink_attitude_message(1000, 0.01, -0.02, 1.5, nan, 0.0, 0.1),
        D.MAVLink_set_position_target_local_ned_message(
            0, 2, 1, 8, 3559, nan, nan, nan, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        ),
        *encode_neighbour_list(
            3, 12.5, [NeighbourEntry(2, 0.5, -61.0, None, 0.9)], list_seq=7, yaw_rad=0.3
        ),
        encode_obstacle_state(ObstacleState(3, 1.0, False, 0.4, 2.0, -0.2)),
        *encode_link_state(LinkStateAdvert(3, 9, 1.5, (LinkStateEdge(2, 1.0),))),
        encode_rendezvous_status(RendezvousStatus(3, 1.0, RendezvousState.TRACKING, 2, 2, 1, 2)),
    ]


@pytest.mark.parametrize("msg", samples(), ids=lambda m: m.get_type())
def test_every_sample_message_validates_against_its_type_schema(msg: Any) -> None:
    parsed = _wire(msg)
    schema = schemas.mavlink_schema(parsed.get_type(), type(parsed))
    jsonschema.Draft202012Validator.check_schema(schema)
    obj = json.loads(convert.json_bytes(convert.mavlink_dict(parsed)))
    jsonschema.validate(obj, schema)
    assert obj["header"] == {
        "system_id": 3,
        "component_id": 191,
        "seq": 0,
        "msg_id": parsed.get_msgId(),
    }
    # every field is there, under its wire name
    assert set(obj) == {"header", *parsed.get_fieldnames()}


def test_char_fields_are_strings_and_arrays_are_lists() -> None:
    obj = convert.mavlink_dict(_wire(D.MAVLink_param_value_message(b"WP_SPEED", 5.0, 9, 1, 0)))
    assert obj["param_id"] == "WP_SPEED"
    page = encode_neighbour_list(3, 0.0, [NeighbourEntry(2, 0.0, -50.0, 1.5, 1.0)], list_seq=1)
    obj = convert.mavlink_dict(_wire(page[0]))
    assert obj["neighbour_id"][:2] == [2, 0] and obj["distance"][0] == 150


def test_a_wrong_value_fails_the_schema() -> None:
    parsed = _wire(D.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3))
    schema = schemas.mavlink_schema("HEARTBEAT", type(parsed))
    obj = convert.mavlink_dict(parsed) | {"custom_mode": -1}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(obj, schema)


@pytest.mark.parametrize("name", sorted(schemas.NAMED))
def test_the_station_schemas_are_valid_json_schema(name: str) -> None:
    jsonschema.Draft202012Validator.check_schema(schemas.NAMED[name])
    assert schemas.NAMED[name]["title"] == name


def test_json_has_no_nan_and_keeps_floats_exact() -> None:
    x = 0.1 + 0.2
    out = json.loads(convert.json_bytes({"a": [x, float("nan")], "b": float("inf")}))
    assert out == {"a": [x, None], "b": None}
    assert json.loads(convert.json_bytes({"t": 12.345678901234567}))["t"] == 12.345678901234567


def test_events_become_foxglove_logs() -> None:
    event = {"t_s": 1.5, "kind": "fault", "rover_id": 2, "other_id": None, "detail": "no progress"}
    log = convert.log_message(1_500_000_000, event | {"warning": True})
    jsonschema.validate(log, schemas.LOG)
    assert log["timestamp"] == {"sec": 1, "nsec": 500_000_000}
    assert log["level"] == convert.LEVEL_WARNING and log["message"] == "#2 fault no progress"
    assert convert.log_message(0, event | {"warning": False})["level"] == convert.LEVEL_INFO


def test_truth_goes_east_north_up() -> None:
    frame = {"t_s": 1.0, "rovers": [{"id": 1, "x_m": 10.0, "y_m": 2.0, "yaw_rad": 0.0}]}
    poses = convert.poses_msg(1_000_000_000, frame)
    jsonschema.validate(poses, schemas.POSES_IN_FRAME)
    pose = poses["poses"][0]
    assert pose["position"] == {"x": 2.0, "y": 10.0, "z": 0.0}
    # facing north (yaw 0 in NED) is a heading of +90 deg about up in ENU
    q = pose["orientation"]
    assert math.isclose(2 * math.atan2(q["z"], q["w"]), math.pi / 2)
    frame["obstacles"] = [{"circle": [1.0, 2.0, 0.5]}, {"polygon": [[0, 0], [1, 0], [1, 1]]}]
    frame["links"] = []
    scene = convert.scene_msg(0, frame, with_obstacles=True)
    jsonschema.validate(scene, schemas.SCENE_UPDATE)
    assert [e["id"] for e in scene["entities"]] == ["rovers", "links", "obstacles"]
