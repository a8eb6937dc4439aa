"""`Record.note`, which skips a view repeating its rover's last (target, state), keeps exactly
the lists the plain note keeps (every view read, two setdefaults each), over random runs of
views: rovers coming and going, targets None and back, states flapping, gathered now and
then."""

from __future__ import annotations

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.controller import StepResult
from gcs_rv.core.model import RoverState, RoverView, VelocityCommand
from gcs_rv.core.record import Record
from gcs_rv.core.tree import shortest_path_tree

_TREE = shortest_path_tree(nx.Graph(), 1)


class PlainRecord:
    """The note as it read every view (the reference)."""

    def __init__(self) -> None:
        self.targets: dict[int, list[int]] = {}
        self.states: dict[int, list[str]] = {}
        self.gathered_s: float | None = None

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


views = st.lists(
    st.tuples(
        st.integers(1, 6),
        st.sampled_from(list(RoverState)),
        st.one_of(st.none(), st.integers(1, 4)),
    ),
    max_size=8,
)


@settings(max_examples=300, deadline=None)
@given(steps=st.lists(st.tuples(views, st.booleans()), max_size=25))
def test_note_equals_the_plain_note(
    steps: list[tuple[list[tuple[int, RoverState, int | None]], bool]],
) -> None:
    fast, plain = Record(), PlainRecord()
    for i, (rows, gathered) in enumerate(steps):
        vs = tuple(RoverView(r, s, t, None) for r, s, t in rows)
        result = StepResult(float(i), (), (), vs, _TREE, False, gathered)
        fast.note(result)
        plain.note(result)
        assert fast.targets == plain.targets
        assert fast.states == plain.states
        assert fast.gathered_s == plain.gathered_s


def test_a_target_given_again_after_none_is_not_repeated() -> None:
    rec = Record()
    for target in (2, None, 2, 3, None, 3, 2):
        view = RoverView(1, RoverState.MOVING, target, None)
        rec.note(StepResult(0.0, (), (), (view,), _TREE, False, False))
    assert rec.targets == {1: [2, 3, 2]}
    assert rec.states == {1: ["moving"]}


def test_the_fastest_command_sent_is_kept_across_ticks() -> None:
    rec = Record()
    rec.note_sent([])
    assert rec.max_speed_m_s == 0.0
    rec.note_sent([VelocityCommand(1, 0.3, 0.4), VelocityCommand(2, 0.1, 0.0)])
    rec.note_sent([VelocityCommand(1, 0.2, 0.0)])
    assert rec.max_speed_m_s == 0.5
