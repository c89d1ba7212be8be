"""The report's content: one IQM row per (env, method, variant), the comparison rows, the notes."""
from __future__ import annotations

from dataclasses import dataclass, field

from dgcrl_ref.report.cells import IS_REFERENCE, NO_REFERENCE, Cell, Row, iqm_cell
from dgcrl_ref.report.improvement import build_improvements
from dgcrl_ref.report.paper import Published, load_published
from dgcrl_ref.report.runs import REFERENCE, Run, context_texts, groups
from dgcrl_ref.report.scores import per_task_scores, planned_tasks, sample_of
from dgcrl_ref.report.settings import Settings
from dgcrl_ref.report.transfer import shared_ceiling_notes
from dgcrl_ref.report.unfinished import NO_FINISHED_RUN, missing_of


def _coverage(sample: list, group: list[Run], word: str = "seeds") -> str:
    """``(k/n seeds)`` when only k of the group's n runs have a value (FT: a reference run;
    AP and forgetting: a finished run, ``(k/n seeds finished)``)."""
    return "" if len(sample) == len(group) else f"({len(sample)}/{len(group)} {word})"


def _ft_cell(group: list[Run], scores: dict, settings: Settings, name: str) -> Cell:
    if group[0].method == REFERENCE:
        return Cell(None, None, IS_REFERENCE)
    sample = sample_of(group, scores, "ft")
    if not sample:
        return Cell(None, None, NO_REFERENCE)
    return iqm_cell(sample, settings, name, _coverage(sample, group), planned_tasks(group))


def _final_cell(group: list[Run], scores: dict, settings: Settings, metric: str, name: str) -> Cell:
    """AP or forgetting: over the group's finished runs, n/a when none is."""
    sample = sample_of(group, scores, metric)
    if not sample:
        return Cell(None, None, NO_FINISHED_RUN)
    return iqm_cell(sample, settings, name, _coverage(sample, group, "seeds finished"))


def build_rows(runs: list[Run], settings: Settings = Settings(), scores: dict | None = None) -> list[Row]:
    """One row per (env, method, variant), envs sorted, methods sorted with the reference
    last, each method's plain runs before its variants.

    ``scores``: :func:`dgcrl_ref.report.scores.per_task_scores` of ``runs`` (computed if None).
    """
    scores = per_task_scores(runs, settings) if scores is None else scores
    rows = []
    for (env, method, variant), group in groups(runs).items():
        name = f"{env}/{group[0].label}"
        cells = {
            "ap": _final_cell(group, scores, settings, "ap", f"{name} AP"),
            "ft": _ft_cell(group, scores, settings, f"{name} FT"),
            "forgetting": _final_cell(group, scores, settings, "forgetting", f"{name} forgetting"),
        }
        rows.append(Row(env, method, len(group), cells, variant, missing_of(group)))
    return rows


@dataclass(frozen=True)
class Report:
    """Everything a table format prints."""

    settings: Settings
    rows: list[Row]
    improvements: list[Row] = field(default_factory=list)
    #: env -> the methods and seeds of the shared FT ceiling (``--ft-ceiling shared`` only).
    ceiling_notes: dict[str, str] = field(default_factory=dict)
    #: The distinct numbers of tasks the runs were started for, sorted.
    task_counts: tuple[int, ...] = ()
    #: With ``--paper``: the published values (:func:`~dgcrl_ref.report.paper.load_published`).
    paper: Published | None = None
    #: env -> its runs' shared context settings as label text (``demos=paper-level``).
    context: dict[str, str] = field(default_factory=dict)
    #: Lines naming the points of the sweeps read that have no run yet (report.sweeps).
    missing: tuple[str, ...] = ()


def build_report(runs: list[Run], settings: Settings = Settings(), missing: tuple[str, ...] = ()) -> Report:
    """The rows, the probability-of-improvement rows and the notes of ``runs``; ``missing``:
    what the sweeps read still lack (:func:`dgcrl_ref.report.sweeps.missing_points`)."""
    scores = per_task_scores(runs, settings)
    notes = shared_ceiling_notes(runs) if settings.ft_ceiling == "shared" else {}
    return Report(
        settings,
        build_rows(runs, settings, scores),
        build_improvements(runs, settings, scores),
        notes,
        tuple(sorted({run.tasks for run in runs})),
        load_published() if settings.paper else None,
        context_texts(runs),
        tuple(missing),
    )
