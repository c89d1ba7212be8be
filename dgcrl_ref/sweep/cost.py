"""Estimated cost of a sweep point in core-minutes (one BLAS thread on this project's 2-vCPU
Xeon), for ``--dry-run`` and the sweep's ETA.

Full-protocol figures (50 tasks x table A.1's episodes), one thread, measured: navigation-v3
dgcrl 2522 s, naive 4809 s, reference 3164 s, itr 2 s (results/README.md, runs of 2026-12-14);
MuJoCo dgcrl from the TD3 update benchmark's paper-scale estimate (hopper 45.2 min,
half-cheetah 108.2 min, ant 146.7 min, results/README.md), taken for naive and reference too
(the same updates per step; episodes that end early make all of them cheaper). A point with
other tasks or episodes scales linearly.

The policy-gradient baselines (navigation, 50 tasks x 100 iterations of 16 rollouts, one thread):
``python -m dgcrl_ref.pg.bench --iterations 3`` on navigation-v3, 2-vCPU AMD EPYC, 2026-12-20
(pg-naive 3.8-4.6 min, robust 3.9, llirl 5.4, maml 18.0, adaptive 116-131: its LSTM); they scale
with the iterations. MuJoCo's have no measurement yet: the TD3 figure stands in.
"""
from __future__ import annotations

from dgcrl_ref.presets import get_preset

FULL_RUN_MINUTES = {
    "navigation": {"dgcrl": 2522 / 60, "naive": 4809 / 60, "reference": 3164 / 60},
    "hopper": {"dgcrl": 45.2},
    "half-cheetah": {"dgcrl": 108.2},
    "ant": {"dgcrl": 146.7},
}
PG_NAVIGATION_MINUTES = {"pg-naive": 4.2, "robust": 3.9, "llirl": 5.4, "maml": 18.0, "adaptive": 124.0}
PG_ITERATIONS = 100
"""Iterations per task of those figures (LLIRL's navigation ``num_iter``)."""
REPLAY_MINUTES = 2 / 60
"""itr / etr: guide selection only (2 s for 50 navigation tasks)."""
FULL_TASKS = 50


def point_minutes(env: str, method: str, settings: dict) -> float:
    """Estimated core-minutes of one point with ``settings`` (tasks, episodes) applied."""
    family = "navigation" if env.startswith("navigation") else env
    if method in ("itr", "etr"):
        return REPLAY_MINUTES
    if method in PG_NAVIGATION_MINUTES:
        minutes = PG_NAVIGATION_MINUTES[method] if family == "navigation" else FULL_RUN_MINUTES[family]["dgcrl"]
        return (minutes * settings.get("tasks", FULL_TASKS) / FULL_TASKS
                * settings.get("iterations", PG_ITERATIONS) / PG_ITERATIONS)
    table = FULL_RUN_MINUTES[family]
    minutes = table.get(method, table["dgcrl"])
    scale = (settings.get("tasks", FULL_TASKS) / FULL_TASKS
             * settings.get("episodes", get_preset(env).episodes) / get_preset(env).episodes)
    return minutes * scale
