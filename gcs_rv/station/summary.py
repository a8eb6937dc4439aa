"""The run's summary: what the operator and the tests read at the end (summary JSON).

Outcome, time to gather, tree rebuilds, the fastest command sent, and per rover the distinct
sequence of targets and of hierarchy states; from the simulator's ground truth where there is
one: whether the graph stayed connected, collisions and path lengths.
"""

from __future__ import annotations

from typing import Any

from gcs_rv.core.model import DONE_STATES, RoverState, left_behind, run_outcome
from gcs_rv.labels import rover_label
from gcs_rv.station.station import Station
from gcs_rv.station.truth import TruthState


def link_counts(station: Station) -> dict[str, Any]:
    """What the link layer counted over the run, all peers together; what it rejected and
    what the station dropped of what got through, by reason."""
    counters = station.link.peer_counters().values()
    by_reason: dict[str, int] = {}
    for c in counters:
        for reason, n in c.rejected_by_reason().items():
            by_reason[reason] = by_reason.get(reason, 0) + n
    return {
        "frames_in": sum(c.frames_ok for c in counters),
        "frames_out": sum(c.frames_out for c in counters),
        "rejected": sum(c.rejected for c in counters),
        "rejected_by_reason": dict(sorted(by_reason.items())),
        "junk_bytes": sum(c.junk_bytes for c in counters),
        "dropped_by_station": dict(sorted(station.inbound.drops.items())),
        "peers": len(counters),
    }


def summary(
    station: Station,
    outcome: str,
    truth: TruthState | None = None,
    scenario: str | None = None,
    seed: int | None = None,
) -> dict[str, Any]:
    rec, ctl = station.record, station.controller
    final = {v.rover_id: v for v in (station.result.views if station.result else ())}
    rovers: dict[str, Any] = {}
    for rover in sorted(set(final) | set(rec.states)):
        view = final.get(rover)
        state = view.state.value if view else None
        truth_row = truth.rover(rover) if truth else None
        rovers[str(rover)] = {
            "name": (truth_row or {}).get("name") or rover_label(rover),
            "arrived": state in DONE_STATES or rover == ctl.root,
            "faulty": rover in ctl.faulty,
            "fault": next(
                (e.detail for e in station.events if e.kind == "fault" and e.rover_id == rover),
                None,
            ),
            "lost": state == RoverState.LOST.value,
            "targets": rec.targets.get(rover, []),
            "states": rec.states.get(rover, []),
            "path_m": truth_row.get("path_m") if truth_row else None,
        }
    time_to_gather = None
    if rec.gathered_s is not None and rec.started_s is not None:
        time_to_gather = round(rec.gathered_s - rec.started_s, 2)
    collisions = None
    if truth is not None and truth.frame is not None:
        collisions = sum(int(r.get("collisions", 0)) for r in truth.frame["rovers"])
    return {
        "scenario": scenario,
        "seed": seed,
        "outcome": run_outcome(outcome, rovers),
        "left_behind": left_behind(rovers),
        "root": ctl.root,
        "time_to_gather_s": time_to_gather,
        "connectivity_held": truth.connectivity_held if truth else None,
        "tree_rebuilds": ctl.tree_rebuilds,
        "collisions": collisions,
        "max_commanded_speed_m_s": round(rec.max_speed_m_s, 4),
        "link": link_counts(station),
        "rovers": rovers,
    }
