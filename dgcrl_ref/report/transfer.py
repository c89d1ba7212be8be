"""Forward transfer of every run against the reference run of its env and seed."""
from __future__ import annotations

import numpy as np

from dgcrl_ref import metrics
from dgcrl_ref.report.runs import REFERENCE, Run


def forward_transfer_by_run(runs: list[Run], ceiling: str = "largest-area") -> dict[tuple, np.ndarray]:
    """FT_i per run, keyed (env, method, seed), for every non-reference run that has a reference.

    C and the ceiling max(A, AUC^b) per (env, seed): over all methods' curves of that env and
    seed, so the methods' FT values share one scale.
    """
    by_key = {(r.env, r.method, r.seed): r for r in runs}
    result = {}
    for run in runs:
        ref = by_key.get((run.env, REFERENCE, run.seed))
        if run.method == REFERENCE or ref is None or ref.curves.shape != run.curves.shape:
            continue
        same_seed = [r.curves for r in runs if (r.env, r.seed) == (run.env, run.seed)]
        offset = metrics.auc_offset(*same_seed)
        result[(run.env, run.method, run.seed)] = metrics.forward_transfer_per_task(
            run.curves, ref.curves, offset, ceiling, compared=same_seed
        )
    return result
