"""One status line for long runs: seed, task, episode, guide horizon, last return, ETA, within
79 columns (or the terminal's width) so that it never wraps."""
from __future__ import annotations

import shutil
import sys
import time

MAX_WIDTH = 79
"""Longest status line: an 80-column terminal wraps a line that fills its last column."""


def clock(seconds: float) -> str:
    """h:mm:ss of a duration in seconds."""
    seconds = int(max(seconds, 0))
    return f"{seconds // 3600:d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def line_width() -> int:
    """Columns the status line may use: MAX_WIDTH, or fewer on a narrower terminal. A line that
    wraps is never redrawn in place ("\\r" returns only to the start of its last row), so each
    update would leave a copy on the screen."""
    return max(1, min(MAX_WIDTH, shutil.get_terminal_size().columns - 1))


class Progress:
    """Counts episodes of the whole job; redraws one line on a terminal, else logs each task."""

    def __init__(self, total_episodes: int, stream=None, enabled: bool = True):
        self.total = max(total_episodes, 1)
        self.done = 0
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.monotonic()
        self.skipped = 0
        """Episodes done before this process started (resumed runs): counted, not timed."""
        self._last_draw = 0.0
        self._width = 0
        """Columns of the last status line drawn, cleared before a message."""

    def skip(self, episodes: int) -> None:
        """Count work an earlier process already did (a resumed run): the percentage goes on from
        the run's start, and the ETA uses only the episodes timed here."""
        self.done += episodes
        self.skipped += episodes

    def eta(self, now: float) -> float:
        """Seconds left at the rate measured over this process's episodes."""
        timed = self.done - self.skipped
        return (now - self.start) / timed * (self.total - self.done) if timed else 0.0

    def episode(self, seed: int, task: int, tasks: int, episode: int, episodes: int,
                h: int | None, ret: float, unit: str = "episode") -> None:
        """One unit of work done (an episode; an iteration of a policy-gradient run, ``h`` None)."""
        self.done += 1
        if not self.tty:
            return
        now = time.monotonic()
        if now - self._last_draw < 0.2 and episode + 1 < episodes:
            return
        self._last_draw = now
        # single spaces, the labels part the fields: a paper-scale line fits 79 columns
        guide = "" if h is None else f"h {h} "
        line = (f"seed {seed} task {task + 1}/{tasks} {unit} {episode + 1}/{episodes} {guide}"
                f"return {ret:.3f} {100 * self.done / self.total:.1f}% ETA {clock(self.eta(now))}")
        self._width = line_width()
        self.stream.write("\r" + line[:self._width].ljust(self._width))  # cut: huge seeds, returns
        self.stream.flush()

    def message(self, text: str, always: bool = False) -> None:
        """A line that stays (task summaries, files written); ``always``: even when disabled."""
        if not (self.enabled or always):
            return
        if self.tty:
            self.stream.write("\r" + " " * self._width + "\r")
        self.stream.write(text + "\n")
        self.stream.flush()
