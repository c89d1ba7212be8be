"""Estimated cost of a sweep point in core-minutes (one BLAS thread), for ``--dry-run`` and the
sweep's ETA.

Full-protocol figures (50 tasks x table A.1's episodes), one thread: navigation, per version, the
median ``wall_time_s`` (summary.json) of the committed 5-seed campaign runs
(results/navigation-v*/campaign, 2026-12-14 to 2026-12-25, 2-vCPU Xeon and AMD EPYC hosts, most
beside one other job). They differ by version and method because an episode ends at the goal,
so a run costs what its episodes last: v1's DGCRL leaves most gated tasks unlearned
(results/navigation-v1/gated-ft.md), and their episodes run long.
MuJoCo dgcrl from the TD3 update benchmark's paper-scale estimate (hopper 45.2 min,
half-cheetah 108.2 min, ant 146.7 min, results/README.md), taken for naive and reference too
(the same updates per step; episodes that end early make all of them cheaper). A point with
other tasks or episodes scales linearly; a method without a figure takes its env's dgcrl one.

The policy-gradient baselines (navigation, 50 tasks x 100 iterations of 16 rollouts, one thread):
``python -m dgcrl_ref.pg.bench --iterations 3`` on navigation-v3, 2-vCPU AMD EPYC, 2026-12-20
(pg-naive 3.8-4.6 min, robust 3.9, llirl 5.4, maml 18.0, adaptive 116-131: its LSTM); they scale
with the iterations. MuJoCo's have no measurement yet: the TD3 figure stands in.
"""
from __future__ import annotations

from dgcrl_ref.presets import get_preset

FULL_RUN_MINUTES = {
    "navigation-v1": {"dgcrl": 5546 / 60, "naive": 4182 / 60, "reference": 1847 / 60},
    "navigation-v2": {"dgcrl": 3971 / 60, "naive": 2878 / 60, "reference": 4194 / 60},
    "navigation-v3": {"dgcrl": 2178 / 60, "naive": 4196 / 60, "reference": 4346 / 60},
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
    if method in ("itr", "etr"):
        return REPLAY_MINUTES
    if method in PG_NAVIGATION_MINUTES:
        navigation = env.startswith("navigation")
        minutes = PG_NAVIGATION_MINUTES[method] if navigation else FULL_RUN_MINUTES[env]["dgcrl"]
        return (minutes * settings.get("tasks", FULL_TASKS) / FULL_TASKS
                * settings.get("iterations", PG_ITERATIONS) / PG_ITERATIONS)
    table = FULL_RUN_MINUTES[env]
    minutes = table.get(method, table["dgcrl"])
    scale = (settings.get("tasks", FULL_TASKS) / FULL_TASKS
             * settings.get("episodes", get_preset(env).episodes) / get_preset(env).episodes)
    return minutes * scale
