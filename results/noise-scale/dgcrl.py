"""python results/noise-scale/dgcrl.py > results/noise-scale/dgcrl.md: DGCRL and TD3 from scratch
on the first 10 tasks under both noise scales, seed 6.

``absolute-10/`` holds 10-task runs made with ``--noise-scale absolute`` (the sweep command in
results/README.md, "The noise scale on navigation"); the other scale's numbers are the first 10
tasks of the committed 50-task runs of the same seed and settings (our scale, ``bound``). A run's
first k tasks do not depend on how many follow, so the two are the same protocol up to task 10.
Per env, method and scale: the mean over the 10 tasks of p_i(i Delta) and of the learning curve,
the tasks whose selected guide passed the navigation gate (r_thr > -25, so DGCRL was guided),
the rollouts added to the repository, and the mean FT_i against the reference of the same
scale (the ``own`` ceiling: the two runs' curves).
"""
from pathlib import Path

import numpy as np

from dgcrl_ref import metrics
from dgcrl_ref.released_loop import NAVIGATION_GATE

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
TASKS = 10
BOUND_RUNS = {
    "navigation-v1": {"dgcrl": "results/navigation-v1/noise-bound/nav1-main/navigation-v1/dgcrl/seed_6",
                      "reference": "results/navigation-v1/noise-bound/nav1-baselines/navigation-v1/reference/seed_6"},
    "navigation-v3": {"dgcrl": "results/navigation-v3/released-loop/nav3-faithful/navigation-v3/dgcrl/seed_6",
                      "reference": "results/navigation-v3/campaign/nav3-baselines/navigation-v3/reference/seed_6"},
}
"""The committed seed-6 runs of the default settings (our noise scale) whose tasks 1-10 are compared."""


def first_tasks(run_dir: Path) -> dict[str, np.ndarray]:
    with np.load(run_dir / "results.npz") as data:
        return {key: data[key][:TASKS] for key in ("learning_curves", "p_end_of_task", "initial_thresholds", "added")}


def ft(mine: np.ndarray, reference: np.ndarray) -> float:
    offset = metrics.auc_offset(mine, reference)
    return float(np.mean(metrics.forward_transfer_per_task(mine, reference, offset, "largest-area")))


def rows():
    for env, committed in BOUND_RUNS.items():
        for scale in ("bound", "absolute"):
            runs = {method: first_tasks(ROOT / path if scale == "bound" else HERE / "absolute-10" / env / method / "seed_6")
                    for method, path in committed.items()}
            for method, run in runs.items():
                guided = (np.nansum(run["initial_thresholds"] > NAVIGATION_GATE) if method == "dgcrl" else None)
                yield (env, method, scale, run["p_end_of_task"].mean(), run["learning_curves"].mean(),
                       guided, int(run["added"].sum()),
                       ft(run["learning_curves"], runs["reference"]["learning_curves"]) if method == "dgcrl" else None)


def main() -> None:
    print(f"| env | method | noise scale | mean p_i(i Delta), tasks 1-{TASKS} | mean curve | guided tasks "
          "| rollouts added | mean FT_i (own ceiling) |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for env, method, scale, p_end, curve, guided, added, transfer in rows():
        print(f"| {env} | {method} | {scale} | {p_end:.2f} | {curve:.1f} | "
              f"{'' if guided is None else f'{guided} / {TASKS}'} | {added if method == 'dgcrl' else ''} | "
              f"{'' if transfer is None else f'{transfer:.2f}'} |")


if __name__ == "__main__":
    main()
