"""Probability of improvement of DGCRL over each other method of an env (Agarwal et al. 2021).

For every env with ``dgcrl`` runs and every other method of that env: P(dgcrl > method) of AP
and FT (higher is better) and P(dgcrl's forgetting < the method's) (lower is better), from the
same score matrices as the IQM table (:mod:`dgcrl_ref.report.scores`), with a stratified
bootstrap of both methods' runs, independently (:func:`dgcrl_ref.stats.probability_of_improvement_ci`).
"""
from __future__ import annotations

from dgcrl_ref.report.cells import HIGHER_IS_BETTER, IS_REFERENCE, METRICS, NO_REFERENCE, Cell, Row, improvement_cell
from dgcrl_ref.report.runs import REFERENCE, Run, groups
from dgcrl_ref.report.scores import sample_of
from dgcrl_ref.report.settings import Settings

#: The method compared with every other one.
CANDIDATE = "dgcrl"


def _cell(mine: list[Run], theirs: list[Run], metric: str, scores: dict, settings: Settings) -> Cell:
    if metric == "ft" and theirs[0].method == REFERENCE:
        return Cell(None, None, IS_REFERENCE)
    x, y = sample_of(mine, scores, metric), sample_of(theirs, scores, metric)
    if not x or not y:
        return Cell(None, None, NO_REFERENCE)
    partial = len(x) < len(mine) or len(y) < len(theirs)
    note = f"({len(x)} vs {len(y)} seeds)" if partial else ""
    label = f"{mine[0].env}/{CANDIDATE} vs {theirs[0].method} {metric}"
    return improvement_cell(x, y, settings, higher_is_better=HIGHER_IS_BETTER[metric],
                            label=label, note=note)


def build_improvements(runs: list[Run], settings: Settings, scores: dict) -> list[Row]:
    """One row per (env, other method) where the env has dgcrl runs; ``seeds``: the other's."""
    grouped = groups(runs)
    rows = []
    for (env, method), theirs in grouped.items():
        mine = grouped.get((env, CANDIDATE))
        if mine is None or method == CANDIDATE:
            continue
        cells = {metric: _cell(mine, theirs, metric, scores, settings) for metric in METRICS}
        rows.append(Row(env, method, len(theirs), cells))
    return rows
