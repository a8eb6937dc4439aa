"""What a run did, step by step, for its summary: per rover the distinct sequence of targets
and of hierarchy states, the fastest command sent, when the rendezvous started and gathered.
Pure: fed the core's step results; the station and the in-process simulator both keep one."""

from __future__ import annotations

from dataclasses import dataclass, field

from gcs_rv.core.controller import StepResult


@dataclass(slots=True)
class Record:
    """What the run did, for the summary: per rover, the targets and states in order."""

    targets: dict[int, list[int]] = field(default_factory=dict)
    states: dict[int, list[str]] = field(default_factory=dict)
    max_speed_m_s: float = 0.0
    started_s: float | None = None
    gathered_s: float | None = None

    def note(self, result: StepResult) -> None:
        for v in result.views:
            if v.target_id is not None:
                seq = self.targets.setdefault(v.rover_id, [])
                if not seq or seq[-1] != v.target_id:
                    seq.append(v.target_id)
            states = self.states.setdefault(v.rover_id, [])
            if not states or states[-1] != v.state.value:
                states.append(v.state.value)
        if result.gathered and self.gathered_s is None:
            self.gathered_s = result.t_s
