"""The Textual ground station: the operator's screen over a running `Station`.

Attributes down: a timer moves the station's state into the widgets four times a second.
Messages up: keys and the command palette call the station's actions (start, pause, abort,
leader, goal, mode, arm); anything that moves rovers asks for confirmation first.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable

from textual import on, work
from textual.app import App, ComposeResult, SystemCommand
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import DataTable, Footer, Header, RichLog, Static, Tree

from gcs_rv.labels import rover_label
from gcs_rv.station.headless import HeadlessConfig, wait_for_fleet
from gcs_rv.station.station import DRIVING, Phase, Station, StationEvent
from gcs_rv.station.truth import TruthState
from gcs_rv.tui.screens import ConfirmScreen, GoalScreen, HelpScreen, ModeScreen
from gcs_rv.tui.widgets import COLUMNS, draw_topology, tree_lines, vehicle_rows

CSS = """
#top { height: 1fr; }
#vehicles { width: 3fr; }
#side { width: 2fr; }
#tree { height: 1fr; border: round $primary; }
#graph { height: 1fr; border: round $primary; }
#events { height: 10; border: round $primary; }
#status { height: 1; background: $boost; }
#dialog { padding: 1 2; width: 80; height: auto; border: thick $primary; background: $surface; }
ConfirmScreen #dialog { grid-size: 2; grid-gutter: 1 2; grid-rows: auto 3; }
ConfirmScreen #question { column-span: 2; }
ConfirmScreen, HelpScreen, GoalScreen, ModeScreen { align: center middle; }
"""


class GroundStation(App[str]):
    """Returns the outcome ("gathered", "aborted", "timeout") when it exits."""

    TITLE = "gcs-rv"
    CSS = CSS
    BINDINGS = [
        Binding("s", "start", "Start"),
        Binding("p", "pause", "Pause/resume"),
        Binding("x", "abort", "Abort (HOLD all)"),
        Binding("l", "leader", "Set leader"),
        Binding("g", "goal", "Goal"),
        Binding("a", "arm", "Arm"),
        Binding("d", "disarm", "Disarm"),
        Binding("A", "arm_all", "Arm all", show=False),
        Binding("D", "disarm_all", "Disarm all", show=False),
        Binding("m", "mode", "Mode"),
        Binding("M", "mode_all", "Mode all", show=False),
        Binding("question_mark", "help", "Help"),
        Binding("q", "quit_station", "Quit"),
    ]

    def __init__(
        self,
        station: Station,
        truth: TruthState | None = None,
        wall_clock: Callable[[], float] = time.monotonic,
        auto_start: HeadlessConfig | None = None,
    ) -> None:
        """`auto_start` (`gcs-rv run --start`): start by the headless run's rule, unasked."""
        super().__init__()
        self.station, self.truth, self._wall = station, truth, wall_clock
        self._events_shown = 0
        self._auto_start = auto_start

    # -- layout -----------------------------------------------------------------------------

    def compose(self) -> ComposeResult:
        yield Header()
        with Horizontal(id="top"):
            table: DataTable[object] = DataTable(id="vehicles", cursor_type="row")
            yield table
            with Vertical(id="side"):
                yield Tree("tree", id="tree")
                yield Static(id="graph")
        yield RichLog(id="events", markup=False, wrap=True)
        yield Static(id="status")
        yield Footer()

    def on_mount(self) -> None:
        # The widgets of the main screen, kept: a modal on top is the screen queries search.
        self.table: DataTable[object] = self.query_one("#vehicles", DataTable)
        self.tree_view: Tree[object] = self.query_one("#tree", Tree)
        self.graph_view = self.query_one("#graph", Static)
        self.event_log = self.query_one("#events", RichLog)
        self.status_bar = self.query_one("#status", Static)
        for name in COLUMNS:
            self.table.add_column(name, key=name)
        self.tree_view.border_title = "shortest-path tree"
        self.graph_view.border_title = "topology (tree edges bold)"
        self.event_log.border_title = "events"
        self.table.focus()
        self.set_interval(0.25, self.refresh_view)
        # After the first layout: the event log wraps lines to its width, so it must have one.
        self.call_after_refresh(self.refresh_view)
        if self._auto_start is not None:
            self._start_when_ready(self._auto_start)

    # -- attributes down ----------------------------------------------------------------------

    def refresh_view(self) -> None:
        self._refresh_table()
        self._refresh_tree()
        self._refresh_graph()
        self._refresh_events()
        self.status_bar.update(self.status_text())

    def _names(self) -> dict[int, str]:
        """The rovers' names from the simulator's ground truth, where there is one."""
        return self.truth.names() if self.truth is not None else self.station.names()

    def _refresh_table(self) -> None:
        table = self.table
        rows = vehicle_rows(self.station, self._wall(), self._names())
        keys = {str(k.value) for k in table.rows}
        for rover, cells in rows:
            key = str(rover)
            if key not in keys:
                table.add_row(*cells, key=key)
                continue
            for name, value in zip(COLUMNS, cells, strict=True):
                table.update_cell(key, name, value)

    def _refresh_tree(self) -> None:
        widget = self.tree_view
        kids = tree_lines(self.station)
        shape = repr(sorted(kids.items(), key=lambda kv: (kv[0] is not None, kv[0] or 0)))
        if getattr(widget, "_shape", None) == shape:
            return
        widget._shape = shape  # type: ignore[attr-defined]
        widget.clear()
        roots = kids.get(None, [])
        names = self._names()
        widget.root.set_label(f"leader {rover_label(roots[0], names)}" if roots else "no tree yet")

        def add(node: object, rover: int) -> None:
            for child in kids.get(rover, []):
                sub = node.add(rover_label(child, names), expand=True)  # type: ignore[attr-defined]
                add(sub, child)

        if roots:
            add(widget.root, roots[0])
        widget.root.expand_all()

    def _refresh_graph(self) -> None:
        widget = self.graph_view
        result = self.station.result
        positions = self.truth.positions() if self.truth is not None else None
        tree_parent = result.tree.parent if result else {}
        size = widget.content_region
        widget.update(
            draw_topology(
                self.station.controller.topology.graph,
                tree_parent,
                positions,
                size.width,
                size.height,
                self.station.controller.root,
                self._names(),
            )
        )

    def _refresh_events(self) -> None:
        """Write the events published since the last refresh (the newest, if very many)."""
        new = self.station.events_total - self._events_shown
        if new <= 0:
            return
        events = list(self.station.events)[-new:]
        names = self._names()
        for event in events:
            line = f"{event.t_s:8.1f}  {'! ' if event.warning else ''}{event.text(names)}"
            self.event_log.write(line)
        self._events_shown = self.station.events_total

    def status_text(self) -> str:
        st = self.station
        views = st.result.views if st.result else ()
        arrived = sum(v.state.value in ("arrived", "following") for v in views)
        total = sum(v.state.value not in ("root", "faulty", "lost") for v in views)
        started = st.record.started_s
        elapsed = st.now_s() - started if started is not None else 0.0
        aps = st.autopilots()
        lost = sum(v.lost for v in aps.values())
        leader = rover_label(st.controller.root, st.names())
        return (
            f" phase: {st.phase.value}   elapsed {elapsed:6.1f} s   gathered {arrived}/{total}"
            f"   leader {leader}   rovers {len(aps)} ({lost} lost)"
            f"   edges {st.controller.topology.graph.number_of_edges()}"
            + (f"   {note}" if (note := st.status_note()) else "")
        )

    # -- the selected rover -------------------------------------------------------------------

    def selected(self) -> int | None:
        table = self.table
        if table.row_count == 0:
            return None
        key = table.coordinate_to_cell_key(table.cursor_coordinate).row_key
        return int(str(key.value)) if key.value is not None else None

    # -- messages up: actions -----------------------------------------------------------------

    @work(exclusive=True, group="actions")
    async def action_start(self) -> None:
        st = self.station
        if st.phase in DRIVING:
            self.notify("already running")
            return
        ready = st.ready_rovers()
        if not ready:
            self.notify("no rover is ready yet (heartbeat and neighbour lists)", severity="warning")
            return
        question = f"Switch {len(ready)} rovers to GUIDED, arm them and start? {ready}"
        if await self.push_screen_wait(ConfirmScreen(question)):
            await st.start()

    @work(group="auto-start")
    async def _start_when_ready(self, cfg: HeadlessConfig) -> None:
        """Once the fleet is ready (`FleetGate`, as headless), start without asking: the
        operator asked on the command line. Pressing s first, or x, makes this a no-op."""
        self.notify(f"--start: the run starts once {cfg.expect or 'the'} rovers are ready")
        fleet = await wait_for_fleet(self.station, cfg, say=lambda text: self.notify(text.strip()))
        if self.station.phase not in (Phase.WAITING, Phase.READY):
            return  # started, paused or aborted by the operator meanwhile
        if not fleet:
            self.notify("--start: no rover is ready; press s when they are", severity="warning")
            return
        started = await self.station.start()
        leader = rover_label(self.station.controller.root, self._names())
        self.notify(f"started {len(started)} rovers in GUIDED, leader {leader}")

    @work(exclusive=True, group="actions")
    async def action_pause(self) -> None:
        if self.station.phase is Phase.PAUSED:
            await self.station.resume()
        elif self.station.phase in DRIVING:
            await self.station.pause()

    @work(exclusive=True, group="actions")
    async def action_abort(self) -> None:
        await self.station.abort()
        self.notify("aborted: every rover HOLD", severity="warning")

    def action_leader(self) -> None:
        rover = self.selected()
        if rover is not None:
            self.station.set_leader(rover)

    @work(exclusive=True, group="actions")
    async def action_goal(self) -> None:
        goal = await self.push_screen_wait(GoalScreen())
        if goal is not None:
            self.station.set_goal(*goal)

    @work(group="actions")
    async def _arm(self, rovers: list[int], arm: bool) -> None:
        await self.station.arm(rovers, arm)

    def action_arm(self) -> None:
        if (rover := self.selected()) is not None:
            self._arm([rover], True)

    def action_disarm(self) -> None:
        if (rover := self.selected()) is not None:
            self._arm([rover], False)

    def action_arm_all(self) -> None:
        self._arm(sorted(self.station.autopilots()), True)

    def action_disarm_all(self) -> None:
        self._arm(sorted(self.station.autopilots()), False)

    @work(exclusive=True, group="actions")
    async def _mode(self, rovers: list[int], who: str) -> None:
        mode = await self.push_screen_wait(ModeScreen(who))
        if mode is not None:
            await self.station.set_mode(rovers, mode)

    def action_mode(self) -> None:
        if (rover := self.selected()) is not None:
            self._mode([rover], rover_label(rover, self.station.names()))

    def action_mode_all(self) -> None:
        self._mode(sorted(self.station.autopilots()), "all rovers")

    def action_help(self) -> None:
        self.push_screen(HelpScreen())

    @work(exclusive=True, group="actions")
    async def action_quit_station(self) -> None:
        if self.station.moving and not await self.push_screen_wait(
            ConfirmScreen("Rovers are moving. Put every rover in HOLD and quit?")
        ):
            return
        if self.station.phase in DRIVING or self.station.phase is Phase.PAUSED:
            await self.station.finish(Phase.ABORTED)
        self.exit(self.outcome())

    def outcome(self) -> str:
        if self.station.record.gathered_s is not None:
            return "gathered"
        return "aborted" if self.station.phase is Phase.ABORTED else "timeout"

    def get_system_commands(self, screen: Screen[object]) -> Iterable[SystemCommand]:
        yield from super().get_system_commands(screen)
        actions: list[tuple[str, str, Callable[[], object]]] = [
            (
                "Start rendezvous",
                "GUIDED + arm every ready rover, run Algorithm 1",
                self.action_start,
            ),
            ("Pause / resume", "every rover HOLD, or back to GUIDED", self.action_pause),
            ("Abort", "emergency HOLD of every rover", self.action_abort),
            ("Set leader", "the selected rover becomes the root", self.action_leader),
            ("Goal", "drive the gathered group: heading and distance", self.action_goal),
            ("Arm selected", "arm the selected rover", self.action_arm),
            ("Disarm selected", "disarm the selected rover", self.action_disarm),
            ("Arm all", "arm every rover", self.action_arm_all),
            ("Disarm all", "disarm every rover", self.action_disarm_all),
            ("Mode of selected", "set the selected rover's mode", self.action_mode),
            ("Mode of all", "set every rover's mode", self.action_mode_all),
            ("Help", "keys and columns", self.action_help),
        ]
        for title, help_text, callback in actions:
            yield SystemCommand(title, help_text, callback)

    @on(DataTable.RowSelected)
    def _row_selected(self, _: DataTable.RowSelected) -> None:
        self.refresh_view()


def tui_app(
    station: Station, truth: TruthState | None, start: bool, expect: int | None
) -> GroundStation:
    """`start`: start by itself once `expect` rovers (or whatever settles) are ready; the
    operator's keys work as ever, before and after. The TUI waits for the fleet for ever."""
    auto = HeadlessConfig(expect=expect, fleet_timeout_s=math.inf) if start else None
    return GroundStation(station, truth, auto_start=auto)


async def run_tui(
    station: Station, truth: TruthState | None, start: bool = False, expect: int | None = None
) -> str:
    app = tui_app(station, truth, start, expect)
    station.on_event(lambda e: _wake(app, e))
    outcome = await app.run_async()
    return outcome or app.outcome()


def _wake(app: GroundStation, event: StationEvent) -> None:
    if event.warning and app.is_running:
        app.notify(event.text(app._names()), severity="warning", timeout=4)
