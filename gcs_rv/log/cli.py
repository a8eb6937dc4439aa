"""The log's commands for the gcs-rv CLI: `log check`, `replay` (TUI or --rerun), `report`.

    gcs-rv log check runs/x.mcap            # what it holds; a truncated one is recovered
    gcs-rv replay runs/x.mcap --speed 10    # the run as it happened (Textual)
    gcs-rv replay runs/x.mcap --rerun       # same inputs, fresh core: same decisions?
    gcs-rv report runs/x.mcap --out report/ # the paper's figures and summary.md

gcs_rv.cli calls `register(subparsers)` and `dispatch(args)` (None: not one of ours). Exit
codes: 0 ok (identical, complete); 1 different decisions or a damaged file (recovered);
2 bad usage or a file that cannot be read (one line on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from gcs_rv.log.reader import LogError
from gcs_rv.log.rerun import RerunError

COMMANDS = ("log", "replay", "report")


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from exc
    if not 1.0 <= value <= 100.0:
        raise argparse.ArgumentTypeError("speed must be between 1 and 100")
    return value


def register(subparsers: Any) -> None:
    """Add `log check`, `replay` and `report` to the gcs-rv parser's subcommands."""
    log = subparsers.add_parser("log", help="inspect run logs (MCAP)")
    log_sub = log.add_subparsers(dest="log_command", required=True)
    check = log_sub.add_parser(
        "check", help="what a log holds; rewrite a truncated one into a valid file"
    )
    check.add_argument("file", type=Path)
    check.add_argument(
        "--out", type=Path, default=None, help="where a recovered file goes (FILE.recovered.mcap)"
    )
    replay = subparsers.add_parser("replay", help="play a recorded run back, or rerun its core")
    replay.add_argument("file", type=Path)
    replay.add_argument(
        "--rerun",
        action="store_true",
        help="feed the recorded inputs to a fresh core and compare every decision",
    )
    replay.add_argument("--speed", type=_speed, default=1.0, help="playback speed, 1 to 100")
    report = subparsers.add_parser("report", help="figures (PNG) and summary.md of a run")
    report.add_argument("file", type=Path)
    report.add_argument("--out", type=Path, required=True, help="folder for the report")


def dispatch(args: argparse.Namespace) -> int | None:
    if getattr(args, "command", None) not in COMMANDS:
        return None
    try:
        if args.command == "log":
            return cmd_check(args.file, args.out)
        if args.command == "replay":
            return cmd_rerun(args.file) if args.rerun else cmd_replay(args.file, args.speed)
        return cmd_report(args.file, args.out)
    except (LogError, RerunError) as exc:
        text = " ".join(str(exc).split())
        named = text if str(args.file) in text else f"{args.file}: {text}"
        print(f"gcs-rv: {named}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"gcs-rv: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2


def _exists(path: Path) -> None:
    if path.is_dir():
        raise LogError(f"{path}: is a directory, not an MCAP file")
    if not path.is_file():
        raise LogError(f"{path}: no such file")


def cmd_check(path: Path, out: Path | None) -> int:
    _exists(path)
    from gcs_rv.log.check import check, describe
    from gcs_rv.log.progress import ProgressBar

    bar = ProgressBar("checking")
    try:
        result = check(path, out, bar)
    finally:
        bar.close()
    print("\n".join(describe(result, str(path))))
    return 0 if result.state.complete else 1


def cmd_rerun(path: Path) -> int:
    _exists(path)
    from gcs_rv.log.progress import ProgressBar
    from gcs_rv.log.rerun import rerun_log

    bar = ProgressBar("rerunning")
    try:
        result = rerun_log(path, progress=bar)
    finally:
        bar.close()
    if result.identical:
        print(f"identical: {result.decisions} decisions from {result.inputs} inputs")
        return 0
    print(f"DIFFERENT at {result.difference}")
    return 1


def cmd_replay(path: Path, speed: float) -> int:
    _exists(path)
    from gcs_rv.log.progress import ProgressBar
    from gcs_rv.log.replay_app import ReplayApp
    from gcs_rv.log.timeline import load

    bar = ProgressBar("loading")
    try:
        timeline = load(path, bar)
    finally:
        bar.close()
    if timeline.end_ns <= timeline.start_ns and not timeline.events:
        raise LogError(f"{path}: nothing to replay (no decisions, truth or events)")
    ReplayApp(timeline, speed=speed, title=path.name).run()
    return 0


def cmd_report(path: Path, out: Path) -> int:
    _exists(path)
    from gcs_rv.log.progress import ProgressBar
    from gcs_rv.log.report import write_report

    bar = ProgressBar("report")
    try:
        report = write_report(path, out, bar)
    finally:
        bar.close()
    for fig in report.figures:
        print(f"wrote {fig}")
    print(f"wrote {report.summary_md}")
    if report.state.truncated:
        print(f"note: {path} is truncated ({report.state.error}); the report covers what is there")
    return 0
