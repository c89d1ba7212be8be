"""Forward transfer of every run against the reference run of its env, seed and noise scale.

``--ft-ceiling`` picks the curves whose areas form max(A, AUC^b) (paper, section 5) and how the
maximum is read (:data:`dgcrl_ref.metrics.CEILINGS`):

* ``shared``: the largest area over every run of the same (env, seed) in the report, all methods
  and the reference, so all methods' FT_i share one denominator scale;
* ``own``: the largest area among the run's own curves and the reference's (the paper's A);
* ``peak-return``: the area of a constant curve at the largest single return of the run's and
  the reference's curves (the authors' data_process.py).

FT_i does not depend on C (it cancels); C is the smallest offset making the areas in play
non-negative (:func:`dgcrl_ref.metrics.auc_offset`).

A run of a variant is compared with the reference of its env and seed, as every other run; a run
of another noise scale, with the reference of that scale (a method without a learner: the
default scale's), since the reference is TD3 under the same noise. An
unfinished run, or one with an unfinished reference, has FT_i over the first k tasks, those
finished by both; the curves that form a shared ceiling are every run's finished tasks.
"""
from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from dgcrl_ref import metrics
from dgcrl_ref.report.runs import REFERENCE, Run

NOISE_SCALE = "noise_scale"

#: --ft-ceiling -> (the metrics module's reading of the maximum, whether other methods join A).
_READINGS = {"shared": ("largest-area", True), "own": ("largest-area", False),
             "peak-return": ("peak-return", False)}


def _key(run: Run) -> tuple[str, int, str | None, int, int]:
    """What a run and its reference share: env, seed, noise scale, tasks and episodes."""
    return run.env, run.seed, run.setting(NOISE_SCALE), run.tasks, run.curves.shape[1]


def _paired(runs: list[Run]) -> Iterator[tuple[Run, Run]]:
    """(run, its reference) for every non-reference run that has one: the reference run of its
    env, seed and noise scale (the default's for a method without a learner) started for the same
    tasks and episodes."""
    references = {_key(r): r for r in runs if r.method == REFERENCE}
    for run in runs:
        ref = None if run.method == REFERENCE else references.get(_key(run))
        if ref is not None:
            yield run, ref


def reference_by_run(runs: list[Run]) -> dict[tuple, Run]:
    """:attr:`Run.key` -> the reference run its FT is measured against, for every non-reference
    run that has one."""
    return {run.key: ref for run, ref in _paired(runs)}


def forward_transfer_by_run(runs: list[Run], ceiling: str = "shared") -> dict[tuple, np.ndarray]:
    """FT_i per run, keyed :attr:`Run.key`, for every non-reference run that has a reference;
    one entry per task finished by both.

    Entries are NaN where FT_i is undefined (0/0) and -inf where only the denominator is 0
    (:func:`dgcrl_ref.metrics.forward_transfer_per_task`).
    """
    reading, shared = _READINGS[ceiling]
    result = {}
    for run, ref in _paired(runs):
        done = min(run.tasks_done, ref.tasks_done)
        mine, theirs = run.curves[:done], ref.curves[:done]
        same_seed = [r.curves for r in runs if (r.env, r.seed) == (run.env, run.seed)]
        compared = same_seed if shared else []
        offset = metrics.auc_offset(mine, theirs, *compared)
        result[run.key] = metrics.forward_transfer_per_task(
            mine, theirs, offset, reading, compared=compared
        )
    return result


def shared_ceiling_sets(runs: list[Run]) -> dict[str, dict[int, tuple[str, ...]]]:
    """With ``shared``: env -> seed -> the labels of the runs whose curves formed that seed's
    ceiling. Only (env, seed) pairs where some run has an FT (a matching reference) appear."""
    sets: dict[str, dict[int, tuple[str, ...]]] = {}
    for run, _ in _paired(runs):
        labels = sorted(r.label for r in runs if (r.env, r.seed) == (run.env, run.seed))
        sets.setdefault(run.env, {})[run.seed] = tuple(labels)
    return sets


def shared_ceiling_notes(runs: list[Run]) -> dict[str, str]:
    """One line per env naming the runs (labels and seeds) of the shared ceiling, e.g.
    ``dgcrl, naive, reference (seeds 6, 14); dgcrl, reference (seed 20)``."""
    notes = {}
    for env, by_seed in sorted(shared_ceiling_sets(runs).items()):
        seeds_of: dict[tuple[str, ...], list[int]] = {}
        for seed, methods in sorted(by_seed.items()):
            seeds_of.setdefault(methods, []).append(seed)
        parts = [f"{', '.join(methods)} (seed{'s' if len(seeds) > 1 else ''} "
                 f"{', '.join(map(str, seeds))})" for methods, seeds in seeds_of.items()]
        notes[env] = "; ".join(parts)
    return notes
