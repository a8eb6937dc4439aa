"""The topology agrees with its plain reference at fleet scale, tick by tick.

test_topology_reference.py draws small fleets at random; this one is a seeded fleet of 200
rovers creeping through a field (positions exist only here, to derive what the rovers sense,
as bench/bench_station_tick.py does), with RSSI noisy enough to cross both thresholds, ranges
known on some rovers only, groups of rovers falling silent for less than `stale_s`, between
`stale_s` and `lost_s`, and beyond `lost_s` (some still sending heartbeats), late and doubled
lists, malformed entries, and flooded edges. Half the rovers' lists reach the fast topology as
columns (`add_columns`), the other half as reports (which half changes every tick); the
reference gets reports.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_rv.core import links as link_store
from gcs_rv.core.model import Neighbour, NeighbourReport, ReportColumns
from gcs_rv.core.profile import SIM
from gcs_rv.core.topology import Topology, TopologyConfig
from tests.core import topology_reference as ref
from tests.core.test_topology_reference import same_change

N = 200
TICKS = 60
PERIOD_S = 0.1
CFG = TopologyConfig(
    sense_up_dbm=SIM.neighbour_up_dbm,
    sense_down_dbm=SIM.neighbour_up_dbm - 4.0,
    debounce_s=0.2,
    stale_s=1.0,
    lost_s=3.0,
)
# (first tick, last tick + 1, rovers, heartbeats meanwhile)
SILENT = [
    (10, 14, range(1, 11), False),
    (15, 30, range(11, 21), True),
    (5, 45, range(21, 31), False),
]


def lists_at(
    pos: np.ndarray, rng: np.random.Generator, first_id: int
) -> dict[int, list[Neighbour]]:
    diff = pos[None, :, :] - pos[:, None, :]  # [a, b] = b - a
    dist = np.hypot(diff[..., 0], diff[..., 1])
    np.fill_diagonal(dist, np.inf)
    bearing = np.arctan2(diff[..., 1], diff[..., 0])
    noise = rng.normal(0.0, 2.0, (N, N))
    out: dict[int, list[Neighbour]] = {}
    for a in range(N):
        seen = []
        for b in np.flatnonzero(dist[a] <= SIM.sensing_range_m).tolist():
            d = float(dist[a, b])
            rssi = SIM.rssi_at(d) + float(noise[a, b])
            range_m = d if a % 2 == 0 else None
            seen.append(
                Neighbour(b + first_id, float(bearing[a, b]), rssi, range_m, 0.5 + (b % 5) / 10)
            )
        rng.shuffle(seen)
        if rng.random() < 0.05:
            seen.append(Neighbour(a + first_id, 0.0, -50.0))  # itself
        if seen and rng.random() < 0.05:
            seen.append(Neighbour(seen[0].rover_id, math.nan, -50.0))  # malformed
        if seen and rng.random() < 0.03:
            seen.append(seen[-1])  # the same neighbour twice
        if len(seen) > 2 and rng.random() < 0.1:
            del seen[int(rng.integers(len(seen)))]  # left out of this one
        out[a + first_id] = seen
    return out


def feed(fast: Topology, plain: ref.Topology, report: NeighbourReport, as_report: bool) -> None:
    plain.add_report(report)
    if as_report:
        fast.add_report(report)
    else:
        fast.add_columns(ReportColumns.of(report))


@pytest.mark.parametrize(
    ("first_id", "grid"),
    [(1, True), (70_001, False)],  # ids past the lookup table; pairs hashed, not in a grid
)
def test_a_creeping_fleet_with_silences_agrees_with_the_reference(
    first_id: int, grid: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    if not grid:
        monkeypatch.setattr(link_store, "_GRID_MAX", 0)
    ids = first_id - 1
    rng = np.random.default_rng(7)
    side_m = math.sqrt((N - 1) * math.pi * SIM.sensing_range_m**2 / 6.0)  # mean degree ~6
    pos = rng.uniform(0.0, side_m, (N, 2))
    heading = rng.uniform(-math.pi, math.pi, N)
    fast = Topology(CFG)
    plain = ref.Topology(ref.TopologyConfig(**{k: getattr(CFG, k) for k in CFG.__slots__}))
    edges_seen = 0
    for tick in range(TICKS):
        now = tick * PERIOD_S
        heading += rng.normal(0.0, 0.3, N)
        pos += 0.5 * PERIOD_S * np.stack((np.cos(heading), np.sin(heading)), axis=1)
        np.clip(pos, 0.0, side_m, out=pos)
        silent = {r + ids for t0, t1, rs, _ in SILENT if t0 <= tick < t1 for r in rs}
        beating = {r + ids for t0, t1, rs, beats in SILENT if t0 <= tick < t1 and beats for r in rs}
        for rover, seen in lists_at(pos, rng, first_id).items():
            if rover in silent:
                continue
            late = 0.25 if rng.random() < 0.03 else 0.0
            by_report = (rover // 2 + tick) % 2 == 0  # either way, ranges known or not
            feed(fast, plain, NeighbourReport(rover, now - late, tuple(seen)), by_report)
            if rng.random() < 0.03:  # a second, newer list in the same tick
                feed(fast, plain, NeighbourReport(rover, now + 0.01, tuple(seen[1:])), by_report)
        for rover in sorted(beating):
            fast.note_alive(rover, now)
            plain.note_alive(rover, now)
        if tick % 10 == 3:
            flooded = {(r + ids, r + ids + 1): 2.5 for r in range(15, 25)}
            fast.set_forwarded(dict(flooded))
            plain.set_forwarded(dict(flooded))
        change, expected = fast.update(now), plain.update(now)
        assert same_change(change, expected), f"tick {tick}"
        assert sorted(fast.graph.nodes) == sorted(plain.graph.nodes), f"tick {tick}"
        assert sorted(fast.graph.edges(data="weight")) == sorted(
            plain.graph.edges(data="weight")
        ), f"tick {tick}"
        assert list(fast.graph.edges) == list(plain.graph.edges), f"tick {tick}: edge order"
        links = plain._link_states()
        assert fast._link_states() == links, f"tick {tick}"
        assert fast._heard_sets() == plain._heard_sets(), f"tick {tick}"
        for a, b in links:
            assert fast.sensed(a, b, now) == plain.sensed(a, b, now), f"tick {tick}: {a}->{b}"
        assert fast.coming_up() == _coming_up(plain), f"tick {tick}"
        edges_seen += len(change.edges_up)
    assert edges_seen > 300  # the field did have a topology, and it changed


def _coming_up(plain: ref.Topology) -> set[tuple[int, int]]:
    return {
        (min(a, b), max(a, b))
        for (a, b), link in plain._links.items()
        if link.state is ref._Sense.PENDING
        and plain.now_s - link.last_seen_t_s <= plain.config.stale_s
        and not plain.graph.has_edge(a, b)
    }
