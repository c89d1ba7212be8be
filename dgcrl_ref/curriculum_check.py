"""Replay our curriculum's rules on another implementation's per-episode trace.

``python -m dgcrl_ref.crosscheck curriculum TRACE.csv --curriculum NAME --delta-h N`` reads one
row per episode (SPEC.md section 6, "Cross-checking a curriculum"), in the columns of our own
``progress.csv``:

==================  ==================================================================
column              what it holds
==================  ==================================================================
task, episode       0-based indices; rows of a task in episode order
learning_curves     r, the evaluation return the decision is made on (line 10)
horizons            h, the guide horizon of the episode's rollouts
thresholds          r_thr before the episode's decision
betas               beta_t of the episode's test
rolled_back, added  the decision: 0/1 (or false/true)
eval_lengths        the evaluation rollout's length L (per-episode: h <- min(h, L))
==================  ==================================================================

For every row it decides as we do (:func:`dgcrl_ref.schedule.decide`) from the row's r, r_thr,
beta_t and h, and compares the outcome and the next row's h and r_thr with the trace's.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import NamedTuple

from dgcrl_ref import schedule
from dgcrl_ref.errors import UsageError

COLUMNS = ("task", "episode", "learning_curves", "horizons", "thresholds", "betas",
           "rolled_back", "added", "eval_lengths")
"""The columns a trace must have (any others are ignored)."""
_FLAGS = {"0": False, "1": True, "false": False, "true": True, "0.0": False, "1.0": True}


class Row(NamedTuple):
    line: int
    task: int
    episode: int
    r: float
    h: int
    r_thr: float
    beta: float
    rolled_back: bool
    added: bool
    length: int


def read_trace(path: Path) -> list[Row]:
    """The rows of a trace; UsageError naming the line for anything malformed."""
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
            if missing:
                raise UsageError(f"{path}: missing column(s) {', '.join(missing)}")
            return [_row(path, n, raw) for n, raw in enumerate(reader, start=2)]
    except UnicodeDecodeError as err:
        raise UsageError(f"{path}: not a text CSV file ({err})") from err


def _row(path: Path, line: int, raw: dict) -> Row:
    try:
        flags = [_FLAGS[raw[c].strip().lower()] for c in ("rolled_back", "added")]
        numbers = [float(raw[c]) for c in ("learning_curves", "thresholds", "betas")]
        integers = [int(float(raw[c])) for c in ("task", "episode", "horizons", "eval_lengths")]
    except (KeyError, ValueError, AttributeError) as err:
        raise UsageError(f"{path}, line {line}: not a trace row ({err})") from err
    if not all(math.isfinite(x) for x in numbers):
        raise UsageError(f"{path}, line {line}: r, r_thr and beta must be finite numbers")
    task, episode, h, length = integers
    return Row(line, task, episode, numbers[0], h, numbers[1], numbers[2], *flags, length)


def first_difference(rows: list[Row], curriculum: str, delta_h: int) -> str | None:
    """Why the first row whose decision differs from ours differs, or None if all agree."""
    for row, after in zip(rows, [*rows[1:], None]):
        ours = schedule.decide(curriculum, row.r, row.r_thr, row.h, row.beta, delta_h, row.length)
        where = f"line {row.line} (task {row.task}, episode {row.episode})"
        if (ours.rolled_back, ours.added) != (row.rolled_back, row.added):
            return (f"{where}: r = {row.r!r}, r_thr = {row.r_thr!r}, beta = {row.beta!r}, h = "
                    f"{row.h}: we decide rolled_back={ours.rolled_back}, added={ours.added}; the "
                    f"trace says rolled_back={row.rolled_back}, added={row.added}")
        if after is not None and after.task == row.task:
            if (after.h, after.r_thr) != (ours.h, ours.threshold):
                return (f"{where}: after it we set h = {ours.h}, r_thr = {ours.threshold!r}; the "
                        f"next row has h = {after.h}, r_thr = {after.r_thr!r}")
    return None


def check(path: Path, curriculum: str, delta_h: int) -> str | None:
    """Read and replay a trace (:func:`first_difference`)."""
    if curriculum not in ("per-episode", "paper"):
        raise UsageError(f"unknown curriculum {curriculum!r}; choose from per-episode, paper")
    rows = read_trace(path)
    if not rows:
        raise UsageError(f"{path}: the trace holds no rows")
    for row, after in zip(rows, rows[1:]):
        if (after.task, after.episode) <= (row.task, row.episode):
            raise UsageError(f"{path}, line {after.line}: rows must come in task, then episode order")
    return first_difference(rows, curriculum, delta_h)
