"""Headless runs: wait for the fleet, start, print one progress line a second, finish.

The outcome is `gathered` (every reachable, non-faulty rover met the leader), `timeout` or
`aborted`; every rover is put in HOLD at the end either way.
"""

from __future__ import annotations

import asyncio
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

from gcs_rv.station.station import Phase, Station, StationEvent


@dataclass(frozen=True, slots=True)
class HeadlessConfig:
    start: bool = True
    expect: int | None = None  # start once this many rovers are ready (else: when it settles)
    settle_s: float = 3.0  # simulated seconds without a new rover before starting
    fleet_timeout_s: float = 60.0  # wall seconds to wait for the fleet (processes start in
    # wall time, whatever the speedup)
    timeout_s: float = 1800.0  # simulated seconds for the whole run
    progress_period_s: float = 1.0  # wall seconds between progress lines
    verbose: bool = False  # every event, not only the noteworthy ones


def progress_line(station: Station) -> str:
    result = station.result
    views = result.views if result else ()
    counts = Counter(v.state.value for v in views)
    arrived = counts.get("arrived", 0) + counts.get("following", 0)
    others = len([v for v in views if v.state.value not in ("root", "faulty", "lost")])
    parts = [f"t={station.now_s():7.1f}s", f"{station.phase.value}", f"gathered {arrived}/{others}"]
    parts += [f"{k} {n}" for k, n in sorted(counts.items()) if k not in ("arrived", "root")]
    g = station.controller.topology.graph
    parts.append(f"edges {g.number_of_edges()}")
    parts.append(f"rebuilds {station.controller.tree_rebuilds}")
    if note := station.status_note():
        parts.append(note)
    return "  ".join(parts)


NOTEWORTHY = frozenset(
    {
        "fault",
        "rover_lost",
        "encounter",
        "retargeted",
        "root_changed",
        "leader_lost",
        "gathered",
        "goal_started",
        "goal_reached",
        "command_refused",
        "phase",
        "hold",
        "leader",
        "recorder",
        "engaged",
        "streams_refused",
        "goal",
        "ekf_origin_set",
        "id_conflict",
        "id_conflict_resolved",
    }
)


def _say_event(
    say: Callable[[str], None], event: StationEvent, verbose: bool, names: dict[int, str]
) -> None:
    if verbose or event.kind in NOTEWORTHY:
        say(f"  {event.t_s:8.1f}s  {'! ' if event.warning else ''}{event.text(names)}")


def connected(station: Station, rovers: list[int]) -> bool:
    """Are all these rovers in the leader's component of G (the tree would span them)?"""
    result = station.result
    return result is not None and all(r in result.tree.members for r in rovers)


async def wait_for_fleet(station: Station, cfg: HeadlessConfig) -> list[int]:
    """The ready rovers, once the expected number is ready and G connects them to the leader
    (or, without `expect`, once the ready set has not changed for `settle_s`); at the fleet
    timeout, whatever is ready."""
    deadline = time.monotonic() + cfg.fleet_timeout_s
    seen: list[int] = []
    changed_at = station.now_s()
    while time.monotonic() < deadline:
        ready = station.ready_rovers()
        if ready != seen or not connected(station, ready):
            seen, changed_at = ready, station.now_s()
        enough = len(ready) >= cfg.expect if cfg.expect is not None else bool(ready)
        if enough and connected(station, ready) and station.now_s() - changed_at >= cfg.settle_s:
            return ready
        await station.sim_sleep(0.2)
    return seen


async def run_headless(
    station: Station,
    cfg: HeadlessConfig,
    say: Callable[[str], None] = print,
) -> str:
    """Returns the outcome; the caller builds the summary from the station."""
    station.on_event(lambda e: _say_event(say, e, cfg.verbose, station.names()))
    say(f"waiting for the fleet (expect {cfg.expect or 'any'}) ...")
    fleet = await wait_for_fleet(station, cfg)
    station.phase = Phase.READY if fleet else Phase.WAITING
    say(f"fleet: {len(fleet)} rovers ready {fleet}")
    if not fleet:
        return "timeout"
    if not cfg.start:
        say("not started (--start not given): watching only")
    else:
        started = await station.start()
        say(f"started {len(started)} rovers in GUIDED, leader R{station.controller.root}")
    t_end = station.now_s() + cfg.timeout_s
    next_line = time.monotonic()
    while station.now_s() < t_end:
        if station.phase in (Phase.DONE, Phase.ABORTED):
            break
        if time.monotonic() >= next_line:
            say(progress_line(station))
            next_line += cfg.progress_period_s
        await asyncio.sleep(0.05)
    say(progress_line(station))
    if station.phase is Phase.DONE:
        return "gathered"
    if station.phase is Phase.ABORTED:
        return "aborted"
    await station.finish(Phase.DONE)
    return "gathered" if station.record.gathered_s is not None else "timeout"
