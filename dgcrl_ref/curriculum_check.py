"""Replay our curriculum's rules on another implementation's per-episode or per-test trace.

``python -m dgcrl_ref.crosscheck curriculum TRACE.csv --curriculum NAME --delta-h N`` reads, for
``per-episode`` and ``paper``, one row per episode (SPEC.md section 6, "Cross-checking a
curriculum"), in the columns of our own ``progress.csv``:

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

For ``released-code`` (``--branch navigation|locomotion``, ``--horizon H``) one row per test, in
the columns of :data:`dgcrl_ref.released_loop.TEST_COLUMNS`: task, episode, R (test_returns),
r_thr, beta_e, h and the guide's length before the test, the test rollout's length, passed
(the rollback test) and joined (the rollout became the guide). Each row is decided by
:func:`dgcrl_ref.schedule.released_test`; the next test of the task must start from its h and
r_thr, and from a guide of the test rollout's length if it joined.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import NamedTuple

from dgcrl_ref import schedule
from dgcrl_ref.errors import UsageError
from dgcrl_ref.released_loop import TEST_COLUMNS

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


class TestRow(NamedTuple):
    line: int
    task: int
    episode: int
    R: float
    r_thr: float
    beta: float
    h: int
    guide_length: int
    length: int
    passed: bool
    joined: bool


def read_trace(path: Path, columns=COLUMNS, parse=None) -> list:
    """The rows of a trace (``parse``: one row from its line number and raw dict, default a
    per-episode :class:`Row`); UsageError naming the line for anything malformed."""
    parse = parse or (lambda n, raw: _row(path, n, raw))
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in columns if c not in (reader.fieldnames or [])]
            if missing:
                raise UsageError(f"{path}: missing column(s) {', '.join(missing)}")
            return [parse(n, raw) for n, raw in enumerate(reader, start=2)]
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


def _test_row(path: Path, line: int, raw: dict) -> TestRow:
    try:
        flags = [_FLAGS[raw[c].strip().lower()] for c in ("passed", "joined")]
        numbers = [float(raw[c]) for c in ("test_returns", "thresholds", "betas")]
        integers = [int(float(raw[c])) for c in ("task", "episode", "horizons", "guide_length", "test_lengths")]
    except (KeyError, ValueError, AttributeError) as err:
        raise UsageError(f"{path}, line {line}: not a test row ({err})") from err
    if not all(math.isfinite(x) for x in numbers):
        raise UsageError(f"{path}, line {line}: R, r_thr and beta must be finite numbers")
    task, episode, h, guide_length, length = integers
    return TestRow(line, task, episode, *numbers, h, guide_length, length, *flags)


def first_test_difference(rows: list[TestRow], branch: str, delta_h: int, horizon: int) -> str | None:
    """Why the first test whose decision differs from the released code's differs, or None."""
    for row, after in zip(rows, [*rows[1:], None]):
        ours = schedule.released_test(branch, row.R, row.r_thr, row.h, row.beta, delta_h,
                                      row.length, row.guide_length, horizon)
        where = f"line {row.line} (task {row.task}, episode {row.episode})"
        if (ours.passed, ours.joins) != (row.passed, row.joined):
            return (f"{where}: R = {row.R!r}, r_thr = {row.r_thr!r}, beta = {row.beta!r}, h = "
                    f"{row.h}, length {row.length} (guide {row.guide_length}): we decide "
                    f"passed={ours.passed}, joined={ours.joins}; the trace says passed="
                    f"{row.passed}, joined={row.joined}")
        if after is not None and after.task == row.task:
            guide_length = row.length if ours.joins else row.guide_length
            if (after.h, after.r_thr, after.guide_length) != (ours.h, ours.threshold, guide_length):
                return (f"{where}: after it we set h = {ours.h}, r_thr = {ours.threshold!r}, a guide "
                        f"of {guide_length} steps; the next row has h = {after.h}, r_thr = "
                        f"{after.r_thr!r}, a guide of {after.guide_length}")
    return None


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


def check(path: Path, curriculum: str, delta_h: int, branch: str = "navigation",
          horizon: int = 100) -> str | None:
    """Read and replay a trace (:func:`first_difference`, or :func:`first_test_difference` for
    ``released-code``, whose rows are tests: several or none per episode)."""
    if curriculum not in ("released-code", "per-episode", "paper"):
        raise UsageError(f"unknown curriculum {curriculum!r}; choose from released-code, per-episode, paper")
    tests = curriculum == "released-code"
    rows = (read_trace(path, TEST_COLUMNS, lambda n, raw: _test_row(path, n, raw)) if tests
            else read_trace(path))
    if not rows:
        raise UsageError(f"{path}: the trace holds no rows")
    for row, after in zip(rows, rows[1:]):
        if (after.task, after.episode) < (row.task, row.episode) or (
                not tests and (after.task, after.episode) == (row.task, row.episode)):
            raise UsageError(f"{path}, line {after.line}: rows must come in task, then episode order")
    if tests:
        return first_test_difference(rows, branch, delta_h, horizon)
    return first_difference(rows, curriculum, delta_h)
