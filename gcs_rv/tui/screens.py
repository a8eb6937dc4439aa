"""Modal screens of the TUI: help, a yes/no confirmation, the goal and the mode pickers."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Grid, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Label, OptionList, Static

HELP = """\
[b]gcs-rv[/b] — hierarchical rendezvous of rovers at a leader, without coordinates.

[b]s[/b]  start: GUIDED + arm every ready rover, then run Algorithm 1 (asks first)
[b]p[/b]  pause (every rover HOLD) / resume
[b]x[/b]  abort: emergency HOLD of every rover, the run ends
[b]l[/b]  make the selected rover the leader (the tree is re-rooted at once)
[b]g[/b]  goal: after gathering, drive the group (heading in deg, distance in m)
[b]a[/b] / [b]d[/b]  arm / disarm the selected rover;  [b]A[/b] / [b]D[/b]  all rovers
[b]m[/b] / [b]M[/b]  set the mode of the selected rover / of all rovers
[b]ctrl+p[/b]  command palette (the same actions);  [b]?[/b]  this help;  [b]q[/b]  quit

The table: link age and loss from heartbeats, the rover's mode and state in the hierarchy,
its target and parent in the tree, its children, the bearing and RSSI it senses to its
target, the speed last commanded. Positions are never used for control: the drawing shows
ground truth only when the simulator gives it.
"""

ROVER_MODES = ("GUIDED", "HOLD", "MANUAL", "LOITER", "RTL")


class HelpScreen(ModalScreen[None]):
    BINDINGS = [("escape,q,question_mark", "dismiss", "close")]

    def compose(self) -> ComposeResult:
        with Vertical(id="dialog"):
            yield Static(HELP)
            yield Button("Close", id="close")

    def on_button_pressed(self, _: Button.Pressed) -> None:
        self.dismiss(None)


class ConfirmScreen(ModalScreen[bool]):
    BINDINGS = [("escape,n", "no", "no"), ("y", "yes", "yes")]

    def __init__(self, question: str) -> None:
        super().__init__()
        self.question = question

    def compose(self) -> ComposeResult:
        with Grid(id="dialog"):
            yield Label(self.question, id="question")
            yield Button("Yes (y)", variant="warning", id="yes")
            yield Button("No (n)", variant="primary", id="no")

    def on_button_pressed(self, event: Button.Pressed) -> None:
        self.dismiss(event.button.id == "yes")

    def action_yes(self) -> None:
        self.dismiss(True)

    def action_no(self) -> None:
        self.dismiss(False)


class GoalScreen(ModalScreen[tuple[float, float] | None]):
    BINDINGS = [("escape", "cancel", "cancel")]

    def compose(self) -> ComposeResult:
        with Vertical(id="dialog"):
            yield Label(
                "Goal for the group: heading (deg, in the leader's yaw frame) and distance (m)"
            )
            yield Input(placeholder="heading deg, e.g. 90", id="heading")
            yield Input(placeholder="distance m, e.g. 5", id="distance")
            yield Label("", id="error")

    def on_input_submitted(self, _: Input.Submitted) -> None:
        try:
            heading = float(self.query_one("#heading", Input).value)
            distance = float(self.query_one("#distance", Input).value)
            if not distance > 0:
                raise ValueError
        except ValueError:
            self.query_one("#error", Label).update("a number of degrees and a positive distance")
            return
        self.dismiss((heading, distance))

    def action_cancel(self) -> None:
        self.dismiss(None)


class ModeScreen(ModalScreen[str | None]):
    BINDINGS = [("escape", "cancel", "cancel")]

    def __init__(self, who: str) -> None:
        super().__init__()
        self.who = who

    def compose(self) -> ComposeResult:
        with Vertical(id="dialog"):
            yield Label(f"Mode for {self.who}")
            yield OptionList(*ROVER_MODES)

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        self.dismiss(ROVER_MODES[event.option_index])

    def action_cancel(self) -> None:
        self.dismiss(None)
