"""Per-task values of each run and the score matrices they form under ``--unit``.

Per run (paper, section 5): AP values p_i(T); forgetting F_i = p_i(i Delta) - p_i(T) with
p_i(i Delta) read as ``--forgetting`` says and p_i(T) as ``--final`` says; FT_i from
:mod:`dgcrl_ref.report.transfer`.

Score matrices (rows = runs, as rliable's (runs, tasks)):

* ``run``: (runs, 1), each run's mean over its tasks; for FT the mean over the tasks where FT_i
  is defined (not 0/0), a run with none defined is left out;
* ``task``: (runs, N), the per-task values; for FT, a task whose FT_i is undefined for any run
  being compared is left out (a column), so the matrices stay rectangular, and where unfinished
  runs give FT_i for fewer tasks, only the first tasks, those every compared run has, are kept.

Unfinished runs have no p_i(T), hence no AP or forgetting values: those samples hold the
finished runs only.

FT_i = -inf (a reference at the ceiling with the method below it) has no finite aggregate: the
cell is n/a and says on how many tasks it happened.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dgcrl_ref import metrics
from dgcrl_ref.report.runs import ReportError, Run
from dgcrl_ref.report.settings import Settings
from dgcrl_ref.report.transfer import forward_transfer_by_run
from dgcrl_ref.report.unfinished import task_span


def per_task_scores(runs: list[Run], settings: Settings) -> dict[tuple, dict[str, np.ndarray]]:
    """:attr:`Run.key` -> {"ap" and "forgetting" where the run is finished, "ft" where it has a
    reference}."""
    ft = forward_transfer_by_run(runs, settings.ft_ceiling)
    result = {}
    for run in runs:
        result[run.key] = {"ft": ft[run.key]} if run.key in ft else {}
        if run.finished:
            end = metrics.end_of_task_performance(run.p_end_of_task, run.curves, settings.forgetting)
            final = metrics.final_performance(run.p_final, run.curves, settings.final)
            result[run.key].update(ap=final, forgetting=metrics.forgetting_per_task(end, final))
    return result


def sample_of(group: list[Run], scores: dict, metric: str) -> list[np.ndarray]:
    """The per-task arrays of ``metric`` of the group's runs that have one (AP, forgetting: a
    finished run; FT: a reference)."""
    values = (scores[r.key] for r in group)
    return [v[metric] for v in values if metric in v]


def planned_tasks(*groups: list[Run]) -> int | None:
    """The one N every run of ``groups`` was started for, or None when they differ."""
    counts = {run.tasks for group in groups for run in group}
    return counts.pop() if len(counts) == 1 else None


@dataclass(frozen=True)
class Scores:
    """Finite score matrices, one per sample (None when there is no finite aggregate), and a
    note on what was left out or why there is nothing."""

    matrices: list[np.ndarray] | None
    note: str = ""


def _plural(count: int, word: str) -> str:
    return f"{count} {word}{'' if count == 1 else 's'}"


def _per_run_means(sample: list[np.ndarray]) -> np.ndarray:
    means = np.array([metrics.mean_over_defined(values) for values in sample])
    return means[~np.isnan(means)][:, None]


def _run_unit(samples: list[list[np.ndarray]], undefined: int) -> Scores:
    matrices = [_per_run_means(sample) for sample in samples]
    if any(m.shape[0] == 0 for m in matrices):
        return Scores(None, "n/a (FT_i undefined (0/0) on every task of a method's runs)")
    note = f"({undefined} undefined FT_i (0/0) left out of the run means)" if undefined else ""
    return Scores(matrices, note)


def _first_tasks(samples: list[list[np.ndarray]], planned: int | None) -> tuple[list, str]:
    """With one planned N, arrays of different lengths (unfinished runs) cut to the shortest."""
    counts = {values.shape[0] for sample in samples for values in sample}
    if len(counts) == 1 or planned is None:
        return samples, ""
    kept = min(counts)
    note = f"({task_span(1, kept)} of {planned}: those every compared run finished)"
    return [[values[:kept] for values in sample] for sample in samples], note


def _task_unit(samples: list[list[np.ndarray]], label: str, planned: int | None) -> Scores:
    samples, cut = _first_tasks(samples, planned)
    counts = {values.shape[0] for sample in samples for values in sample}
    if len(counts) > 1:
        if len(samples) == 1:
            raise ReportError(f"{label}: runs have different numbers of tasks; use --unit run")
        return Scores(None, "n/a (the methods' runs have different numbers of tasks)")
    stacked = [np.stack(sample) for sample in samples]
    defined = np.all([~np.isnan(m).any(axis=0) for m in stacked], axis=0)
    if not defined.any():
        return Scores(None, "n/a (FT_i undefined (0/0) on every task)")
    left_out = int(np.sum(~defined))
    note = f"({left_out} of {_plural(defined.size, 'task')} left out: FT_i undefined (0/0))" if left_out else ""
    return Scores([m[:, defined] for m in stacked], " ".join(filter(None, (cut, note))))


def score_matrices(samples: list[list[np.ndarray]], unit: str, label: str,
                   planned: int | None = None) -> Scores:
    """The score matrices of one or more samples (each a list of per-run per-task arrays).

    ``label`` names the sample in the error raised when one sample's runs have different task
    counts under ``unit="task"``. ``planned``: the N every run was started for, when it is one
    number; then shorter arrays are the first tasks of unfinished runs (``task``: cut to the
    shortest).
    """
    values = np.concatenate([v for sample in samples for v in sample])
    infinite = int(np.sum(np.isinf(values)))
    if infinite:
        return Scores(None, f"n/a (FT_i = -inf on {_plural(infinite, 'task')}: a reference "
                            "at the ceiling, the method below it)")
    undefined = int(np.sum(np.isnan(values)))
    if unit == "run":
        return _run_unit(samples, undefined)
    return _task_unit(samples, label, planned)
