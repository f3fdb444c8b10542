"""A one-line progress bar with ETA for long sweeps (tqdm is not a dependency).

It redraws in place with a carriage return when the stream is a terminal, and otherwise prints a plain line
at most every ``LOG_INTERVAL_S`` seconds so that logs stay readable.
"""

from __future__ import annotations

import time
from typing import TextIO

BAR_WIDTH = 24
LOG_INTERVAL_S = 10.0
_SECONDS_PER_MINUTE = 60
_SECONDS_PER_HOUR = 3600


def format_duration(seconds: float) -> str:
    """``75 -> '1:15'``, ``3725 -> '1:02:05'``; '?' when unknown."""
    if seconds != seconds or seconds < 0:  # nan
        return "?"
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, _SECONDS_PER_HOUR)
    minutes, secs = divmod(rest, _SECONDS_PER_MINUTE)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class Progress:
    """Counts episodes of a sweep; ``skipped`` ones (already in the store) do not enter the ETA."""

    def __init__(self, total: int, stream: TextIO | None, already_done: int = 0) -> None:
        self.total, self.done, self.stream = total, already_done, stream
        self.started = time.monotonic()
        self.run_here = 0
        self._last_log = 0.0
        self._interactive = bool(stream is not None and getattr(stream, "isatty", lambda: False)())

    def advance(self, label: str) -> None:
        self.done += 1
        self.run_here += 1
        self._draw(label)

    def eta_seconds(self) -> float:
        if not self.run_here:
            return float("nan")
        per_episode = (time.monotonic() - self.started) / self.run_here
        return per_episode * (self.total - self.done)

    def line(self, label: str) -> str:
        fraction = self.done / self.total if self.total else 1.0
        filled = int(round(BAR_WIDTH * fraction))
        elapsed = time.monotonic() - self.started
        bar = "#" * filled + "." * (BAR_WIDTH - filled)
        return (f"[{bar}] {self.done}/{self.total} {fraction:4.0%} elapsed {format_duration(elapsed)} "
                f"eta {format_duration(self.eta_seconds())}  {label}")

    def _draw(self, label: str) -> None:
        if self.stream is None:
            return
        now = time.monotonic()
        if self._interactive:
            self.stream.write("\r" + self.line(label)[:_terminal_width()].ljust(_terminal_width()))
        elif now - self._last_log >= LOG_INTERVAL_S or self.done == self.total:
            self.stream.write(self.line(label) + "\n")
            self._last_log = now
        else:
            return
        self.stream.flush()

    def message(self, text: str) -> None:
        """A line that must not be overwritten by the bar (a cell that failed, a model loading)."""
        if self.stream is None:
            return
        prefix = "\n" if self._interactive and self.run_here else ""
        self.stream.write(prefix + text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.stream is not None and self._interactive:
            self.stream.write("\n")
            self.stream.flush()


def _terminal_width() -> int:
    import shutil

    return shutil.get_terminal_size((100, 20)).columns - 1
