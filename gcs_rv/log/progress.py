"""A progress bar on stderr for reading a log, shown only once the work has taken a second.

Why this exists: a report or rerun of a long run reads a large file; a short one should print
nothing. Called as `progress(done, total)` by the reader (bytes of the file), it draws one
line at most ten times a second and ends it with a newline on `close()`. On stderr that is not
a terminal (a CI log, a file) it redraws nothing: one line at `close()` says how long it took.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO


class ProgressBar:
    def __init__(
        self,
        label: str,
        stream: TextIO | None = None,
        delay_s: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
        width: int = 30,
    ) -> None:
        self.label, self._stream, self._clock, self._width = label, stream, clock, width
        self._t0 = clock()
        self._delay_s = delay_s
        self._next_draw = self._t0 + delay_s
        self.drawn = False
        self._redraw = stream is not None or sys.stderr.isatty()
        self._last = (0, 0)

    def __call__(self, done: int, total: int) -> None:
        now = self._clock()
        self._last = (done, total)
        if now < self._next_draw:
            return
        if not self._redraw:
            self.drawn = True
            return
        self._next_draw = now + 0.1
        frac = min(done / total, 1.0) if total > 0 else 0.0
        bar = "#" * round(frac * self._width)
        stream = self._stream or sys.stderr
        stream.write(
            f"\r{self.label} [{bar:<{self._width}}] {frac:4.0%} "
            f"{done / 1e6:.1f}/{total / 1e6:.1f} MB {now - self._t0:.0f} s"
        )
        stream.flush()
        self.drawn = True

    def close(self) -> None:
        if self.drawn and not self._redraw:
            done = self._last[0]
            took_s = self._clock() - self._t0
            sys.stderr.write(f"{self.label}: {done / 1e6:.1f} MB in {took_s:.0f} s\n")
        elif self.drawn:
            (self._stream or sys.stderr).write("\n")
