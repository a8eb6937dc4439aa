"""The fleet tests (a whole simulated fleet of processes: simulator, companions, station) are
marked `fleet` from their `xdist_group("fleet")`, so that `make test` can run them one at a
time after the rest, with the machine to themselves: a fleet shares two cores with nothing."""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        for mark in item.iter_markers("xdist_group"):
            name = mark.kwargs.get("name", mark.args[0] if mark.args else None)
            if name == "fleet":
                item.add_marker(pytest.mark.fleet)
                break
