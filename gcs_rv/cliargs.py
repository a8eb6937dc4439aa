"""The argument parser of every gcs-rv program: bad usage is one line, exit code 2.

Why this exists: argparse prints its whole usage block before an error, which for
rv-companion (a flag per setting) is forty lines in front of the one that matters. Every
program (gcs-rv, rv-sitl, rv-companion) builds its parser from `OneLineParser`, so a wrong
type, an unknown flag or a missing argument prints `prog: error: ...` alone; `--help` stays
full. Subparsers inherit the class (argparse makes them of the parent's type).
"""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn


class OneLineParser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        first = " ".join(message.split())
        sys.stderr.write(f"{self.prog}: error: {first}\n")
        raise SystemExit(2)
