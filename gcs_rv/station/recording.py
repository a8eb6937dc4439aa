"""What the station hands its run recorder, and the one door every core input goes through.

`RunRecorder` is the recorder's side (gcs_rv.log implements it; `NullRecorder` records
nothing). `CoreFeed` stands in front of the controller: every input the core gets (neighbour
reports, telemetry, obstacle advice, flooded edges, the operator's start/leader/goal, each
step's time) passes through it and is recorded as plain JSON, so that a replay can feed the
same inputs to a fresh controller and check it decides the same (`gcs-rv replay --rerun`).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.controller import RendezvousController, StepResult
from gcs_rv.core.model import (
    Neighbour,
    NeighbourReport,
    ObstacleAdvice,
    ReportColumns,
    Telemetry,
)


class RunRecorder(Protocol):
    # False only for a recorder that keeps nothing (`NoRecorder`): the core feed then builds
    # no record for it (a neighbour list's report, a step's decision)
    records: bool

    def mavlink(self, t_s: float, direction: str, msg: Any) -> None: ...

    def core_input(self, t_s: float, kind: str, payload: dict[str, Any]) -> None: ...

    def core_report(self, t_s: float, report: NeighbourReport) -> None:
        """The core input "report": `core_input(t_s, "report", report_payload(report))`,
        the report handed over as it is (it is frozen) so that a recorder may encode it
        without the payload's dict per neighbour."""
        ...

    def step(self, t_s: float, decision: dict[str, Any]) -> None: ...

    def event(self, t_s: float, event: dict[str, Any]) -> None: ...

    def truth(self, t_s: float, frame: dict[str, Any]) -> None: ...


class NullRecorder:
    """Records nothing, but is handed every record (a base for recorders that keep some)."""

    records = True

    def mavlink(self, t_s: float, direction: str, msg: Any) -> None:
        pass

    def core_input(self, t_s: float, kind: str, payload: dict[str, Any]) -> None:
        pass

    def core_report(self, t_s: float, report: NeighbourReport) -> None:
        self.core_input(t_s, "report", report_payload(report))

    def step(self, t_s: float, decision: dict[str, Any]) -> None:
        pass

    def event(self, t_s: float, event: dict[str, Any]) -> None:
        pass

    def truth(self, t_s: float, frame: dict[str, Any]) -> None:
        pass


class NoRecorder(NullRecorder):
    """Records nothing and is handed nothing (`--no-log`): what is built only to be recorded
    is not built at all."""

    records = False


def decision(result: StepResult, graph: Any = None) -> dict[str, Any]:
    """What the core decided at one step, as plain JSON: tree, roles, commands; and, when
    the tree was rebuilt, the topology it was built on (nodes, edges with weights)."""
    topology = None
    if result.rebuilt and graph is not None:
        topology = {
            "nodes": sorted(graph.nodes),
            "edges": [[a, b, d.get("weight", 1.0)] for a, b, d in sorted(graph.edges(data=True))],
        }
    return {
        "t_s": result.t_s,
        "root": result.tree.root,
        "parent": {str(k): v for k, v in sorted(result.tree.parent.items())},
        "unreachable": sorted(result.tree.unreachable),
        "states": {str(v.rover_id): v.state.value for v in result.views},
        "targets": {str(v.rover_id): v.target_id for v in result.views},
        "commands": {
            str(c.rover_id): [c.vx_m_s, c.vy_m_s, c.avoiding_obstacle] for c in result.commands
        },
        "gathered": result.gathered,
        "rebuilt": result.rebuilt,
        "topology": topology,
    }


def report_payload(report: NeighbourReport) -> dict[str, Any]:
    """`dataclasses.asdict(report)`, spelled out: it runs for every neighbour list received,
    and asdict's generic deep copy cost more than the rest of the list's way into the core."""
    return {
        "rover_id": report.rover_id,
        "t_s": report.t_s,
        "neighbours": tuple(
            {
                "rover_id": n.rover_id,
                "bearing_rad": n.bearing_rad,
                "rssi_dbm": n.rssi_dbm,
                "range_m": n.range_m,
                "quality": n.quality,
            }
            for n in report.neighbours
        ),
        "yaw_rad": report.yaw_rad,
    }


