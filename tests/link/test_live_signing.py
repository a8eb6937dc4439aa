"""Signing on loopback: signed traffic accepted, unsigned and wrongly signed rejected, counted."""

from __future__ import annotations

import pytest

from gcs_rv.link import Identity, Link, LinkConfig, SigningConfig, VehicleAppeared
from tests.link.helpers import rover_heartbeat
from tests.link.live import pair, until

KEY = SigningConfig.key_from_passphrase("field day")


@pytest.mark.parametrize("transport", ["udp", "tcp"])
async def test_signed_both_ways(transport: str) -> None:
    signing = SigningConfig(KEY)
    async with pair(transport, station_signing=signing, rover_signing=signing) as (st, rover):
        events = st.events()
        at_rover = rover.subscribe("HEARTBEAT")
        rover.send(rover_heartbeat())
        assert isinstance(await events.get(2.0), VehicleAppeared)
        st.send(rover_heartbeat())
        got = await at_rover.get(2.0)
        assert got.msg.get_signed()
        (counters,) = st.peer_counters().values()
        assert counters.frames_ok >= 1
        assert counters.rejected == 0


async def test_unsigned_and_wrongly_signed_peers_are_rejected_and_counted() -> None:
    policy = SigningConfig(KEY, allow_unsigned_systems=frozenset({9}))
    async with pair("udp", station_signing=policy) as (station, _):
        port = station.local_address[1] if station.local_address else 0
        wrong = SigningConfig(SigningConfig.key_from_passphrase("guess"))
        peers = {4: None, 5: wrong, 6: SigningConfig(KEY), 9: None}
        links = {}
        for sysid, signing in peers.items():
            cfg = LinkConfig(
                f"udpout:127.0.0.1:{port}",
                identity=Identity(sysid, 1, 10),
                signing=signing,
                heartbeat_period_s=None,
            )
            links[sysid] = Link.open(cfg)
        opened = {sysid: await cm.__aenter__() for sysid, cm in links.items()}
        try:
            for link in opened.values():
                for _ in range(3):
                    link.send(rover_heartbeat())
            await until(
                lambda: sum(c.bytes_in for c in station.peer_counters().values()) >= 4 * 3 * 21
            )
            await until(lambda: len(station.registry.keys()) == 2)
            assert sorted(station.registry.keys()) == [(6, 1), (9, 1)]
            by_system = {}
            for counters in station.peer_counters().values():
                by_system[
                    counters.frames_ok,
                    counters.bad_signature,
                    counters.unsigned_rejected,
                    counters.unsigned_accepted,
                ] = True
            assert set(by_system) == {(0, 0, 3, 0), (0, 3, 0, 0), (3, 0, 0, 0), (3, 0, 0, 3)}
        finally:
            for cm in links.values():
                await cm.__aexit__(None, None, None)
