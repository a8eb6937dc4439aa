"""The names of a run log's topics, schemas and attachments: one place, read by both sides.

Why this exists: the recorder writes these topics and the reader, replay, rerun and report
read them back; naming them once keeps the two sides from drifting apart. Times in a log are
integer nanoseconds of the station's clock (simulated seconds since the station started).
"""

from __future__ import annotations

MAVLINK_PREFIX = "/mavlink"  # /mavlink/in/HEARTBEAT, /mavlink/out/SET_POSITION_TARGET_LOCAL_NED
RAW_IN = "/mavlink/raw/in"  # the frames as bytes (message encoding RAW_ENCODING, no schema)
RAW_OUT = "/mavlink/raw/out"
RAW_ENCODING = "mavlink"

CORE_INPUT = "/core/input"  # every input of the pure core, in order (for replay --rerun)
CORE_DECISION = "/core/decision"  # the core's decision at every control tick

TOPOLOGY = "/station/topology"  # G as the tree was built on it (nodes, weighted edges)
TREE = "/station/tree"  # root, parent map, unreachable, when it changes
STATES = "/station/states"  # each rover's hierarchy state and target, when they change
COMMANDS = "/station/commands"  # the velocity the core commanded each rover, every tick
EVENTS = "/station/events"  # foxglove.Log
EVENT = "/station/event"  # the same events with every field (rover ids, warning flag)

TRUTH_FRAME = "/truth/frame"  # the simulator's ground-truth frame as it came
TRUTH_POSES = "/truth/poses"  # foxglove.PosesInFrame, one pose per rover (ENU, metres)
TRUTH_SCENE = "/truth/scene"  # foxglove.SceneUpdate: rovers, links, obstacles

DIALECT_ATTACHMENT = "gcsrv.xml"
CONFIG_ATTACHMENT = "config.json"
METADATA_NAME = "gcs-rv"
WORLD_FRAME = "world"


def mavlink_topic(direction: str, msg_type: str) -> str:
    return f"{MAVLINK_PREFIX}/{direction}/{msg_type}"


def raw_topic(direction: str) -> str:
    return RAW_IN if direction == "in" else RAW_OUT


def ns(t_s: float) -> int:
    """Station seconds as the log's integer nanoseconds (never negative)."""
    return max(round(t_s * 1e9), 0)
