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

Each cell is the IQM over the committed seeds with its 95% stratified-bootstrap interval (2000
replicates, generator seed 0, one score per run: the report's defaults). The last table gives the
mean absolute difference from the paper's values under each reading, per method and per group
of methods, over the cells with 5 seeds.
"""
from pathlib import Path

import numpy as np

from dgcrl_ref import stats
from dgcrl_ref.io import load_npz
from dgcrl_ref.report.paper import load_published

HERE = Path(__file__).parent
SWEEPS = {"pg-naive": "baselines-navigation", "robust": "baselines-navigation",
          "adaptive": "baselines-navigation-adaptive", "maml": "baselines-navigation",
          "llirl": "baselines-navigation"}
ENVS = ("navigation-v1", "navigation-v2", "navigation-v3")
SEEDS = 5
READINGS = ("evaluation", "curve")
RELOADING = ("robust", "adaptive", "maml")
"""The methods that reload one pre-trained (or meta-trained) policy for every task."""
REPS, BOOTSTRAP_SEED = 2000, 0


def run_dirs(env: str, method: str) -> list[Path]:
    """The committed finished runs of ``method`` on ``env``, in seed order (as the report orders
    them, so that the bootstrap draws give the report's intervals)."""
    root = HERE / SWEEPS[method] / env / method
    runs = [d for d in root.glob("seed_*") if (d / "summary.json").is_file()]
    return sorted(runs, key=lambda d: int(d.name.split("_")[1]))


def readings(run: Path) -> dict[str, float]:
    stored = load_npz(run / "results.npz")
    curves, p_end, p_final = stored["learning_curves"], stored["p_end_of_task"], stored["p_final"]
    return {"AP, evaluation": p_final.mean(), "forgetting, evaluation": (p_end - p_final).mean(),
            "AP, curve": curves[:, 0].mean(), "forgetting, curve": (curves[:, -1] - curves[:, 0]).mean()}


def iqm_interval(values: list[float]) -> tuple[float, float, float]:
    scores = np.asarray(values)[:, None]
    if len(values) < 2:
        return float(scores.mean()), np.nan, np.nan
    ci = stats.stratified_bootstrap_ci(scores, {"iqm": stats.iqm}, REPS,
                                       rng=np.random.default_rng(BOOTSTRAP_SEED))["iqm"]
    return float(ci.point), float(ci.lower), float(ci.upper)


def cell(point: float, lower: float, upper: float) -> str:
    return f"{point:.2f}" if np.isnan(lower) else f"{point:.2f} [{lower:.2f}, {upper:.2f}]"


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
            ours = {name: iqm_interval([r[name] for r in per_run]) for name in per_run[0]}
            theirs = paper.of(env, method, prefer="main")
            their_cells = {"AP": theirs["ap"], "forgetting": theirs["forgetting"]}
            row = [env[-2:], method, str(len(runs))]
            for metric in ("AP", "forgetting"):
                value = their_cells[metric]
                row += [cell(*ours[f"{metric}, evaluation"]), cell(*ours[f"{metric}, curve"]),
                        cell(value.value, value.low, value.high)]
                if len(runs) == SEEDS:
                    for reading in READINGS:
                        gaps.setdefault((method, reading), []).append(
                            abs(ours[f"{metric}, {reading}"][0] - value.value))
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
