"""Algorithm 2's radio with signing, over real UDP: adverts signed with the fleet's key are
flooded, copies of a held one are still skipped before decoding (signed frames too), and an
advert unsigned or signed with another key never reaches the companion's graph."""

from __future__ import annotations

import asyncio

from companion.radio import MeshRadio
from gcs_rv.link import Endpoint, EndpointKind, SigningConfig
from tests.link.live import until
from tests.security.frames import raw_advert
from tests.security.test_fuzz_companion import ME, _companion, _Now

KEY = SigningConfig.key_from_passphrase("field day")
WRONG = SigningConfig.key_from_passphrase("guess")
ANY_PORT = Endpoint(EndpointKind.UDP_IN, "127.0.0.1", 0)


async def test_signed_adverts_flood_and_others_do_not() -> None:
    now = _Now()
    comp, _ = _companion(now)
    rx = MeshRadio(
        ME,
        191,
        ANY_PORT,
        [],
        comp._on_radio_message,
        prefilter=comp._known_copy,
        signing=SigningConfig(KEY),
    )
    await rx.open()
    assert rx.local_address is not None
    to_rx = [Endpoint(EndpointKind.UDP_OUT, "127.0.0.1", rx.local_address[1])]
    senders = {
        (origin, name): MeshRadio(origin, 191, ANY_PORT, to_rx, lambda m: None, signing=signing)
        for origin, name, signing in (
            (3, "key", SigningConfig(KEY)),
            (4, "key", SigningConfig(KEY)),
            (5, "none", None),
            (6, "wrong", SigningConfig(WRONG)),
        )
    }
    try:
        for radio in senders.values():
            await radio.open()
        adverts = {3: [(4, 1.0)], 4: [(3, 1.0)], 5: [(6, 1.0)], 6: [(5, 1.0)]}
        for (origin, _), radio in senders.items():
            for _ in range(3):  # the same advert thrice: two copies to skip
                radio.send([raw_advert(origin, adverts[origin], seq=1)])
        await until(lambda: rx.datagrams_in >= 12)
        comp.flood_round(1)
        assert set(comp.flooder.edges) == {(3, 4)}
        counters = {
            c.counters.bad_signature + 10 * c.counters.unsigned_rejected for c in rx._rx.values()
        }
        assert counters == {0, 3, 30}  # the signed pair, the wrong key, the unsigned one
        assert comp.flooder.counters.copies_skipped == 4  # 2 copies each of 3's and 4's
    finally:
        for radio in senders.values():
            radio.close()
        rx.close()
        await asyncio.sleep(0)
