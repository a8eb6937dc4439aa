"""The run's summary table, computed from its log: the fields of the station's summary JSON.

Why this exists: `gcs-rv report` must say what `gcs_rv.station.summary` said at the end of the
run (outcome, time to gather, tree rebuilds, fastest command, connectivity, collisions, and per
rover its targets and states in order), from the recording alone, so a report of an old run or
of a killed station has the same table. Pure: `ReportData` and the metadata in, a dict out.
"""

from __future__ import annotations

from typing import Any

from gcs_rv.core.model import DONE_STATES, RoverState, left_behind, run_outcome
from gcs_rv.log.report_data import ReportData


def outcome(data: ReportData) -> str:
    if any(e.get("kind") == "phase" and e.get("detail") == "aborted" for e in data.events):
        return "aborted"
    return "gathered" if data.gathered_s is not None else "timeout"


def _rover(data: ReportData, rover: int, final_states: dict[str, str]) -> dict[str, Any]:
    state = final_states.get(str(rover))
    truth = {int(r["id"]): r for r in (data.last_truth or {}).get("rovers", [])}.get(rover)
    return {
        "name": data.name(rover),
        "arrived": state in DONE_STATES or rover == data.root,
        "faulty": state == RoverState.FAULTY.value,
        "fault": next(
            (
                e.get("detail")
                for e in data.events
                if e.get("kind") == "fault" and e.get("rover_id") == rover
            ),
            None,
        ),
        "lost": state == RoverState.LOST.value,
        "targets": data.targets.get(rover, []),
        "states": data.states.get(rover, []),
        "path_m": truth.get("path_m") if truth else None,
    }


def summary(data: ReportData, metadata: dict[str, str]) -> dict[str, Any]:
    final_states: dict[str, str] = dict((data.final or {}).get("states", {}))
    rovers = sorted({int(k) for k in final_states} | set(data.states))
    time_to_gather = None
    if data.gathered_s is not None and data.started_s is not None:
        time_to_gather = round(data.gathered_s - data.started_s, 2)
    truth_after_start = [t for t, _, _ in data.truth_links if t >= (data.started_s or 0.0)]
    collisions = None
    if data.last_truth is not None:
        collisions = sum(int(r.get("collisions", 0)) for r in data.last_truth["rovers"])
    if data.sent_speed_max is not None:
        fastest = data.sent_speed_max
    else:
        fastest = max((v for pts in data.commanded.values() for _, v in pts), default=0.0)
    seed = metadata.get("seed")
    rows = {str(r): _rover(data, r, final_states) for r in rovers}
    return {
        "scenario": metadata.get("scenario"),
        "seed": int(seed) if seed not in (None, "", "None") else None,
        "outcome": run_outcome(outcome(data), rows),
        "left_behind": left_behind(rows),
        "root": data.root,
        "time_to_gather_s": time_to_gather,
        "connectivity_held": (not data.disconnected_at_s) if truth_after_start else None,
        "tree_rebuilds": data.rebuilds,
        "collisions": collisions,
        "max_commanded_speed_m_s": round(fastest, 4),
        "rovers": rows,
    }


def markdown(result: dict[str, Any], figures: list[str], source: str) -> str:
    """summary.md: the table of the run, per rover, and the figures."""
    lines = [f"# Run report: {source}", "", "| field | value |", "| --- | --- |"]
    for key, value in result.items():
        if key != "rovers":
            lines.append(f"| {key} | {'-' if value is None else value} |")
    lines += [
        "",
        "## Rovers",
        "",
        "| id | name | arrived | faulty | fault | lost | targets | states | path (m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for rover, row in result["rovers"].items():
        targets = " → ".join(str(t) for t in row["targets"]) or "-"
        states = " → ".join(row["states"]) or "-"
        path = "-" if row["path_m"] is None else f"{row['path_m']:.1f}"
        lines.append(
            f"| {rover} | {row['name']} | {row['arrived']} | {row['faulty']} "
            f"| {row['fault'] or '-'} | {row['lost']} "
            f"| {targets} | {states} | {path} |"
        )
    lines += ["", "## Figures", ""]
    lines += [f"![{name}]({name})" for name in figures]
    return "\n".join(lines) + "\n"
