"""`build_many` makes what the constructor makes, field for field, and refuses a class whose
`__init__` does more than store its fields."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcs_rv.core.columns import build_many
from gcs_rv.core.model import Neighbour, RoverState, RoverView, VelocityCommand

floats = st.floats(allow_nan=True, allow_infinity=True)
ids = st.integers(1, 250)


def same(a: list[object], b: list[object]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert type(x) is type(y)
        for name in type(x).__slots__:  # type: ignore[attr-defined]
            assert repr(getattr(x, name)) == repr(getattr(y, name))
        if all(not (isinstance(v, float) and math.isnan(v)) for v in _values(x)):
            assert x == y and hash(x) == hash(y)


def _values(x: object) -> list[object]:
    return [getattr(x, n) for n in type(x).__slots__]  # type: ignore[attr-defined]


@given(st.lists(st.tuples(ids, floats, floats, st.none() | floats, floats), max_size=40))
def test_neighbours_equal_the_constructors(
    rows: list[tuple[int, float, float, float | None, float]],
) -> None:
    columns = [list(c) for c in zip(*rows, strict=True)] if rows else [[]] * 5
    same(build_many(Neighbour, *columns), [Neighbour(*r) for r in rows])


@given(
    st.lists(
        st.tuples(
            ids,
            st.sampled_from(list(RoverState)),
            st.none() | ids,
            st.none() | ids,
            st.lists(ids, max_size=4).map(tuple),
        ),
        max_size=40,
    )
)
def test_views_and_commands_equal_the_constructors(
    rows: list[tuple[int, RoverState, int | None, int | None, tuple[int, ...]]],
) -> None:
    columns = [list(c) for c in zip(*rows, strict=True)] if rows else [[]] * 5
    same(build_many(RoverView, *columns), [RoverView(*r) for r in rows])
    cmds = [(r[0], float(r[0]), -1.5, bool(r[0] % 2)) for r in rows]
    cmd_columns = [list(c) for c in zip(*cmds, strict=True)] if cmds else [[]] * 4
    same(build_many(VelocityCommand, *cmd_columns), [VelocityCommand(*c) for c in cmds])


@dataclass(frozen=True, slots=True)
class _Checked:
    x: float

    def __post_init__(self) -> None:
        if self.x < 0:
            raise ValueError("x < 0")


@dataclass(slots=True)
class _Mutable:
    x: float


@dataclass(frozen=True)
class _NoSlots:
    x: float


@pytest.mark.parametrize("cls", [_Checked, _Mutable, _NoSlots, int])
def test_a_class_whose_init_does_more_is_refused(cls: type) -> None:
    with pytest.raises(TypeError):
        build_many(cls, [1.0])


def test_columns_must_match_the_fields() -> None:
    with pytest.raises(TypeError):
        build_many(VelocityCommand, [1], [0.0], [0.0])  # no avoiding_obstacle column
    with pytest.raises(ValueError, match="one length"):
        build_many(VelocityCommand, [1, 2], [0.0], [0.0], [False])
