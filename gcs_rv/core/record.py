"""What a run did, step by step, for its summary: per rover the distinct sequence of targets
and of hierarchy states, the fastest command sent, when the rendezvous started and gathered.
Pure: fed the core's step results; the station and the in-process simulator both keep one."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from gcs_rv.core.controller import StepResult
from gcs_rv.core.model import RoverState, VelocityCommand


@dataclass(slots=True)
class Record:
    """What the run did, for the summary: per rover, the targets and states in order."""

    targets: dict[int, list[int]] = field(default_factory=dict)
    states: dict[int, list[str]] = field(default_factory=dict)
    max_speed_m_s: float = 0.0
    started_s: float | None = None
    gathered_s: float | None = None
    # each rover's (target_id, state) in the last view noted: a view equal to it adds nothing
    _last: dict[int, tuple[int | None, RoverState]] = field(
        default_factory=dict, repr=False, compare=False
    )

    def note(self, result: StepResult) -> None:
        """Why `_last`: at 1000 rovers nearly every view repeats its rover's last one, and
        reading the two lists (two setdefaults and an enum's `.value` a view) was ~0.45 ms a
        tick; a repeated (target, state) is skipped on one dict read and one tuple compare
        (tests/core/test_record.py holds it equal to the plain note). The lists are this
        record's own: they only grow here."""
        last = self._last
        for v in result.views:
            rover, target, state = v.rover_id, v.target_id, v.state
            seen = (target, state)
            if last.get(rover) == seen:
                continue  # states[-1] is this state; targets[-1] this target, or it is None
            last[rover] = seen
            if target is not None:
                seq = self.targets.setdefault(rover, [])
                if not seq or seq[-1] != target:
                    seq.append(target)
            states = self.states.setdefault(rover, [])
            if not states or states[-1] != state.value:
                states.append(state.value)
        if result.gathered and self.gathered_s is None:
            self.gathered_s = result.t_s

    def note_sent(self, commands: Sequence[VelocityCommand]) -> None:
        """Commands sent at one tick: the fastest of the run is kept."""
        if commands:
            fastest = max(c.speed_m_s for c in commands)
            self.max_speed_m_s = max(self.max_speed_m_s, fastest)
