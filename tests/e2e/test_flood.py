"""A flood of bad frames at the station's UDP port during a real paper-1 run.

`gcs-rv demo --scenario paper-1 --headless` runs as in test_paper_demo; once the station is
listening, a sender on 127.0.0.1 sends it 100,000 hostile datagrams (random bytes, damaged
frames, absurd fields, unknown ids, neighbour lists that list their sender, heartbeats from
system ids 0 and 255), paced in bursts so that the kernel keeps them. The rendezvous must
come out as without the flood (Scenario 1: R2 -> R1 -> R0, R1 waits first), and the
summary's link counters must show the frames rejected, by reason.

No flood datagram decodes to a frame from a fleet system id (1-4): those are checked out
beforehand with the real codec, because a frame claiming a rover's id from another address
is an id conflict, which the station answers by trusting neither source (see
tests/security/test_id_conflict.py) -- a denial of service the flood is not about.
"""

from __future__ import annotations

import errno
import random
import socket
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from gcs_rv.link import PeerCodec
from tests.e2e.demo import ports, rover, run_demo
from tests.e2e.test_paper_demo import R0, R1, R2, R3, common
from tests.link.helpers import every_dialect_message, garbage, marked
from tests.security.frames import dialect, raw_page, sender

pytestmark = pytest.mark.xdist_group("fleet")

N_FRAMES = 100_000
# <= 2,500 datagrams a second, over 40 s or more; the run goes at speedup 10 (about 60 s of
# wall time) so that the whole flood lands within it. (At 5,000 a second on a quiet machine
# at speedup 20, R1 re-targeted back and forth: the station's loop falls behind.)
BURST, PAUSE_S = 50, 0.02
SPEEDUP = 10.0
FLEET = frozenset({1, 2, 3, 4})


def _flood(seed: int) -> tuple[list[bytes], int]:
    """(datagrams, how many of them the codec rejects or finds no frame in)."""
    rnd = random.Random(seed)
    tx, d = sender(77), dialect()
    valid = [tx.pack(m) for m in [*every_dialect_message(), *(marked(i) for i in range(8))]]
    hostile = [
        tx.pack(raw_page(77, [(77, 0, -5000)])),  # lists itself
        sender(78).pack(raw_page(78, [(3, 0, 10000)])),  # +100 dBm
        tx.pack(raw_page(77, [(0, 0, -5000)])),  # neighbour 0: bad_value
        sender(0, 1).pack(d.MAVLink_heartbeat_message(10, 3, 1, 15, 4, 3)),
        sender(255, 1).pack(d.MAVLink_heartbeat_message(10, 3, 1, 15, 4, 3)),
    ]
    check = PeerCodec(d, 255, 190, datagram=True)
    grams: list[bytes] = []
    while len(grams) < N_FRAMES:
        gram = rnd.choice(hostile) if rnd.random() < 0.1 else garbage(rnd, valid)
        if any(m.get_srcSystem() in FLEET for m in check.feed(gram)):
            continue  # would claim a rover's id: a conflict, not a flood (see above)
        grams.append(gram)
    return grams, check.counters.rejected


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind(("127.0.0.1", port))
        except OSError as exc:
            return exc.errno == errno.EADDRINUSE
    return False


def _send(port: int, grams: list[bytes], sent: list[int]) -> None:
    deadline = time.monotonic() + 120.0
    while not _listening(port):  # until the station has bound its port (bounded)
        if time.monotonic() > deadline:
            return
        time.sleep(0.05)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.connect(("127.0.0.1", port))
        for start in range(0, len(grams), BURST):
            for gram in grams[start : start + BURST]:
                try:
                    sock.send(gram)
                    sent[0] += 1
                except OSError:
                    pass  # ICMP refusals while the station restarts its socket: not ours
            time.sleep(PAUSE_S)


def test_a_flood_does_not_change_the_outcome_and_is_counted(tmp_path: Path) -> None:
    grams, rejected_at_most = _flood(seed=9)
    port, base = ports()
    sent = [0]
    flooder = threading.Thread(target=_send, args=(port, grams, sent), daemon=True)
    flooder.start()
    rc, s, out = run_demo(
        tmp_path, "paper-1", "--port", str(port), "--base-port", str(base), speedup=SPEEDUP
    )
    flooder.join(timeout=60.0)
    assert sent[0] == N_FRAMES, out[-2000:]
    common(rc, s, out)
    assert rover(s, R2)["targets"] == [R1, R0]
    assert rover(s, R3)["targets"] == [R0]
    assert rover(s, R1)["targets"] == [R0]
    states = rover(s, R1)["states"]
    assert states.index("waiting") < states.index("moving")
    for r in (R1, R2, R3):
        assert rover(s, r)["arrived"] and not rover(s, r)["faulty"]
    link: dict[str, Any] = s["link"]
    # much of the flood was read (a busy station's socket overflows: the kernel drops some)
    # and no more was rejected than the codec rejects offline: nothing of the fleet's
    assert 20_000 <= link["rejected"] <= rejected_at_most
    reasons = link["rejected_by_reason"]
    for reason in ("bad_crc", "truncated", "unknown_id", "bad_header", "bad_value"):
        assert reasons.get(reason, 0) > 0, reasons
    assert link["dropped_by_station"].get("lists_itself", 0) > 0
    assert link["dropped_by_station"].get("absurd_rssi", 0) > 0
