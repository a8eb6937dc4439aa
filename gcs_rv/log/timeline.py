"""A run as a seekable timeline: what the station knew and what was true at any instant.

Why this exists: the replay shows a run as it happened and lets the operator seek anywhere,
so it needs, for any time t, the latest decision (tree, states, targets, commands), the graph
the tree was built on, the latest ground-truth frame and the events so far. Loading keeps
each message's bytes with its time (no JSON decoded), and `at(t)` decodes only the few
messages it shows; a 60-rover, 10-minute run loads in seconds and seeks at once. Pure
except `load`, which reads the file.
"""

from __future__ import annotations

import bisect
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from gcs_rv.log import topics
from gcs_rv.log.reader import LogReader, LogState, Progress

SHOWN = (topics.CORE_DECISION, topics.TOPOLOGY, topics.TRUTH_FRAME)


@dataclass(slots=True)
class _Series:
    times: list[int] = field(default_factory=list)
    data: list[bytes] = field(default_factory=list)
    _cache: tuple[int, Any] | None = None

    def add(self, t_ns: int, data: bytes) -> None:
        if self.times and t_ns < self.times[-1]:  # keep sorted (recorded order is nearly so)
            i = bisect.bisect_right(self.times, t_ns)
            self.times.insert(i, t_ns)
            self.data.insert(i, data)
        else:
            self.times.append(t_ns)
            self.data.append(data)

    def latest(self, t_ns: int) -> Any:
        i = bisect.bisect_right(self.times, t_ns) - 1
        if i < 0:
            return None
        if self._cache is None or self._cache[0] != i:
            self._cache = (i, json.loads(self.data[i]))
        return self._cache[1]


@dataclass(frozen=True, slots=True)
class Snapshot:
    t_ns: int
    decision: dict[str, Any] | None
    topology: dict[str, Any] | None
    truth: dict[str, Any] | None
    events: list[dict[str, Any]]  # the latest few, oldest first

    @property
    def t_s(self) -> float:
        return self.t_ns / 1e9


@dataclass
class Timeline:
    series: dict[str, _Series] = field(default_factory=lambda: {t: _Series() for t in SHOWN})
    events: list[tuple[int, dict[str, Any]]] = field(default_factory=list)
    event_times: list[int] = field(default_factory=list)
    metadata: dict[str, str] = field(default_factory=dict)
    state: LogState | None = None

    def add(self, topic: str, t_ns: int, data: bytes) -> None:
        if topic == topics.EVENT:
            i = bisect.bisect_right(self.event_times, t_ns)
            self.event_times.insert(i, t_ns)
            self.events.insert(i, (t_ns, json.loads(data)))
        else:
            self.series[topic].add(t_ns, data)

    @property
    def start_ns(self) -> int:
        firsts = [s.times[0] for s in self.series.values() if s.times]
        firsts += [self.events[0][0]] if self.events else []
        return min(firsts, default=0)

    @property
    def end_ns(self) -> int:
        lasts = [s.times[-1] for s in self.series.values() if s.times]
        lasts += [self.events[-1][0]] if self.events else []
        return max(lasts, default=0)

    def at(self, t_ns: int, n_events: int = 50) -> Snapshot:
        k = bisect.bisect_right(self.event_times, t_ns)
        return Snapshot(
            t_ns,
            self.series[topics.CORE_DECISION].latest(t_ns),
            self.series[topics.TOPOLOGY].latest(t_ns),
            self.series[topics.TRUTH_FRAME].latest(t_ns),
            [e for _, e in self.events[max(k - n_events, 0) : k]],
        )


def load(source: str | Path | IO[bytes], progress: Progress | None = None) -> Timeline:
    timeline = Timeline()
    with LogReader(source, progress) as reader:
        for msg in reader.messages({*SHOWN, topics.EVENT}):
            timeline.add(msg.topic, msg.log_time_ns, msg.data)
        timeline.metadata = reader.state.metadata.get(topics.METADATA_NAME, {})
        timeline.state = reader.state
    return timeline