class CoreFeed:
    """The controller's inputs, forwarded and recorded (the names of RendezvousController)."""

    def __init__(self, controller: RendezvousController, recorder: RunRecorder) -> None:
        self.controller, self.recorder = controller, recorder
        self._forwarded: dict[tuple[int, int], float] = {}
        self._records = recorder.records

    def add_report(self, report: NeighbourReport) -> None:
        self.recorder.core_report(report.t_s, report)
        self.controller.add_report(report)

    def add_columns(self, columns: ReportColumns) -> None:
        """`add_report` of a list given as columns: the report (one `Neighbour` per entry) is
        built only for a recorder that keeps it."""
        if self._records:
            self.recorder.core_report(columns.t_s, columns.report())
        self.controller.add_columns(columns)

    def add_block(self, block: ListBlock) -> None:
        """`add_columns` of each list of a block (the raw lane's), in order, the block handed
        to the topology as it is."""
        if self._records:
            for j in range(block.lists):
                self.recorder.core_report(block.t_s.item(j), block.columns(j).report())
        self.controller.add_block(block)

    def add_telemetry(self, telemetry: Telemetry) -> None:
        payload = {
            "rover_id": telemetry.rover_id,
            "t_s": telemetry.t_s,
            "ground_speed_m_s": telemetry.ground_speed_m_s,
            "yaw_rad": telemetry.yaw_rad,
        }
        self.recorder.core_input(telemetry.t_s, "telemetry", payload)
        self.controller.add_telemetry(telemetry)

    def add_obstacle_advice(self, advice: ObstacleAdvice) -> None:
        self.recorder.core_input(advice.t_s, "advice", dataclasses.asdict(advice))
        self.controller.add_obstacle_advice(advice)

    def set_forwarded_edges(self, t_s: float, edges: dict[tuple[int, int], float]) -> None:
        if edges == self._forwarded:
            return  # unchanged: nothing to record or to tell the core
        self._forwarded = dict(edges)
        payload = {"edges": [[a, b, w] for (a, b), w in sorted(edges.items())]}
        self.recorder.core_input(t_s, "forwarded", payload)
        self.controller.set_forwarded_edges(edges)

    def start(self, t_s: float) -> None:
        self.recorder.core_input(t_s, "start", {})
        self.controller.start()

    def set_root(self, t_s: float, rover: int) -> None:
        self.recorder.core_input(t_s, "root", {"rover": rover})
        self.controller.set_root(rover)

    def set_goal(self, t_s: float, heading_rad: float, distance_m: float) -> None:
        self.recorder.core_input(
            t_s, "goal", {"heading_rad": heading_rad, "distance_m": distance_m}
        )
        self.controller.set_goal(heading_rad, distance_m)

    def pause(self, t_s: float, paused: bool) -> None:
        self.recorder.core_input(t_s, "pause", {"paused": paused})
        self.controller.pause(paused)

    def step(self, t_s: float) -> StepResult:
        self.recorder.core_input(t_s, "step", {})
        result = self.controller.step(t_s)
        if self._records:
            self.recorder.step(t_s, decision(result, self.controller.topology.graph))
        return result


def replay_input(
    controller: RendezvousController, kind: str, t_s: float, payload: dict[str, Any]
) -> StepResult | None:
    """Apply one recorded input to a controller (the inverse of CoreFeed); steps return."""
    if kind == "report":
        neighbours = tuple(_neighbour(n) for n in payload["neighbours"])
        controller.add_report(
            NeighbourReport(payload["rover_id"], payload["t_s"], neighbours, payload["yaw_rad"])
        )
    elif kind == "telemetry":
        controller.add_telemetry(Telemetry(**payload))
    elif kind == "advice":
        controller.add_obstacle_advice(ObstacleAdvice(**payload))
    elif kind == "forwarded":
        controller.set_forwarded_edges({(a, b): w for a, b, w in payload["edges"]})
    elif kind == "start":
        controller.start()
    elif kind == "root":
        controller.set_root(payload["rover"])
    elif kind == "goal":
        controller.set_goal(payload["heading_rad"], payload["distance_m"])
    elif kind == "pause":
        controller.pause(payload["paused"])
    elif kind == "step":
        return controller.step(t_s)
    else:
        raise ValueError(f"unknown core input {kind!r}")
    return None


def _neighbour(d: dict[str, Any]) -> Neighbour:
    return Neighbour(d["rover_id"], d["bearing_rad"], d["rssi_dbm"], d["range_m"], d["quality"])
