"""The station ticks every 1 / control_rate_hz of station time: when the world lags (the
vehicle clock runs slower than wall time x --speedup) the ticks slow down with it, and a clock
that stands still still gets a tick every TICK_WAIT_PERIODS wall periods.

Paced by the wall clock, a world at a quarter of its pace got four ticks (and four rounds of
commands to every rover) per period of station time, which loaded a lagging machine further.
Real asyncio sleeps, a hand-driven station clock; the link is never opened."""

from __future__ import annotations

import asyncio
import time

import pytest

from gcs_rv.link import Link, LinkConfig
from gcs_rv.station.station import TICK_WAIT_PERIODS, Station, StationConfig

SPEEDUP = 10.0
RATE_HZ = 5.0  # station ticks per second of station time: a wall period of 20 ms


async def ticks_per_station_second(pace: float, wall_s: float = 1.5) -> tuple[float, float]:
    """(ticks per second of station time, ticks per wall period) with station time running
    at `pace` x wall time x SPEEDUP."""
    link = Link(LinkConfig("udpin:127.0.0.1:0"), time.monotonic, time.time)
    station = Station(link, StationConfig(root=1, speedup=SPEEDUP, control_rate_hz=RATE_HZ))
    t0 = time.monotonic()
    times: list[float] = []

    def now_s() -> float:
        return (time.monotonic() - t0) * SPEEDUP * pace

    def tick() -> None:
        times.append(now_s())

    station.now_s = now_s  # type: ignore[method-assign]
    station.tick = tick  # type: ignore[assignment,method-assign]
    task = asyncio.create_task(station._ticks())
    await asyncio.sleep(wall_s)
    task.cancel()
    with pytest.raises(asyncio.CancelledError):
        await task
    per_station_s = (len(times) - 1) / (times[-1] - times[0]) if pace > 0 else float("nan")
    per_wall_period = len(times) / (wall_s * RATE_HZ * SPEEDUP)
    return per_station_s, per_wall_period


@pytest.mark.parametrize("pace", [1.0, 0.25])
async def test_ticks_come_at_the_control_rate_of_station_time(pace: float) -> None:
    per_station_s, _ = await ticks_per_station_second(pace)
    # not more than the control rate (the wall-paced loop gave 4x at a quarter pace); fewer
    # on a loaded machine, whose sleeps run late, but never far fewer
    assert 0.4 * RATE_HZ <= per_station_s <= 1.25 * RATE_HZ


async def test_a_clock_that_stands_still_still_gets_ticks() -> None:
    _, per_wall_period = await ticks_per_station_second(0.0)
    assert 0.3 / TICK_WAIT_PERIODS <= per_wall_period <= 1.2 / TICK_WAIT_PERIODS
