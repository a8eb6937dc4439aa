"""Long runs (issue 9): `sim-60` for hours of simulated time, every process watched for leaks.

Why this exists: a station, its companions and the simulator that run for a field day must not
grow. This runs the 60-rover simulation as `gcs-rv demo` would (rv-sitl, four rv-companion
processes of 16 rovers, the station as `gcs-rv run --headless --stay`), all on loopback, for
`--hours` simulated hours at `--speedup`. The rendezvous finishes in the first minutes; the
fleet then idles, gathered: the station keeps commanding every rover (zero velocity at 5 Hz),
recording, and the companions keep scanning and flooding -- the steady state a long run is made
of. (`--stay` keeps the headless station until its `--timeout` instead of finishing.)

Each process runs under a thin wrapper (this file with `--child`) that starts the program's
own `__main__` and, on SIGUSR1, appends one JSON line to a stats file: its RSS, open file
descriptors (/proc/self/fd), threads and asyncio tasks (of every event loop it created).
Samples are taken every 10 simulated minutes (the station's clock, which follows the
simulator); the figures compare the end with the sample at 10 simulated minutes, side by side:
RSS within 10 %, tasks and open files not growing; and the MCAP log's size per simulated hour.

Run: .venv/bin/python bench/bench_long_run.py [--hours 2] [--speedup 20] [--out DIR]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import re
import runpy
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# -- the child side: a program under watch ------------------------------------------------

_LOOPS: list[asyncio.AbstractEventLoop] = []
_RECORDERS: list[Any] = []  # the station's MCAP recorders, to say how far behind each is


class _WatchedPolicy(asyncio.DefaultEventLoopPolicy):
    def new_event_loop(self) -> asyncio.AbstractEventLoop:
        loop = super().new_event_loop()
        _LOOPS.append(loop)
        return loop


def _rss_kb() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return -1


def _stats() -> dict[str, Any]:
    tasks = sum(len(asyncio.all_tasks(lp)) for lp in _LOOPS if not lp.is_closed())
    out: dict[str, Any] = {
        "wall_s": time.monotonic(),
        "rss_kb": _rss_kb(),
        "fds": len(os.listdir("/proc/self/fd")),
        "threads": threading.active_count(),
        "tasks": tasks,
        "cpu_s": sum(os.times()[:2]),  # user + system, every thread
    }
    for rec in _RECORDERS:
        h = rec.health()
        out |= {"log_written": h.written, "log_queued": h.queued, "log_dropped": h.dropped}
    return out


def _watch_recorders() -> None:
    """Every Recorder the program starts is remembered (their queue is a place to grow)."""
    from gcs_rv.log import recorder

    start = recorder.Recorder.start

    def watched_start(self: Any) -> Any:
        _RECORDERS.append(self)
        return start(self)

    recorder.Recorder.start = watched_start  # type: ignore[method-assign]


def child(stats_path: str, module: str, args: list[str]) -> None:
    """Run `python -m module args` here; SIGUSR1 appends a stats line to stats_path."""

    def dump(signum: int, frame: Any) -> None:
        with open(stats_path, "a") as f:
            f.write(json.dumps(_stats()) + "\n")

    asyncio.set_event_loop_policy(_WatchedPolicy())
    if module == "gcs_rv.cli":
        _watch_recorders()
    signal.signal(signal.SIGUSR1, dump)
    sys.argv = [module, *args]
    runpy.run_module(module, run_name="__main__", alter_sys=True)


# -- the parent side ----------------------------------------------------------------------


@dataclass
class Watched:
    name: str
    pid: int
    stats: Path
    samples: dict[float, dict[str, Any]] = field(default_factory=dict)


def _wrap(cmd: list[str], stats: Path) -> list[str]:
    assert cmd[1] == "-m", cmd
    return [cmd[0], str(Path(__file__).resolve()), "--child", str(stats), cmd[2], *cmd[3:]]


T_RE = re.compile(r"^t=\s*([0-9.]+)s")
GATHERED_RE = re.compile(r"([0-9.]+)s\s+phase gathered")


@dataclass
class StationLog:
    """Follows the headless station's output: its clock (progress lines) and the gathering."""

    path: Path
    offset: int = 0
    t_s: float | None = None
    gathered_s: float | None = None
    _partial: str = ""

    def poll(self) -> None:
        try:
            with self.path.open("rb") as f:
                f.seek(self.offset)
                data = f.read()
        except OSError:
            return
        self.offset += len(data)
        lines = (self._partial + data.decode(errors="replace")).split("\n")
        self._partial = lines.pop()
        for line in lines:
            if m := T_RE.match(line.strip()):
                self.t_s = float(m.group(1))
            elif self.gathered_s is None and (m := GATHERED_RE.search(line)):
                self.gathered_s = float(m.group(1))


