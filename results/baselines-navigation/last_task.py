"""python results/baselines-navigation/last_task.py > results/baselines-navigation/last-task.md:
how much of a navigation-v1 policy-gradient baseline's AP the last task's goal decides.

pg-naive, robust, adaptive and maml end with one policy fine-tuned on task N (and LLIRL under
the one-policy reading, llirl-final-policy.md), and p_i(T) evaluates that one policy on every
task i. On navigation-v1 a task is a goal, and a policy trained on task N walks to g_N. So the
script compares each committed run's p_i(T) with the return, on task i, of the walker that
heads straight for g_N (a = clip(g_N - s, -0.1, 0.1), the env's own step and reward, stopping
where task i's goal box ends the episode). Then it asks what the walker's AP would be had the
sequence ended on another goal: each other task of our sequence in turn, and 1000 goals drawn
from navigation-v1's task distribution (seed 1). Nothing is fitted; no run is made.

LLIRL's committed p_i(T) evaluates task i's own cluster's policy, not one policy, so its rows
are there to show the contrast; its one-policy reading is in llirl-final-policy.md.
"""
import time
from pathlib import Path

import numpy as np

from dgcrl_ref.envs.navigation import navigation_step, start_state
from dgcrl_ref.io import load_npz
from dgcrl_ref.provenance import machine_info
from dgcrl_ref.presets import get_preset

ENV, VERSION, HORIZON = "navigation-v1", 1, 100  # table A.1: H = 100 steps
HERE = Path(__file__).parent
RUNS = HERE / "baselines-navigation" / ENV
METHODS = {"pg-naive": RUNS, "robust": RUNS, "adaptive": HERE / "baselines-navigation-adaptive" / ENV,
           "maml": RUNS, "llirl": RUNS}
"""Each method's run folder: Adaptive runs in its own sweep (campaign.sh)."""


def walker_returns(targets: np.ndarray, task: np.ndarray) -> np.ndarray:
    """Undiscounted return on ``task`` of each walker heading for its row of ``targets``
    (module docstring), all walkers stepped at once; a walker stops when the goal box ends its
    episode."""
    states = np.repeat(start_state(VERSION)[None], len(targets), axis=0)
    totals, walking = np.zeros(len(targets)), np.ones(len(targets), dtype=bool)
    for _ in range(HORIZON):
        step = navigation_step(VERSION, "authors", task, states, np.clip(targets - states, -0.1, 0.1))
        totals += np.where(walking, step.rewards, 0.0)
        states = np.where(walking[:, None], step.next_states, states)
        walking &= ~step.terminated
        if not walking.any():
            break
    return totals


def walker_aps(targets: np.ndarray, tasks: np.ndarray) -> np.ndarray:
    """Each walker's AP over ``tasks``: the mean over tasks of its return."""
    return np.mean([walker_returns(targets, task) for task in tasks], axis=0)


def main() -> None:
    started = time.perf_counter()
    tasks = load_npz(RUNS / "pg-naive" / "seed_6" / "tasks.npz")["tasks"]
    walker = np.array([walker_returns(tasks[-1:], task)[0] for task in tasks])
    print(f"# {ENV}: the last task's goal and the policy-gradient baselines' AP\n")
    print(__doc__.split("\n\n", 1)[1].strip() + "\n")
    print(f"The walker to g_{len(tasks)} = {tasks[-1].round(3).tolist()}: AP {walker.mean():.2f}.\n")
    print("| method | seed | AP (p_i(T)) | correlation of p_i(T) with the walker's return |")
    print("|---|---:|---:|---:|")
    for method, runs in METHODS.items():
        for run in sorted((runs / method).glob("seed_*"), key=lambda p: int(p.name[5:])):
            p_final = load_npz(run / "results.npz")["p_final"]
            r = np.corrcoef(p_final, walker)[0, 1]
            print(f"| {method} | {run.name[5:]} | {p_final.mean():.2f} | {r:.3f} |")
    others = walker_aps(tasks[:-1], tasks)
    drawn = walker_aps(get_preset(ENV).sample_tasks(1000, 1), tasks)
    print("\n| the sequence ends on | walker AP: mean | 10th pct | median | 90th pct | share below ours |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, values in ((f"each other task of ours ({len(others)})", others),
                         ("a goal drawn from the task distribution (1000)", drawn)):
        lo, mid, hi = np.percentile(values, [10, 50, 90])
        print(f"| {name} | {values.mean():.2f} | {lo:.2f} | {mid:.2f} | {hi:.2f} | "
              f"{(values < walker.mean()).mean():.2f} |")
    machine = machine_info()
    print(f"\nMade by `python results/baselines-navigation/last_task.py` on {time.strftime('%Y-%m-%d')}, "
          f"{machine['cpus']}-CPU {machine['cpu']}, OpenBLAS {machine['blas']['kernel']}, "
          f"{time.perf_counter() - started:.0f} s.")


if __name__ == "__main__":
    main()
