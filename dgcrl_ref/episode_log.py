"""Live logs of a run, one row per episode: ``progress.csv`` (always) and TensorBoard scalars
(``--tensorboard DIR``, with the optional ``tensorboard`` extra).

The rows are the trace fields of :mod:`dgcrl_ref.trace`, written and flushed as each episode
ends, so a long run can be watched with any tool (``tail -f``, pandas, a spreadsheet). A
resumed run first rewrites ``progress.csv`` from its checkpoint, so the file never holds the
rows of a task that was interrupted and is being run again.
"""
from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

import numpy as np

from dgcrl_ref.errors import UsageError
from dgcrl_ref.io import save_bytes
from dgcrl_ref.trace import FIELDS

CSV_NAME = "progress.csv"
COLUMNS = ("task", "episode", *FIELDS)
TENSORBOARD_HINT = "pip install -c lock.txt -e '.[tensorboard]'"


def check_tensorboard() -> None:
    """Refuse ``--tensorboard`` before any work when tensorboardX is not installed."""
    if importlib.util.find_spec("tensorboardX") is None:
        raise UsageError(f"--tensorboard needs the tensorboard extra (tensorboardX): {TENSORBOARD_HINT}")


def _cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))  # shortest text that reads back to the same float
    return str(int(value))


def episodes_logged(run_dir: Path, task: int) -> int:
    """Rows of ``progress.csv`` for ``task`` (0 without the file): for the task under way when a
    run stopped, the episodes its checkpoint, written once per task, does not hold."""
    try:
        with open(Path(run_dir) / CSV_NAME, newline="") as f:
            return sum(1 for row in csv.reader(f) if row[:1] == [str(task)])
    except OSError:
        return 0


class EpisodeLog:
    """Writes each episode's trace row to ``run_dir/progress.csv`` and, if asked, TensorBoard."""

    def __init__(self, run_dir: Path, tensorboard: Path | None = None, episodes: int = 1):
        self.path = Path(run_dir) / CSV_NAME
        self.episodes = episodes
        self._file = None
        self._writer = None
        self._tb = None
        if tensorboard is not None:
            check_tensorboard()
            from tensorboardX import SummaryWriter

            self._tb = SummaryWriter(logdir=str(tensorboard))

    def start(self, arrays: dict[str, np.ndarray], tasks_done: int) -> None:
        """Write the header and the rows of the ``tasks_done`` finished tasks, then keep the file
        open for appending."""
        lines = [",".join(COLUMNS)]
        for i in range(tasks_done):
            for e in range(self.episodes):
                lines.append(",".join([str(i), str(e), *(_cell(arrays[f][i, e]) for f in FIELDS)]))
        save_bytes(self.path, ("\n".join(lines) + "\n").encode())
        self._file = open(self.path, "a", newline="")
        self._writer = csv.writer(self._file, lineterminator="\n")

    def episode(self, task: int, episode: int, row: dict) -> None:
        self._writer.writerow([task, episode, *(_cell(row[f]) for f in FIELDS)])
        self._file.flush()
        if self._tb is not None:
            step = task * self.episodes + episode
            for name in FIELDS:
                if np.isfinite(row[name]):  # NaN: not applicable (no guide, no update yet)
                    self._tb.add_scalar(f"trace/{name}", float(row[name]), step)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
        if self._tb is not None:
            self._tb.close()