def _sample(watched: list[Watched], t_s: float) -> None:
    for w in watched:
        w.stats.unlink(missing_ok=True)
        os.kill(w.pid, signal.SIGUSR1)
    end = time.monotonic() + 10.0
    for w in watched:
        while time.monotonic() < end and not (w.stats.exists() and w.stats.read_text()):
            time.sleep(0.05)
        lines = w.stats.read_text().splitlines() if w.stats.exists() else []
        if lines:
            w.samples[t_s] = json.loads(lines[-1])


def _args(scenario: str, base: int, speedup: float, rovers: int | None) -> argparse.Namespace:
    return argparse.Namespace(
        scenario=scenario,
        scenario_file=None,
        seed=0,
        speedup=speedup,
        port=base + 950,
        base_port=base,
        rovers=rovers,
        leader=None,
        no_position=False,
        vehicles=None,
        signing_key=None,
    )


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run(
    scenario: str,
    hours: float,
    speedup: float,
    out: Path,
    sample_every_s: float,
    fleet_size: int | None = None,
) -> dict[str, Any]:
    from gcs_rv.demo import Children, companion_commands, describe, sitl_command
    from tests.ports import sim_base

    out.mkdir(parents=True, exist_ok=True)
    base = sim_base(60, extra=(950, 951))
    args = _args(scenario, base, speedup, fleet_size)
    info = describe(args)
    rovers: list[int] = info["rovers"]
    end_s = hours * 3600.0
    log = out / "long.mcap"
    station = [
        sys.executable, "-m", "gcs_rv.cli", "run",
        "--connect", f"udpin:127.0.0.1:{args.port}",
        "--truth", f"udpin:127.0.0.1:{args.port + 1}",
        "--headless", "--start", "--expect", str(len(rovers)), "--stay",
        "--speedup", str(speedup), "--vehicle-clock", "--profile", info["profile"],
        "--root", str(info["leader"]),
        "--timeout", str(end_s + 600.0), "--fleet-timeout", "180",
        "--log", str(log), "--summary-json", str(out / "summary.json"),
    ]  # fmt: skip
    commands = {"rv-sitl": sitl_command(args, args.port + 1)}
    for i, cmd in enumerate(companion_commands(args, rovers, info["profile"])):
        commands[f"rv-companion-{i}"] = cmd
    commands["gcs-rv"] = station
    children = Children(out)
    watched: list[Watched] = []
    sizes: dict[float, int] = {}
    wall0 = time.monotonic()
    gathered_s: float | None = None
    signal.signal(signal.SIGTERM, _interrupt)
    station_log = StationLog(out / "gcs-rv.log")
    try:
        for name, cmd in commands.items():
            stats = out / f"{name}.stats"
            children.spawn(name, _wrap(cmd, stats))
            watched.append(Watched(name, children.procs[-1][1].pid, stats))
        next_s = sample_every_s
        last_print = 0.0
        while True:
            if children.dead():
                print(f"died: {children.dead()}; see {out}", flush=True)
                break
            station_log.poll()
            t, gathered_s = station_log.t_s, station_log.gathered_s
            if t is not None and t >= next_s:
                _sample(watched, next_s)
                sizes[next_s] = log.stat().st_size if log.exists() else 0
                partial = {"sizes": sizes, "processes": {w.name: w.samples for w in watched}}
                (out / "figures.partial.json").write_text(json.dumps(partial))
                if next_s >= end_s:
                    break
                next_s += sample_every_s
            if time.monotonic() - last_print > 60:
                last_print = time.monotonic()
                wall = time.monotonic() - wall0
                print(f"  wall {wall:6.0f} s  simulated {t or 0:7.0f} s", flush=True)
            time.sleep(0.5)
    except KeyboardInterrupt:
        print("interrupted: the figures so far", flush=True)
        t = station_log.t_s
        if t is not None and (not sizes or t > max(sizes)) and not children.dead():
            _sample(watched, t)  # one last sample, now
            sizes[t] = log.stat().st_size if log.exists() else 0
    finally:
        wall_s = time.monotonic() - wall0
        _stop_station_first(children, grace_s=600.0)
        children.stop(grace_s=10.0)
    return {
        "scenario": scenario,
        "hours": hours,
        "speedup": speedup,
        "wall_s": wall_s,
        "gathered_s": gathered_s,
        "sizes": sizes,
        "processes": {w.name: w.samples for w in watched},
    }


