"""A text progress bar on stderr, with an ETA: silent unless the stream is a terminal (or forced)."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import IO

PROGRESS_MIN_INTERVAL_S = 0.25
"""Shortest time between two redraws of the progress bar [s] (at most 4 updates per second)."""
PROGRESS_BAR_WIDTH = 30
"""Width of the bar in characters."""


class ProgressBar:
    """Text progress bar on stderr: ``progress(fraction)`` with fraction in [0, 1].

    Redraws at most once per ``min_interval_s`` (and always at 100 %). Silent when ``quiet``, or when the stream
    is not a terminal unless ``force``. Use as a context manager or call :meth:`close` to end the line.

    Args:
        label: text before the bar.
        quiet: never print.
        force: print even when the stream is not a terminal (CI logs, tests).
        stream: where to write (default ``sys.stderr``).
        min_interval_s: shortest time between redraws [s].
        width: bar width [characters].
        clock: monotonic clock [s] (injectable for tests).
    """

    def __init__(self, label: str = "", *, quiet: bool = False, force: bool = False, stream: IO[str] | None = None,
                 min_interval_s: float = PROGRESS_MIN_INTERVAL_S, width: int = PROGRESS_BAR_WIDTH,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not (math.isfinite(min_interval_s) and min_interval_s >= 0.0):
            raise ValueError(f"min_interval_s must be >= 0 s, got {min_interval_s!r}")
        if width < 1:
            raise ValueError(f"width must be >= 1 character, got {width!r}")
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = not quiet and (force or bool(isatty and isatty()))
        self.min_interval_s = min_interval_s
        self.width = width
        self.clock = clock
        self._start = clock()
        self._last_draw: float | None = None
        self._last_fraction = 0.0
        self._drawn = False
        self._done = False
        self._last_length = 0

    def __call__(self, fraction: float) -> None:
        if not math.isfinite(fraction):
            raise ValueError(f"progress fraction must be finite, got {fraction!r}")
        fraction = min(1.0, max(0.0, float(fraction)))
        self._last_fraction = fraction
        if not self.enabled or self._done:
            return
        now = self.clock()
        if fraction < 1.0 and self._last_draw is not None and now - self._last_draw < self.min_interval_s:
            return
        self._draw(fraction, now)
        if fraction >= 1.0:
            self._done = True

    def _draw(self, fraction: float, now: float) -> None:
        filled = int(round(fraction * self.width))
        elapsed = now - self._start
        eta = f"  eta {elapsed * (1.0 - fraction) / fraction:5.1f} s" if 0.0 < fraction < 1.0 else ""
        text = f"\r{self.label + ' ' if self.label else ''}[{'#' * filled}{'.' * (self.width - filled)}] " \
               f"{100.0 * fraction:5.1f} %  {elapsed:5.1f} s{eta}"
        padding = " " * max(0, self._last_length - len(text))
        self.stream.write(text + padding)
        self.stream.flush()
        self._last_length = len(text)
        self._last_draw = now
        self._drawn = True

    def close(self) -> None:
        """End the line (after a final redraw of the last fraction)."""
        if self.enabled and self._drawn:
            if not self._done:
                self._draw(self._last_fraction, self.clock())
            self.stream.write("\n")
            self.stream.flush()
        self._drawn = False
        self._done = True

    def __enter__(self) -> "ProgressBar":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


CLEAR_LINE = "\r\x1b[2K"
"""Carriage return and erase-line: a line written after it replaces the progress bar's line on a terminal."""


def write_line(stream: IO[str] | None, line: str) -> None:
    """Write ``line`` to ``stream`` (default stderr), over the progress bar's line on a terminal."""
    stream = stream or sys.stderr
    isatty = getattr(stream, "isatty", None)
    stream.write(f"{CLEAR_LINE if isatty and isatty() else ''}{line}\n")
    stream.flush()
