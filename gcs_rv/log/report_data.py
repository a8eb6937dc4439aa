"""The series a report draws, folded from a log's messages one at a time (pure, no plotting).

Why this exists: the figures of the paper are views of a few series -- trajectories (ground
truth), the graph and tree when the rendezvous started, each rover's RSSI to its current
target (from its own neighbour reports, the target from the core's decisions), commanded and
actual speed, links and connectivity -- and the summary table is a fold of the same messages.
`ReportData.add(topic, t_s, obj)` takes the messages in recorded order and keeps only these,
as flat lists, so a long run's report needs memory for its series, not for its messages.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from gcs_rv.labels import rover_label
from gcs_rv.log import topics

Series = dict[int, list[tuple[float, float]]]

# What the report reads: the core's inputs and decisions, events, truth, the autopilots' speed.
TOPICS = frozenset(
    {
        topics.CORE_INPUT,
        topics.CORE_DECISION,
        topics.EVENT,
        topics.TRUTH_FRAME,
        topics.mavlink_topic("in", "VFR_HUD"),
        topics.mavlink_topic("out", "SET_POSITION_TARGET_LOCAL_NED"),
    }
)


def _series() -> Series:
    return defaultdict(list)


@dataclass
class ReportData:
    names: dict[int, str] = field(default_factory=dict)  # the simulator's names, where given
    trajectories: dict[int, list[tuple[float, float]]] = field(default_factory=_series)
    obstacles: list[dict[str, Any]] = field(default_factory=list)
    start_positions: dict[int, tuple[float, float]] = field(default_factory=dict)
    initial_graph: nx.Graph[int] | None = None  # the first G with an edge after the start
    initial_tree: dict[int, int] = field(default_factory=dict)
    root: int | None = None
    rssi_to_target: Series = field(default_factory=_series)
    commanded: Series = field(default_factory=_series)
    actual_hud: Series = field(default_factory=_series)
    actual_truth: Series = field(default_factory=_series)
    truth_links: list[tuple[float, int, bool]] = field(default_factory=list)  # t, links, connected
    graph_edges: list[tuple[float, int, bool]] = field(default_factory=list)  # the station's G
    sent_speed_max: float | None = None
    started_s: float | None = None
    gathered_s: float | None = None
    rebuilds: int = 0
    targets: dict[int, list[int]] = field(default_factory=dict)
    states: dict[int, list[str]] = field(default_factory=dict)
    final: dict[str, Any] | None = None  # the last decision
    last_truth: dict[str, Any] | None = None
    events: list[dict[str, Any]] = field(default_factory=list)
    disconnected_at_s: list[float] = field(default_factory=list)
    _targets_now: dict[int, int] = field(default_factory=dict)

    def name(self, rover: int) -> str:
        """The rover's name, else its label (`#id`)."""
        return self.names.get(rover) or rover_label(rover)

    def add(self, topic: str, t_s: float, obj: dict[str, Any]) -> None:
        if topic == topics.CORE_DECISION:
            self._decision(t_s, obj)
        elif topic == topics.CORE_INPUT:
            self._input(t_s, obj)
        elif topic == topics.TRUTH_FRAME:
            self._truth(t_s, obj)
        elif topic == topics.EVENT:
            self.events.append(obj)
        elif topic.endswith("/VFR_HUD"):
            speed = obj.get("groundspeed")
            if obj["header"]["component_id"] == 1 and speed is not None:
                self.actual_hud[obj["header"]["system_id"]].append((t_s, float(speed)))
        elif topic.endswith("/SET_POSITION_TARGET_LOCAL_NED"):
            vx, vy = obj.get("vx") or 0.0, obj.get("vy") or 0.0
            self.sent_speed_max = max(self.sent_speed_max or 0.0, math.hypot(vx, vy))

    def _input(self, t_s: float, obj: dict[str, Any]) -> None:
        kind, payload = obj["kind"], obj["payload"]
        if kind == "start" and self.started_s is None:
            self.started_s = obj["t_s"]
        elif kind == "report":
            rover = payload["rover_id"]
            target = self._targets_now.get(rover)
            for n in payload["neighbours"]:
                if n["rover_id"] == target and n["rssi_dbm"] is not None:
                    self.rssi_to_target[rover].append((t_s, float(n["rssi_dbm"])))

    def _decision(self, t_s: float, d: dict[str, Any]) -> None:
        self.final = d
        self.root = d["root"]
        self._targets_now = {int(k): v for k, v in d["targets"].items() if v is not None}
        started = self.started_s is not None
        if d.get("topology") is not None:
            g: nx.Graph[int] = nx.Graph()
            g.add_nodes_from(d["topology"]["nodes"])
            g.add_weighted_edges_from((a, b, w) for a, b, w in d["topology"]["edges"])
            self.graph_edges.append((t_s, g.number_of_edges(), _connected(g)))
            if started and self.initial_graph is None and g.number_of_edges():
                self.initial_graph = g
                self.initial_tree = {int(k): v for k, v in d["parent"].items()}
        if not started:
            return
        self.rebuilds += bool(d.get("rebuilt"))
        for rover, (vx, vy, _) in d["commands"].items():
            self.commanded[int(rover)].append((t_s, math.hypot(vx or 0.0, vy or 0.0)))
        for rover, target in self._targets_now.items():
            seq = self.targets.setdefault(rover, [])
            if not seq or seq[-1] != target:
                seq.append(target)
        for key, state in d["states"].items():
            seq_s = self.states.setdefault(int(key), [])
            if not seq_s or seq_s[-1] != state:
                seq_s.append(state)
        if d.get("gathered") and self.gathered_s is None:
            self.gathered_s = d["t_s"]

    def _truth(self, t_s: float, frame: dict[str, Any]) -> None:
        self.last_truth = frame
        if frame.get("obstacles") and not self.obstacles:
            self.obstacles = list(frame["obstacles"])
        g: nx.Graph[int] = nx.Graph()
        powered = set()
        for r in frame["rovers"]:
            rover = int(r["id"])
            if r.get("name"):
                self.names.setdefault(rover, str(r["name"]))
            self.trajectories[rover].append((float(r["x_m"]), float(r["y_m"])))
            self.actual_truth[rover].append((t_s, float(r.get("speed_m_s") or 0.0)))
            if r.get("powered", True):
                powered.add(rover)
            if self.started_s is None or rover not in self.start_positions:
                self.start_positions[rover] = (float(r["x_m"]), float(r["y_m"]))
        links = [(int(lk["a"]), int(lk["b"])) for lk in frame.get("links", [])]
        faulty = self._faulty()
        nodes = powered - faulty
        g.add_nodes_from(nodes)
        g.add_edges_from((a, b) for a, b in links if a in nodes and b in nodes)
        connected = _connected(g)
        self.truth_links.append((t_s, len(links), connected))
        if self.started_s is not None and not connected:
            self.disconnected_at_s.append(t_s)

    def _faulty(self) -> set[int]:
        if self.final is None:
            return set()
        return {int(k) for k, s in self.final["states"].items() if s == "faulty"}


def _connected(g: nx.Graph[int]) -> bool:
    return g.number_of_nodes() <= 1 or nx.is_connected(g)