def _stop_station_first(children: Any, grace_s: float) -> None:
    """The station finishes its log (the queue, then the summary: minutes for GBs) while the
    fleet still runs, so that nothing it records is cut short by the others going away."""
    for name, proc, _ in children.procs:
        if name == "gcs-rv" and proc.poll() is None:
            t0 = time.monotonic()
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(grace_s)
                print(f"station finished its log in {time.monotonic() - t0:.0f} s", flush=True)
            except subprocess.TimeoutExpired:
                print(
                    f"station still writing after {grace_s:.0f} s: stopped with the rest",
                    flush=True,
                )


def report(result: dict[str, Any], first_s: float) -> list[str]:
    if not result["sizes"]:
        return ["no sample was taken"]
    end_s = max(result["sizes"])
    hours, speedup = result["hours"], result["speedup"]
    lines = [
        f"{result['scenario']}, {end_s / 3600:.2f} of {hours:g} simulated h at --speedup "
        f"{speedup:g}: {result['wall_s']:.0f} s wall ({end_s / result['wall_s']:.1f}x "
        f"real time); gathered at t = {result['gathered_s']} s, then idling",
        "",
        f"| process | RSS at {first_s / 60:.0f} min (MB) | RSS at end (MB) | end / start "
        f"| tasks | open files | threads |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, samples in result["processes"].items():
        a, b = samples.get(first_s), samples.get(end_s)
        if a is None or b is None:
            lines.append(f"| {name} | (no sample) | | | | | |")
            continue
        lines.append(
            f"| {name} | {a['rss_kb'] / 1024:.1f} | {b['rss_kb'] / 1024:.1f} "
            f"| {b['rss_kb'] / a['rss_kb']:.3f} | {a['tasks']} -> {b['tasks']} "
            f"| {a['fds']} -> {b['fds']} | {a['threads']} -> {b['threads']} |"
        )
    cpu = []
    for name, samples in result["processes"].items():
        a, b = samples.get(first_s), samples.get(end_s)
        if a and b and "cpu_s" in a and "cpu_s" in b and end_s > first_s:
            cpu.append((name, (b["cpu_s"] - a["cpu_s"]) / (end_s - first_s)))
    if cpu:
        lines.append("")
        lines.append(
            f"CPU s per simulated s, {first_s / 60:.0f} min to the end: "
            + ", ".join(f"{name} {v:.2f}" for name, v in cpu)
            + f"; all {sum(v for _, v in cpu):.2f} (this machine has {os.cpu_count()} cores)"
        )
    sizes = result["sizes"]
    hour = [s for s in sorted(sizes) if s >= 3600.0]
    lines.append("")
    if hour and end_s > hour[0]:
        per_h = (sizes[end_s] - sizes[hour[0]]) / ((end_s - hour[0]) / 3600.0)
        lines.append(
            f"log: {sizes[end_s] / 1e6:.0f} MB after {end_s / 3600:.1f} h; "
            f"{per_h / 1e6:.0f} MB per simulated hour (idle, from hour 1 to the end)"
        )
    first_h = (sizes.get(first_s, 0)) / (first_s / 3600.0)
    lines.append(f"log in the first {first_s / 60:.0f} min: {first_h / 1e6:.0f} MB per hour")
    lines.append("")
    lines.append("RSS (MB) every sample, per process:")
    for name, samples in result["processes"].items():
        row = " ".join(f"{s['rss_kb'] / 1024:.1f}" for _, s in sorted(samples.items()))
        lines.append(f"  {name:16s} {row}")
    for name, samples in result["processes"].items():
        if any("log_queued" in s for s in samples.values()):
            row = " ".join(
                f"{s.get('log_queued', '?')}/{s.get('log_dropped', '?')}"
                for _, s in sorted(samples.items())
            )
            lines.append(f"  {name} log records queued/dropped every sample: {row}")
    return lines


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--child"]:
        child(argv[1], argv[2], argv[3:])
        return 0
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="sim-60", help="rv-sitl scenario")
    p.add_argument("--rovers", type=int, default=None, help="fleet size for --scenario random")
    p.add_argument("--hours", type=float, default=2.0, help="simulated hours")
    p.add_argument("--speedup", type=float, default=20.0)
    p.add_argument("--sample-min", type=float, default=10.0, help="simulated minutes apart")
    p.add_argument("--out", type=Path, default=Path("runs/bench-long"))
    a = p.parse_args(argv)
    if a.hours <= 0 or a.speedup <= 0 or a.sample_min <= 0:
        print("bench_long_run: --hours, --speedup and --sample-min must be positive")
        return 2
    every_s = a.sample_min * 60.0
    result = run(a.scenario, a.hours, a.speedup, a.out, every_s, a.rovers)
    (a.out / "figures.json").write_text(json.dumps(result, indent=1))
    print("\n".join(report(result, every_s)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
