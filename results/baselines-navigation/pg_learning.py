"""python results/baselines-navigation/pg_learning.py: how much the navigation policy-gradient
baselines learn within a task, and how hard gradient clipping binds, from the committed runs.

Two tables, printed as Markdown:

1. From every committed run's ``results.npz`` (no computation): per version and method, the mean
   over seeds of a task's first 10 and last 10 iterations (the learning curve's points, averaged
   over the 50 tasks), their difference (the gain within a task), and the means of p_i(i Delta)
   and p_i(T). Their difference is the forgetting (SPEC.md section 4).
2. Seed 6 of Robust Policy and Adaptive replayed through pre-training and the first task with the
   runs' own code (``config.make_loop()``, ``prepare()``, ``learn(0)``), every REINFORCE update
   recorded: the gradient's 2-norm before clipping to 1 (LLIRL ``reinforce.py`` line 70) and the
   share of its squared norm in the log-std vector. The replay must give the committed
   pre-training curve and first learning curve bit for bit (it stops otherwise), so it needs the
   runs' BLAS thread count (``fixed_blas_threads``), kernel and NumPy loops:
   ``OPENBLAS_CORETYPE=Haswell NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"``.

Nothing is fitted or changed: the learner runs with its committed settings (SGD lr 0.02, clipping
at 1). About 5 minutes on a 2-vCPU AMD EPYC beside two runs (each Adaptive replay about 100 s).
"""
from pathlib import Path

import numpy as np

from dgcrl_ref.blas_threads import fixed_blas_threads
from dgcrl_ref.io import load_json, load_npz
from dgcrl_ref.pg import reinforce
from dgcrl_ref.pg.config import PGConfig

from curve_reading import ENVS, run_dirs  # the sibling script (its folder is on sys.path)

METHODS = ("pg-naive", "robust", "adaptive")
EDGE = 10
"""Iterations averaged at each end of a task's learning curve."""
REPLAYED = ("robust", "adaptive")
SEGMENTS = ((0, 10), (10, 50), (50, 100))
"""Update index ranges summarised in the replay table (each phase has 100 updates)."""


def learning_row(runs: list[Path]) -> list[float]:
    values = []
    for run in runs:
        stored = load_npz(run / "results.npz")
        curves = stored["learning_curves"]
        first, last = curves[:, :EDGE].mean(), curves[:, -EDGE:].mean()
        values.append((first, last, last - first, stored["p_end_of_task"].mean(), stored["p_final"].mean()))
    return list(np.mean(values, axis=0))


def print_learning_table() -> None:
    print(f"| version | method | seeds | first {EDGE} iterations | last {EDGE} iterations | gain "
          "| mean p_i(i Delta) | mean p_i(T) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for env in ENVS:
        for method in METHODS:
            runs = run_dirs(env, method)
            if runs:
                cells = " | ".join(f"{v:.2f}" for v in learning_row(runs))
                print(f"| {env[-2:]} | {method} | {len(runs)} | {cells} |")


class UpdateRecorder:
    """Wraps :func:`dgcrl_ref.pg.reinforce.reinforce_update` (the navigation learner's update) to
    record, per call, the gradient norm it returns and the log-std share of the gradient the
    policy keeps in ``grads`` (unclipped: the learner clips a copy)."""

    def __init__(self):
        self.original = reinforce.reinforce_update
        self.rows: list[tuple[float, float]] = []

    def __call__(self, policy, batch, *args, **kwargs):
        norm = self.original(policy, batch, *args, **kwargs)
        g = policy.grads.astype(np.float64)
        n_std = policy.log_std.size
        self.rows.append((norm, float(np.sum(g[-n_std:] ** 2) / np.sum(g ** 2))))
        return norm

    def take(self) -> np.ndarray:
        rows, self.rows = np.array(self.rows), []
        return rows


@fixed_blas_threads
def replay(run: Path) -> dict[str, np.ndarray]:
    """Pre-training and task 1 of ``run`` with every update recorded; stops if a curve differs."""
    config = PGConfig.from_json(load_json(run / "config.json"))
    stored = load_npz(run / "results.npz")
    loop = config.make_loop()
    recorder = UpdateRecorder()
    reinforce.reinforce_update = recorder
    try:
        loop.prepare()
        pretraining = recorder.take()
        loop.learn(0)
        task_1 = recorder.take()
    finally:
        reinforce.reinforce_update = recorder.original
    for name, ours, theirs in (("pre-training curve", loop.extras["pretrain_curve"], stored["pretrain_curve"]),
                               ("task 1's learning curve", loop.curves[0], stored["learning_curves"][0])):
        if ours.tobytes() != theirs.tobytes():
            raise SystemExit(f"{run}: the replayed {name} differs from results.npz (kernel or NumPy loops?)")
    return {"pre-training": np.column_stack([loop.extras["pretrain_curve"], pretraining]),
            "task 1": np.column_stack([loop.curves[0], task_1])}


def print_replay_table() -> None:
    print("| version | method | phase | updates | mean return | median gradient norm | "
          "updates clipped | log-std share |")
    print("|---|---|---|---|---:|---:|---:|---:|")
    for env in ENVS:
        for method in REPLAYED:
            runs = [d for d in run_dirs(env, method) if d.name == "seed_6"]
            if not runs:
                continue
            for phase, rows in replay(runs[0]).items():
                for lo, hi in SEGMENTS:
                    seg = rows[lo:hi]
                    print(f"| {env[-2:]} | {method} | {phase} | {lo}-{hi - 1} | {seg[:, 0].mean():.2f} | "
                          f"{np.median(seg[:, 1]):.2f} | {np.mean(seg[:, 1] > 1.0):.0%} | {seg[:, 2].mean():.2f} |")


def main() -> None:
    print("Within a task, every committed seed (means over the 50 tasks, then over the seeds):\n")
    print_learning_table()
    print("\nSeed 6 replayed through pre-training and task 1 (each row averages its updates):\n")
    print_replay_table()


if __name__ == "__main__":
    main()
