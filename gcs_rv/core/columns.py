"""Frozen, slotted dataclasses built a column at a time, without their generated `__init__`.

Why this exists: a frozen dataclass's `__init__` stores each field through
`object.__setattr__`, about 0.7 us for a five-field value here, and at 1000 rovers the
controller builds a thousand `Neighbour`s and a thousand `RoverView`s every tick. `build_many`
makes the objects with `object.__new__` and stores each field, a column at a time, through
its slot's own descriptor -- the very store `__init__` ends in -- for about half the cost.

Only for classes whose `__init__` does nothing else: a frozen dataclass with slots, every field
an init field, no `__post_init__`; every field is given (no defaults are filled in). Checked
once per class. tests/core/test_columns.py holds the result equal to the constructor's.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

T = TypeVar("T")

_setters: dict[type, tuple[Callable[[Any, Any], None], ...]] = {}


def build_many(cls: type[T], *columns: Sequence[Any]) -> list[T]:
    """`[cls(*row) for row in zip(*columns)]`, the columns one per field, in field order."""
    setters = _setters.get(cls) or _check(cls)
    if len(columns) != len(setters):
        raise TypeError(f"{cls.__name__} takes {len(setters)} columns, not {len(columns)}")
    n = len(columns[0]) if columns else 0
    if any(len(c) != n for c in columns):
        raise ValueError("the columns must have one length")
    new = object.__new__
    objs = [new(cls) for _ in range(n)]
    for setter, column in zip(setters, columns, strict=True):
        deque(map(setter, objs, column), 0)
    return objs


def _check(cls: type) -> tuple[Callable[[Any, Any], None], ...]:
    params = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen:
        raise TypeError(f"{cls.__name__} is not a frozen dataclass")
    fields = dataclasses.fields(cls)
    names = tuple(f.name for f in fields)
    if getattr(cls, "__slots__", None) != names or not all(f.init for f in fields):
        raise TypeError(f"{cls.__name__} must have slots and only init fields")
    if hasattr(cls, "__post_init__"):
        raise TypeError(f"{cls.__name__} has a __post_init__")
    setters = tuple(getattr(cls, name).__set__ for name in names)
    _setters[cls] = setters
    return setters
