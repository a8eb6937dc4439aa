"""The paper's field scenarios end to end: `gcs-rv demo --headless` starts rv-sitl, one
rv-companion per rover and the station on loopback, as separate processes; the outcome the
paper reports (Sec. 5.4) is asserted from the run's summary. With `--no-position` the
simulator withholds every position message, and the outcome must not change.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from tests.e2e.demo import assert_gathered, rover, run_demo

R0, R1, R2, R3 = 1, 2, 3, 4
S_M = 0.2
POSITION = [pytest.param((), id="positions"), pytest.param(("--no-position",), id="no-position")]

# One fleet (simulator, companions, station) at a time: two on a 2-core machine starve both.
pytestmark = pytest.mark.xdist_group("fleet")


def common(rc: int, summary: dict[str, Any], out: str) -> None:
    assert_gathered(rc, summary, out, R0, S_M)


@pytest.mark.parametrize("flags", POSITION)
def test_scenario_1_r2_meets_r1_then_both_go_to_r0(tmp_path: Path, flags: tuple[str, ...]) -> None:
    rc, s, out = run_demo(tmp_path, "paper-1", *flags)
    common(rc, s, out)
    assert rover(s, R2)["targets"] == [R1, R0]
    assert rover(s, R3)["targets"] == [R0]
    assert rover(s, R1)["targets"] == [R0]
    states = rover(s, R1)["states"]
    assert states.index("waiting") < states.index("moving")  # R1 waits for R2 first
    for r in (R1, R2, R3):
        assert rover(s, r)["arrived"] and not rover(s, r)["faulty"]


@pytest.mark.parametrize("flags", POSITION)
def test_scenario_2_r1_mobility_fault_is_excluded(tmp_path: Path, flags: tuple[str, ...]) -> None:
    rc, s, out = run_demo(tmp_path, "paper-2", *flags)
    common(rc, s, out)
    assert rover(s, R1)["faulty"] and not rover(s, R1)["arrived"]
    assert rover(s, R2)["targets"][0] == R1
    assert rover(s, R2)["targets"][-1] == R0
    assert R1 not in rover(s, R3)["targets"]
    for r in (R2, R3):
        assert rover(s, r)["arrived"] and not rover(s, r)["faulty"]


@pytest.mark.parametrize("flags", POSITION)
def test_scenario_3_r1_off_r2_reparents_to_r3_which_waits(
    tmp_path: Path, flags: tuple[str, ...]
) -> None:
    rc, s, out = run_demo(tmp_path, "paper-3", *flags)
    common(rc, s, out)
    assert rover(s, R1)["lost"]
    assert rover(s, R2)["targets"] == [R1, R3, R0]
    r3 = rover(s, R3)["states"]
    assert r3[0] == "moving" and "waiting" in r3[1:]  # R3 set off, then stopped for R2
    for r in (R2, R3):
        assert rover(s, r)["arrived"] and not rover(s, r)["faulty"]


def test_the_run_is_recorded_whole(tmp_path: Path) -> None:
    """Issue 7's check on a real simulated run: every channel reads back with the mcap
    reader, every JSON message validates against its channel's schema, and the MAVLink
    messages recorded are those the link layer counted."""
    from mcap.reader import make_reader

    rc, s, out = run_demo(tmp_path, "paper-1", "--timeout", "60")
    assert rc == 1, out[-2000:]  # 60 simulated seconds: not gathered, but recorded
    assert s["outcome"] == "timeout"
    counts: dict[str, int] = {}
    validators: dict[int, Any] = {}
    with (tmp_path / "run.mcap").open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.message_encoding != "json" or schema is None:
                continue
            if schema.id not in validators:
                validators[schema.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
            validators[schema.id].validate(json.loads(message.data))
    assert len(validators) >= 10  # one schema per MAVLink type seen, and the station's own
    received = sum(n for t, n in counts.items() if t.startswith("/mavlink/in/"))
    assert received == counts["/mavlink/raw/in"] == s["link"]["frames_in"]
    assert counts["/mavlink/raw/out"] == sum(
        n for t, n in counts.items() if t.startswith("/mavlink/out/")
    )
    for topic in ("/core/input", "/core/decision", "/station/events", "/truth/frame"):
        assert counts.get(topic, 0) > 0, topic
