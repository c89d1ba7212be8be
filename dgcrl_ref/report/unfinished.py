"""Unfinished runs: a run directory with config.json and a checkpoint but no results.npz.

The runner writes ``checkpoint/latest.json`` after every task (:mod:`dgcrl_ref.checkpoint`):
``task-k/arrays.npz`` holds the per-episode arrays of all N tasks, those of tasks k+1..N not yet
filled in. The report verifies the checkpoint byte by byte (SHA-256 of every file it lists, the
files a run of that method writes), then keeps the finished tasks' learning curves and
p_i(i Delta). p_i(T), the evaluation after the last task, does not exist yet, so such a run has
no AP and no forgetting; its curves count for forward transfer (over the tasks finished by both
it and its reference) and for the plots.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from dgcrl_ref import checkpoint
from dgcrl_ref.config import LEARNING_METHODS
from dgcrl_ref.io import load_npz
from dgcrl_ref.pg.config import PG_METHODS
from dgcrl_ref.report.files import ReportError, arrays_of, finite, read

#: The reason printed in an AP or forgetting cell whose runs are all unfinished.
NO_FINISHED_RUN = "n/a (unfinished: p_i(T) needs the last task)"


def planned_tasks(path: Path, config: dict) -> int:
    """N, the tasks the run was started for (config.json ``tasks``, a positive integer)."""
    tasks = config.get("tasks")
    if not isinstance(tasks, int) or isinstance(tasks, bool) or tasks < 1:
        raise ReportError(f"{path}: tasks must be a positive integer, got {tasks!r}")
    return tasks


def checkpoint_folder(run_dir: Path, config: dict) -> tuple[int, Path]:
    """(tasks done, folder) of the run's latest checkpoint, verified byte by byte."""
    tasks = planned_tasks(run_dir / "config.json", config)
    method = config["method"]
    learner = method in LEARNING_METHODS
    files = (checkpoint.expected_files(True, False, False) if method in PG_METHODS  # dgcrl_ref.pg.runner
             else checkpoint.expected_files(learner, learner, method == "dgcrl"))
    try:
        return checkpoint.verified_folder(run_dir / "checkpoint", tasks, files)
    except checkpoint.CheckpointError as err:
        raise ReportError(f"{run_dir}: no results.npz, and its checkpoint is unusable: {err}") from err


def checkpoint_arrays(run_dir: Path, config: dict) -> tuple[np.ndarray, np.ndarray]:
    """(learning_curves, p_end_of_task) of the finished tasks, from the verified checkpoint."""
    tasks = planned_tasks(run_dir / "config.json", config)
    done, folder = checkpoint_folder(run_dir, config)
    path = folder / "arrays.npz"
    curves, end = arrays_of(path, read(path, load_npz), ("learning_curves", "p_end_of_task"))
    if curves.ndim != 2 or curves.shape[0] != tasks or end.shape != (tasks,):
        raise ReportError(f"{path}: learning_curves {curves.shape} and p_end_of_task {end.shape} "
                          f"do not hold the {tasks} tasks of config.json")
    return (finite(path, "learning_curves", curves[:done], 2),
            finite(path, "p_end_of_task", end[:done], 1))


def task_span(first: int, last: int) -> str:
    """``task 3`` or ``tasks 3-50`` (1-based)."""
    return f"task {first}" if first == last else f"tasks {first}-{last}"


def missing_text(seed: int, done: int, tasks: int) -> str:
    """What an unfinished run lacks: ``seed 14: 12 of 50 tasks done, tasks 13-50 missing``."""
    if done == tasks:
        return f"seed {seed}: {done} of {tasks} tasks done, the final evaluation p_i(T) missing"
    return f"seed {seed}: {done} of {tasks} tasks done, {task_span(done + 1, tasks)} missing"


def missing_of(group) -> tuple[str, ...]:
    """:func:`missing_text` of every unfinished run of ``group`` (runs by seed)."""
    return tuple(missing_text(r.seed, r.tasks_done, r.tasks) for r in group if not r.finished)
