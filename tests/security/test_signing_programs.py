"""`--signing-key FILE` on each program, run as a subprocess against real UDP on 127.0.0.1:
rv-sitl's rovers and rv-companion sign everything they send, and gcs-rv rejects (and counts,
in its summary) what is not signed with its key."""

from __future__ import annotations

import asyncio
import contextlib
import json
import sys
from collections.abc import AsyncIterator
from pathlib import Path

from gcs_rv.link import Identity, Link, LinkConfig, Received, SigningConfig
from tests.link.helpers import rover_heartbeat
from tests.ports import sim_base

PASSPHRASE = "field day"
KEY = SigningConfig.key_from_passphrase(PASSPHRASE)


@contextlib.asynccontextmanager
async def _child(*argv: str) -> AsyncIterator[asyncio.subprocess.Process]:
    proc = await asyncio.create_subprocess_exec(
        sys.executable,
        "-m",
        *argv,
        stdout=asyncio.subprocess.DEVNULL,
        stderr=asyncio.subprocess.PIPE,
    )
    try:
        yield proc
    finally:
        if proc.returncode is None:
            proc.terminate()
            try:
                async with asyncio.timeout(10.0):
                    await proc.wait()
            except TimeoutError:
                proc.kill()
                await proc.wait()


def _key_file(tmp: Path) -> Path:
    path = tmp / "fleet.key"
    path.write_text(PASSPHRASE + "\n")
    return path


async def _signed_from(link: Link, component: int, n: int, timeout_s: float) -> list[Received]:
    beats = link.subscribe("HEARTBEAT", maxsize=10_000)
    got: list[Received] = []
    async with asyncio.timeout(timeout_s):
        while len({g.msg.get_srcSystem() for g in got}) < n:
            item = await beats.get(timeout_s)
            if item.msg.get_srcComponent() == component:
                got.append(item)
    return got


async def test_rv_sitl_and_rv_companion_sign_what_they_send(tmp_path: Path) -> None:
    key = _key_file(tmp_path)
    cfg = LinkConfig("udpin:127.0.0.1:0", signing=SigningConfig(KEY), heartbeat_period_s=None)
    async with Link.open(cfg) as station:
        address = station.local_address
        assert address is not None
        gcs = f"udpout:127.0.0.1:{address[1]}"
        base = sim_base()
        async with (
            _child(
                "sitl.cli",
                "--scenario",
                "paper-1",
                "--gcs",
                gcs,
                "--base-port",
                str(base),
                "--no-companions",
                "--speedup",
                "5",
                "--signing-key",
                str(key),
            ),
            _child(
                "companion.cli",
                "--sim",
                "--rover-id",
                "2",
                "--gcs",
                gcs,
                "--base-port",
                str(base),
                "--speedup",
                "5",
                "--signing-key",
                str(key),
            ),
        ):
            autopilots = await _signed_from(station, 1, 4, 30.0)
            companions = await _signed_from(station, 191, 1, 30.0)
        assert all(g.msg.get_signed() for g in autopilots + companions)
        assert {g.msg.get_srcSystem() for g in autopilots} == {1, 2, 3, 4}
        reasons: dict[str, int] = {}
        for counters in station.peer_counters().values():
            reasons.update(counters.rejected_by_reason())
        assert reasons == {}


async def test_gcs_rv_with_a_key_rejects_and_counts_what_is_not_signed(tmp_path: Path) -> None:
    key, summary = _key_file(tmp_path), tmp_path / "summary.json"
    port = sim_base() + 950
    argv = [
        "gcs_rv.cli",
        "run",
        "--connect",
        f"udpin:127.0.0.1:{port}",
        "--headless",
        "--no-log",
        "--fleet-timeout",
        "3",
        "--summary-json",
        str(summary),
        "--signing-key",
        str(key),
    ]
    async with _child(*argv) as proc:
        wrong = SigningConfig(SigningConfig.key_from_passphrase("guess"))
        links = [
            Link.open(
                LinkConfig(
                    f"udpout:127.0.0.1:{port}",
                    identity=Identity(r, 1, 10),
                    signing=s,
                    heartbeat_period_s=None,
                )
            )
            for r, s in ((2, SigningConfig(KEY)), (3, None), (4, wrong))
        ]
        async with contextlib.AsyncExitStack() as stack:
            rovers = [await stack.enter_async_context(link) for link in links]
            for _ in range(300):  # bounded: until the station has given up on the fleet
                if proc.returncode is not None:
                    break
                for rover in rovers:
                    rover.send(rover_heartbeat())
                await asyncio.sleep(0.1)
            async with asyncio.timeout(30.0):
                await proc.wait()
    assert proc.returncode == 1  # no fleet gathered: a summary all the same
    link = json.loads(summary.read_text())["link"]
    reasons = link["rejected_by_reason"]
    assert reasons["unsigned_rejected"] >= 1 and reasons["bad_signature"] >= 1
    assert set(reasons) == {"unsigned_rejected", "bad_signature"}
    assert link["frames_in"] >= 1  # rover 2's signed heartbeats
