"""python results/baselines-navigation/curve_reading.py: the navigation policy-gradient rows
under two readings of p_i(T), beside the paper's, from the committed runs (no computation but the
statistics).

The LLIRL code records only learning curves, one point per iteration (the mean return of its 16
rollouts before the update), so the paper's AP and forgetting for these baselines had to come
from somewhere the code does not say. Two readings:

- **evaluation** (ours, SPEC.md section 2): p_i(T) evaluates the agent the method holds after
  the last task on task i (16 stochastic rollouts), p_i(i Delta) the same right after task i:
  AP = mean_i p_i(T), forgetting = mean_i [p_i(i Delta) - p_i(T)].
- **curve**: the learning curves alone. p_i(T) is task i's first point, the policy the method
  brings to task i before training on it (Robust Policy, Adaptive and MAML: the pre-trained or
  meta-trained policy; pg-naive: the policy after task i - 1; LLIRL: its cluster's policy),
  p_i(i Delta) its last point: AP = mean_i curve_i[0], forgetting = mean_i [curve_i[-1] - curve_i[0]].

Each cell is the report's own IQM cell (``dgcrl_ref.report.cells.iqm_cell`` with the report's
default settings: one score per run, 95% stratified-bootstrap interval, 2000 replicates, seed 0). The last table gives the
mean absolute difference from the paper's values under each reading, per method and per group
of methods, over the cells with 5 seeds.
"""
from pathlib import Path

import numpy as np

from dgcrl_ref import metrics
from dgcrl_ref.io import load_npz
from dgcrl_ref.report.cells import iqm_cell
from dgcrl_ref.report.paper import load_published
from dgcrl_ref.report.settings import Settings
from dgcrl_ref.report.text import cell_text, published_text

HERE = Path(__file__).parent
SWEEPS = {"pg-naive": "baselines-navigation", "robust": "baselines-navigation",
          "adaptive": "baselines-navigation-adaptive", "maml": "baselines-navigation",
          "llirl": "baselines-navigation"}
ENVS = ("navigation-v1", "navigation-v2", "navigation-v3")
SEEDS = 5
READINGS = ("evaluation", "curve")
RELOADING = ("robust", "adaptive", "maml")
"""The methods that reload one pre-trained (or meta-trained) policy for every task."""
DIGITS = 2
"""Decimals of every cell, as the paper prints its values."""
SETTINGS = Settings()
"""The report's defaults: one score per run (its mean over tasks), IQM, 2000 bootstrap replicates, seed 0."""


def run_dirs(env: str, method: str) -> list[Path]:
    """The committed finished runs of ``method`` on ``env``, in seed order (as the report orders
    them, so that the bootstrap draws give the report's intervals)."""
    root = HERE / SWEEPS[method] / env / method
    runs = [d for d in root.glob("seed_*") if (d / "summary.json").is_file()]
    return sorted(runs, key=lambda d: int(d.name.split("_")[1]))


def readings(run: Path) -> dict[str, np.ndarray]:
    """The run's per-task scores under both readings (the report takes each run's mean)."""
    stored = load_npz(run / "results.npz")
    curves, p_end, p_final = stored["learning_curves"], stored["p_end_of_task"], stored["p_final"]
    first = metrics.final_performance(p_final, curves, "first-episode")
    last = metrics.end_of_task_performance(p_end, curves, "last-episode")
    return {"AP, evaluation": p_final, "forgetting, evaluation": metrics.forgetting_per_task(p_end, p_final),
            "AP, curve": first, "forgetting, curve": metrics.forgetting_per_task(last, first)}


def main() -> None:
    paper = load_published()
    print("| version | method | seeds | AP, evaluation (ours) | AP, curve | paper AP "
          "| forgetting, evaluation (ours) | forgetting, curve | paper forgetting |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    gaps: dict[tuple[str, str], list[float]] = {}  # (method, reading) -> |ours - paper| per cell
    for env in ENVS:
        for method in SWEEPS:
            runs = run_dirs(env, method)
            if not runs:
                continue
            per_run = [readings(run) for run in runs]
            ours = {name: iqm_cell([r[name] for r in per_run], SETTINGS, method) for name in per_run[0]}
            theirs = paper.of(env, method, prefer="main")
            their_cells = {"AP": theirs["ap"], "forgetting": theirs["forgetting"]}
            row = [env[-2:], method, str(len(runs))]
            for metric in ("AP", "forgetting"):
                value = their_cells[metric]
                row += [cell_text(ours[f"{metric}, evaluation"], DIGITS),
                        cell_text(ours[f"{metric}, curve"], DIGITS), published_text(value, DIGITS)]
                if len(runs) == SEEDS:
                    for reading in READINGS:
                        gaps.setdefault((method, reading), []).append(
                            abs(ours[f"{metric}, {reading}"].point - value.value))
            print("| " + " | ".join(row) + " |")
    print(f"\nMean |ours - paper| over the cells with {SEEDS} seeds (AP and forgetting, every version):\n")
    print("| methods | cells | evaluation reading (ours) | curve reading |")
    print("|---|---:|---:|---:|")
    for group in [(m,) for m in SWEEPS] + [RELOADING, tuple(m for m in SWEEPS if m != "llirl")]:
        cells = {r: [g for m in group for g in gaps.get((m, r), [])] for r in READINGS}
        if cells["curve"]:
            print(f"| {', '.join(group)} | {len(cells['curve'])} | "
                  + " | ".join(f"{np.mean(cells[r]):.2f} (largest {np.max(cells[r]):.2f})" for r in READINGS) + " |")

if __name__ == "__main__":
    main()
