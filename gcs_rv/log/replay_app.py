"""`gcs-rv replay FILE`: a small Textual app that plays a recorded run back.

Why this exists: to see a run as it happened -- vehicles, the tree, the topology, the events --
at any speed from x1 to x100, paused, or at any instant. The app owns a `Player` (the replay
clock: pure, stepped with the wall time that passed) and, ten times a second, moves the
snapshot of the timeline at the player's time into its widgets (gcs_rv.log.views).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

from textual.app import App, ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical
from textual.widgets import DataTable, Footer, Header, Static

from gcs_rv.log.timeline import Timeline
from gcs_rv.log.views import (
    COLUMNS,
    event_text,
    status_line,
    topology_text,
    tree_text,
    vehicle_rows,
)

SPEEDS = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)

CSS = """
#top { height: 1fr; }
#vehicles { width: 3fr; }
#side { width: 2fr; }
#tree { height: 1fr; border: round $primary; }
#graph { height: 1fr; border: round $primary; }
#events { height: 12; border: round $primary; }
#status { height: 1; background: $boost; }
"""


@dataclass
class Player:
    """The replay clock in log nanoseconds: play/pause, speed, seek (pure)."""

    start_ns: int
    end_ns: int
    t_ns: int = 0
    speed: float = 1.0
    playing: bool = True

    def __post_init__(self) -> None:
        self.t_ns = self.start_ns

    def advance(self, wall_s: float) -> None:
        if self.playing:
            self.seek(self.t_ns + round(wall_s * self.speed * 1e9))
            if self.t_ns >= self.end_ns:
                self.playing = False

    def seek(self, t_ns: int) -> None:
        self.t_ns = min(max(t_ns, self.start_ns), self.end_ns)

    def faster(self, step: int = 1) -> None:
        i = min(range(len(SPEEDS)), key=lambda k: abs(SPEEDS[k] - self.speed))
        self.speed = SPEEDS[min(max(i + step, 0), len(SPEEDS) - 1)]


class ReplayApp(App[None]):
    TITLE = "gcs-rv replay"
    CSS = CSS
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("space", "play_pause", "Play/pause", priority=True),
        Binding("plus,equals_sign,up", "faster", "Faster", priority=True),
        Binding("minus,down", "slower", "Slower", priority=True),
        Binding("right", "seek(10)", "+10 s", priority=True),
        Binding("left", "seek(-10)", "-10 s", priority=True),
        Binding("shift+right,pagedown", "seek(60)", "+60 s", show=False, priority=True),
        Binding("shift+left,pageup", "seek(-60)", "-60 s", show=False, priority=True),
        Binding("home", "seek_to(0)", "Start", priority=True),
        Binding("end", "seek_to(1)", "End", priority=True),
        Binding("q", "quit", "Quit", priority=True),
    ]

    def __init__(
        self,
        timeline: Timeline,
        speed: float = 1.0,
        title: str = "",
        wall_clock: Callable[[], float] = time.monotonic,
        tick_s: float = 0.1,
    ) -> None:
        super().__init__()
        self.timeline = timeline
        self.player = Player(timeline.start_ns, timeline.end_ns, speed=speed)
        self._wall, self._tick_s = wall_clock, tick_s
        self._last_wall = wall_clock()
        self._shown: tuple[int, int] | None = None
        if title:
            self.sub_title = title

    def compose(self) -> ComposeResult:
        yield Header()
        with Horizontal(id="top"):
            table: DataTable[object] = DataTable(id="vehicles", cursor_type="row")
            yield table
            with Vertical(id="side"):
                yield Static(id="tree")
                yield Static(id="graph")
        yield Static(id="events")
        yield Static(id="status")
        yield Footer()

    def on_mount(self) -> None:
        table: DataTable[object] = self.query_one("#vehicles", DataTable)
        table.add_columns(*COLUMNS)
        self.query_one("#tree", Static).border_title = "tree"
        self.query_one("#graph", Static).border_title = "topology"
        self.query_one("#events", Static).border_title = "events"
        self.refresh_view()
        self.set_interval(self._tick_s, self._tick)

    def _tick(self) -> None:
        now = self._wall()
        self.player.advance(now - self._last_wall)
        self._last_wall = now
        self.refresh_view()

    def refresh_view(self) -> None:
        p = self.player
        status = self.query_one("#status", Static)
        status.update(
            status_line(p.t_ns / 1e9, p.start_ns / 1e9, p.end_ns / 1e9, p.speed, p.playing)
        )
        graph = self.query_one("#graph", Static)
        key = (p.t_ns, graph.size.width)
        if key == self._shown:
            return
        self._shown = key
        snap = self.timeline.at(p.t_ns)
        table: DataTable[object] = self.query_one("#vehicles", DataTable)
        table.clear()
        for row in vehicle_rows(snap):
            table.add_row(*row)
        self.query_one("#tree", Static).update(tree_text(snap))
        size = graph.content_size
        graph.update(topology_text(snap, size.width, size.height))
        self.query_one("#events", Static).update(event_text(snap, lines=10))

    def action_play_pause(self) -> None:
        self.player.playing = not self.player.playing
        if self.player.playing and self.player.t_ns >= self.player.end_ns:
            self.player.seek(self.player.start_ns)
        self.refresh_view()

    def action_faster(self) -> None:
        self.player.faster(1)
        self.refresh_view()

    def action_slower(self) -> None:
        self.player.faster(-1)
        self.refresh_view()

    def action_seek(self, seconds: float) -> None:
        self.player.seek(self.player.t_ns + round(seconds * 1e9))
        self.refresh_view()

    def action_seek_to(self, fraction: float) -> None:
        p = self.player
        p.seek(p.start_ns + round((p.end_ns - p.start_ns) * fraction))
        self.refresh_view()
