"""Probability of improvement of plain DGCRL over every other row of an env (Agarwal et al. 2021).

For every env with plain ``dgcrl`` runs (no variant) and every other (method, variant) group of
that env, variants of dgcrl included: P(dgcrl > other) of AP and FT (higher is better) and
P(dgcrl's forgetting < the other's) (lower is better), from the same score matrices as the IQM
table (:mod:`dgcrl_ref.report.scores`), with a stratified bootstrap of both groups' runs,
independently (:func:`dgcrl_ref.stats.probability_of_improvement_ci`). AP and forgetting use the
finished runs of both groups.
"""
from __future__ import annotations

from dgcrl_ref.report.cells import HIGHER_IS_BETTER, IS_REFERENCE, METRICS, NO_REFERENCE, Cell, Row, improvement_cell
from dgcrl_ref.report.runs import REFERENCE, Run, groups
from dgcrl_ref.report.scores import planned_tasks, sample_of
from dgcrl_ref.report.settings import Settings
from dgcrl_ref.report.unfinished import NO_FINISHED_RUN, missing_of

#: The method compared with every other row, in its plain form (no variant).
CANDIDATE = "dgcrl"


def _cell(mine: list[Run], theirs: list[Run], metric: str, scores: dict, settings: Settings) -> Cell:
    if metric == "ft" and theirs[0].method == REFERENCE:
        return Cell(None, None, IS_REFERENCE)
    x, y = sample_of(mine, scores, metric), sample_of(theirs, scores, metric)
    if not x or not y:
        return Cell(None, None, NO_REFERENCE if metric == "ft" else NO_FINISHED_RUN)
    partial = len(x) < len(mine) or len(y) < len(theirs)
    note = f"({len(x)} vs {len(y)} seeds)" if partial else ""
    name = f"{mine[0].env}/{CANDIDATE} vs {theirs[0].label} {metric}"
    return improvement_cell(x, y, settings, higher_is_better=HIGHER_IS_BETTER[metric],
                            name=name, note=note, planned=planned_tasks(mine, theirs))


def build_improvements(runs: list[Run], settings: Settings, scores: dict) -> list[Row]:
    """One row per (env, other group) where the env has plain dgcrl runs; ``seeds``: the other's."""
    grouped = groups(runs)
    rows = []
    for (env, method, variant), theirs in grouped.items():
        mine = grouped.get((env, CANDIDATE, ()))
        if mine is None or (method, variant) == (CANDIDATE, ()):
            continue
        cells = {metric: _cell(mine, theirs, metric, scores, settings) for metric in METRICS}
        rows.append(Row(env, method, len(theirs), cells, variant, missing_of(theirs)))
    return rows
