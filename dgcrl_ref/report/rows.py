"""Table rows: one per (env, method), one interval estimate per metric."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dgcrl_ref import metrics, stats
from dgcrl_ref.report.runs import REFERENCE, ReportError, Run, groups
from dgcrl_ref.report.transfer import forward_transfer_by_run

METRICS = ("ap", "ft", "forgetting")
NO_REFERENCE = "n/a (no reference run)"
IS_REFERENCE = "n/a (reference)"
FT_UNDEFINED = "n/a (FT_i undefined: a task's reference has the largest area)"


@dataclass(frozen=True)
class Cell:
    """One table cell: an interval estimate (or None) and a note shown with or instead of it."""

    interval: stats.Interval | None
    note: str = ""


@dataclass(frozen=True)
class Row:
    """One table row: an (env, method) group, its number of seeds and one cell per metric."""

    env: str
    method: str
    seeds: int
    cells: dict[str, Cell]


def _matrix(per_task: list[np.ndarray], unit: str, label: str) -> np.ndarray:
    """(seeds, tasks) for unit "task", (seeds, 1) of the run means for unit "run"."""
    if unit == "run":
        return np.array([[np.mean(v)] for v in per_task])
    if len({v.shape for v in per_task}) > 1:
        raise ReportError(f"{label}: runs have different numbers of tasks; use --unit run")
    return np.stack(per_task)


def _cell(
    per_task: list[np.ndarray], unit: str, label: str, reps: int, seed: int, note: str = ""
) -> Cell:
    scores = _matrix(per_task, unit, label)
    if not np.all(np.isfinite(scores)):
        return Cell(None, FT_UNDEFINED)
    estimate = stats.stratified_bootstrap_ci(
        scores, {"iqm": stats.iqm}, reps=reps, rng=np.random.default_rng(seed)
    )["iqm"]
    return Cell(estimate, note)


def _ft_cell(group: list[Run], ft: dict, unit: str, reps: int, seed: int) -> Cell:
    if group[0].method == REFERENCE:
        return Cell(None, IS_REFERENCE)
    values = [ft[(r.env, r.method, r.seed)] for r in group if (r.env, r.method, r.seed) in ft]
    if not values:
        return Cell(None, NO_REFERENCE)
    note = "" if len(values) == len(group) else f"({len(values)}/{len(group)} seeds)"
    return _cell(values, unit, f"{group[0].env}/{group[0].method} FT", reps, seed, note)


def build_rows(
    runs: list[Run],
    *,
    unit: str = "task",
    reps: int = 2000,
    seed: int = 0,
    ft_ceiling: str = "largest-area",
) -> list[Row]:
    """One row per (env, method), envs sorted, methods sorted with the reference last."""
    ft = forward_transfer_by_run(runs, ft_ceiling)
    rows = []
    for (env, method), group in groups(runs).items():
        label = f"{env}/{method}"
        cells = {
            "ap": _cell([r.p_final for r in group], unit, f"{label} AP", reps, seed),
            "ft": _ft_cell(group, ft, unit, reps, seed),
            "forgetting": _cell(
                [metrics.forgetting_per_task(r.p_end_of_task, r.p_final) for r in group],
                unit, f"{label} forgetting", reps, seed,
            ),
        }
        rows.append(Row(env, method, len(group), cells))
    return rows
