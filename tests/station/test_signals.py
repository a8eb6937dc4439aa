"""`gcs-rv run` stopped by SIGTERM or Ctrl-C (SIGINT), as `kill`, systemd or a terminal stop
it: one line on stderr, exit 1, and a finished log (summary and all) holding what it heard.
Before SIGTERM was handled, the process died on the spot and left an MCAP without summary."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from gcs_rv.protocol import load_dialect

pytestmark = pytest.mark.slow

D = load_dialect()


def _line_starting(proc: subprocess.Popen[str], prefix: str, timeout_s: float) -> bool:
    """True once a line of the process's stdout starts with `prefix`, False if none does
    within `timeout_s`. A thread reads the lines: select() on a buffered text pipe misses
    lines already read into the buffer."""
    assert proc.stdout is not None
    stdout, found = proc.stdout, threading.Event()

    def read() -> None:
        for line in stdout:
            if line.startswith(prefix):
                found.set()
                return

    threading.Thread(target=read, daemon=True).start()
    return found.wait(timeout_s)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_the_station_and_its_log_is_finished(
    sig: signal.Signals, tmp_path: Path
) -> None:
    port, log = _free_udp_port(), tmp_path / "run.mcap"
    cmd = [sys.executable, "-m", "gcs_rv.cli", "run", "--headless"]
    cmd += ["--connect", f"udpin:127.0.0.1:{port}", "--log", str(log)]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True
    )
    mav = D.MAVLink(None, srcSystem=7, srcComponent=1)
    beat = D.MAVLink_heartbeat_message(10, 3, 0, 0, 3, 3).pack(mav)
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rover:
            # listening once it says it waits for the fleet (the log is opened before the
            # link: heartbeats sent then are lost, as a loaded machine showed); the deadline
            # bounds the process's start (imports, the dialect), it is not a speed
            assert _line_starting(proc, "waiting for the fleet", 60.0), (
                "the station never said it was listening"
            )
            assert log.exists(), "the station never opened its log"
            for _ in range(20):  # 2 s of a rover's heartbeats at 10 Hz
                rover.sendto(beat, ("127.0.0.1", port))
                time.sleep(0.1)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30.0)
    finally:
        if proc.returncode is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, err
    lines = err.strip().splitlines()
    assert lines[-1].startswith("gcs-rv: stopped"), err
    assert "Traceback" not in err, err
    with log.open("rb") as f:
        summary = make_reader(f).get_summary()  # raises on a file without footer
    assert summary is not None and summary.statistics is not None
    topics = {ch.topic: ch.id for ch in summary.channels.values()}
    assert "/mavlink/in/HEARTBEAT" in topics, sorted(topics)
    beats = summary.statistics.channel_message_counts[topics["/mavlink/in/HEARTBEAT"]]
    assert beats >= 10
