"""Valid frames with absurd values, through a real Link callback and Station: NaN and
infinite edge weights and yaws, a negative or NaN speed, adverts that list their origin or
repeat an edge, heartbeats from system ids 0 and 255. None of it reaches the core."""

from __future__ import annotations

import math
from typing import Any

from gcs_rv.link import PeerCodec
from tests.security.frames import Bench, dialect, raw_advert, sender

NAN, INF = math.nan, math.inf


def _send(bench: Bench, codec: PeerCodec, msgs: list[Any]) -> None:
    h = codec.pack(msgs[0])  # the sender's address: one per system id, as rovers have
    peer = (f"10.0.1.{h[5]}", 14550)
    bench.datagram(peer, h)
    for msg in msgs[1:]:
        bench.datagram(peer, codec.pack(msg))


async def test_no_flooded_edge_from_an_absurd_advert() -> None:
    bench = Bench()
    async with bench:
        companions = {r: sender(r) for r in (7, 8, 9, 10)}
        bad_adverts = [
            raw_advert(7, [(8, NAN)], seq=1),
            raw_advert(7, [(8, INF)], seq=2),
            raw_advert(7, [(8, -1.0)], seq=3),
            raw_advert(7, [(0, 1.0), (8, 1.0)], seq=4),
            raw_advert(7, [(7, 1.0), (8, 1.0)], seq=5),  # lists its own origin
            raw_advert(7, [(8, 1.0), (8, 1.0)], seq=6),  # the same edge twice
        ]
        for advert in bad_adverts:
            _send(bench, companions[7], [advert])
        _send(bench, companions[8], [raw_advert(8, [(7, 1.0)])])
        _send(bench, companions[9], [raw_advert(9, [(10, 2.5)])])
        _send(bench, companions[10], [raw_advert(10, [(9, 2.5)])])
        bench.step()
        flooded = bench.station.inbound.flooded.edge_weights()
        assert flooded == {(9, 10): 2.5}
        assert bench.rejected_by_reason() == {"bad_value": 4}
        drops = bench.station.inbound.drops
        assert (drops["lists_itself"], drops["bad_page"]) == (1, 1)


async def test_nan_yaw_and_speed_never_reach_the_core() -> None:
    d = dialect()
    bench = Bench()
    async with bench:
        autopilot = sender(2, 1)
        msgs = [d.MAVLink_heartbeat_message(10, 3, 1, 15, 4, 3)]
        for yaw in (NAN, INF, -INF):
            msgs.append(d.MAVLink_attitude_message(1000, 0.0, 0.0, yaw, 0.0, 0.0, 0.0))
        for speed in (NAN, INF, -1.0):
            msgs.append(d.MAVLink_vfr_hud_message(0.0, speed, 0, 0, 0.0, 0.0))
        _send(bench, autopilot, msgs)
        inputs = bench.station.inbound.rover(2)
        assert inputs.yaw_rad is None and inputs.ground_speed_m_s is None
        assert bench.station.inbound.drops["absurd_telemetry"] == 6
        _send(bench, autopilot, [d.MAVLink_attitude_message(1000, 0.0, 0.0, 0.5, 0, 0, 0)])
        assert bench.station.inbound.rover(2).yaw_rad == 0.5


async def test_heartbeats_from_system_ids_0_and_255_are_not_rovers() -> None:
    d = dialect()
    bench = Bench()
    async with bench:
        for system_id in (0, 255, 3):
            _send(bench, sender(system_id, 1), [d.MAVLink_heartbeat_message(10, 3, 1, 15, 4, 3)])
        assert sorted(bench.station.autopilots()) == [3]


async def test_obstacle_advice_only_from_the_rovers_own_companion() -> None:
    from gcs_rv.protocol import ObstacleState, encode_obstacle_state

    bench = Bench()
    async with bench:
        advice = encode_obstacle_state(
            ObstacleState(
                rover_id=3,
                t_s=1.0,
                safe=False,
                safe_bearing_rad=1.0,
                nearest_m=0.5,
                nearest_bearing_rad=0.0,
            )
        )
        _send(bench, sender(5), [advice])  # rover 5's companion speaking for rover 3
        assert bench.station.inbound.drops["wrong_source"] == 1
        assert bench.inputs.of("advice") == []
        _send(bench, sender(3), [advice])
        (taken,) = bench.inputs.of("advice")
        assert taken["rover_id"] == 3 and taken["safe"] is False
