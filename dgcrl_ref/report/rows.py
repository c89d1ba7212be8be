"""The report's content: one IQM row per (env, method), the comparison rows, the notes."""
from __future__ import annotations

from dataclasses import dataclass, field

from dgcrl_ref.report.cells import IS_REFERENCE, NO_REFERENCE, Cell, Row, iqm_cell
from dgcrl_ref.report.improvement import build_improvements
from dgcrl_ref.report.runs import REFERENCE, Run, groups
from dgcrl_ref.report.scores import per_task_scores, sample_of
from dgcrl_ref.report.settings import Settings
from dgcrl_ref.report.transfer import shared_ceiling_notes


def _coverage(sample: list, group: list[Run]) -> str:
    """``(k/n seeds)`` when only k of the group's n runs have a value (FT: a reference run)."""
    return "" if len(sample) == len(group) else f"({len(sample)}/{len(group)} seeds)"


def _ft_cell(group: list[Run], scores: dict, settings: Settings, label: str) -> Cell:
    if group[0].method == REFERENCE:
        return Cell(None, None, IS_REFERENCE)
    sample = sample_of(group, scores, "ft")
    if not sample:
        return Cell(None, None, NO_REFERENCE)
    return iqm_cell(sample, settings, label, _coverage(sample, group))


def build_rows(runs: list[Run], settings: Settings = Settings(), scores: dict | None = None) -> list[Row]:
    """One row per (env, method), envs sorted, methods sorted with the reference last.

    ``scores``: :func:`dgcrl_ref.report.scores.per_task_scores` of ``runs`` (computed if None).
    """
    scores = per_task_scores(runs, settings) if scores is None else scores
    rows = []
    for (env, method), group in groups(runs).items():
        label = f"{env}/{method}"
        cells = {
            "ap": iqm_cell(sample_of(group, scores, "ap"), settings, f"{label} AP"),
            "ft": _ft_cell(group, scores, settings, f"{label} FT"),
            "forgetting": iqm_cell(sample_of(group, scores, "forgetting"), settings,
                                   f"{label} forgetting"),
        }
        rows.append(Row(env, method, len(group), cells))
    return rows


@dataclass(frozen=True)
class Report:
    """Everything a table format prints."""

    settings: Settings
    rows: list[Row]
    improvements: list[Row] = field(default_factory=list)
    #: env -> the methods and seeds of the shared FT ceiling (``--ft-ceiling shared`` only).
    ceiling_notes: dict[str, str] = field(default_factory=dict)
    #: The distinct numbers of tasks of the runs, sorted.
    task_counts: tuple[int, ...] = ()


def build_report(runs: list[Run], settings: Settings = Settings()) -> Report:
    """The rows, the probability-of-improvement rows and the notes of ``runs``."""
    scores = per_task_scores(runs, settings)
    notes = shared_ceiling_notes(runs) if settings.ft_ceiling == "shared" else {}
    return Report(
        settings,
        build_rows(runs, settings, scores),
        build_improvements(runs, settings, scores),
        notes,
        tuple(sorted({run.curves.shape[0] for run in runs})),
    )
