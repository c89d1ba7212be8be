"""python results/navigation-v1/gate/compare.py > results/navigation-v1/gate/compare.md: what the
released code's navigation gate costs on navigation-v1, seed 6, the paper-level set, the default
noise scale, the first 10 tasks of the sequence (10-task runs; a run's first k tasks do not depend
on how many follow, and p_i(T) here is after task 10).

Runs compared: the released code's loop as the code runs it (the gate: a task whose best initial
demonstration returns -25 or less trains plain TD3, unguided), the same loop with every task guided
(``--no-navigation-gate``), the per-episode reading (no gate: every task guided), and TD3 from scratch
on each task (the reference). Per run: AP over the 10 tasks (mean p_i(T)), the mean p_i(i Delta),
forgetting (their difference), the tasks guided, the rollouts added to the repository, the mean
learning curve, the mean FT_i against the reference (the ``own`` ceiling) and the wall time.
A second table sets the 50-task runs of seed 6 side by side: with the gate, without it, and with it
but table A.1's exploration noise on every gated task (``--gated-noise initial``).
"""
import json
from pathlib import Path

import numpy as np

from dgcrl_ref import metrics, trace

ROOT = Path(__file__).resolve().parents[3]
HERE = Path(__file__).resolve().parent
RUNS = {
    "released code's loop (the gate)": ROOT / "results/noise-scale/absolute-10/navigation-v1/dgcrl/seed_6",
    "released code's loop, --no-navigation-gate": HERE / "gate-off-10/seed_6",
    "per-episode reading (no gate)": HERE / "per-episode-10/seed_6",
    "reference (TD3 from scratch per task)": ROOT / "results/noise-scale/absolute-10/navigation-v1/reference/seed_6",
}


def load(run_dir: Path) -> dict:
    with np.load(run_dir / "results.npz") as data:
        arrays = {key: data[key] for key in data.files}
    return {**arrays, "wall": json.loads((run_dir / "summary.json").read_text())["wall_time_s"]}


def guided(run: dict) -> int:
    """Tasks with a guide in any episode (a gated task has none: guide_index -1 throughout)."""
    return int(np.sum(trace.tasks_guided(run["guide_index"])))


def main() -> None:
    runs = {name: load(path) for name, path in RUNS.items()}
    reference = runs["reference (TD3 from scratch per task)"]["learning_curves"]
    print("| navigation-v1, seed 6, tasks 1-10 | AP (mean p_i(T)) | mean p_i(i Delta) | forgetting "
          "| tasks guided | rollouts added | mean curve | mean FT_i (own ceiling) | wall (s) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, run in runs.items():
        curves = run["learning_curves"]
        tasks_guided = guided(run) if "guide_index" in run else None
        added = int(run["additions"].sum()) if "additions" in run else None
        is_reference = curves is reference
        transfer = "" if is_reference else f"{np.mean(ft(curves, reference)):.2f}"
        print(f"| {name} | {run['p_final'].mean():.2f} | {run['p_end_of_task'].mean():.2f} | "
              f"{(run['p_end_of_task'] - run['p_final']).mean():.2f} | "
              f"{'' if tasks_guided is None else f'{tasks_guided} / {len(curves)}'} | {'' if added is None else added} | "
              f"{curves.mean():.1f} | {transfer} | {run['wall']:.0f} |")


FULL_RUNS = {
    "released code's loop (the gate)": ROOT / "results/navigation-v1/campaign/nav1-main/navigation-v1/dgcrl/seed_6",
    "released code's loop, --no-navigation-gate": HERE / "gate-off/seed_6",
    "released code's loop, --gated-noise initial": HERE / "gated-noise-initial/seed_6",
}
"""The 50-task runs of seed 6 (the campaign's, and the diagnostics where they are committed: without
the gate, and with the gate but table A.1's noise on every gated task)."""


def main_full() -> None:
    runs = {name: load(path) for name, path in FULL_RUNS.items() if (path / "results.npz").is_file()}
    print()
    print("| navigation-v1, seed 6, tasks 1-50 | AP | mean p_i(i Delta) | forgetting (evaluation) "
          "| forgetting (last-episode) | tasks guided | rollouts added | wall (s) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, run in runs.items():
        curves, p_end, p_final = run["learning_curves"], run["p_end_of_task"], run["p_final"]
        print(f"| {name} | {p_final.mean():.2f} | {p_end.mean():.2f} | {(p_end - p_final).mean():.2f} | "
              f"{(curves[:, -1] - p_final).mean():.2f} | {guided(run)} / {len(curves)} | "
              f"{int(run['additions'].sum())} | {run['wall']:.0f} |")


def ft(mine: np.ndarray, reference: np.ndarray) -> np.ndarray:
    offset = metrics.auc_offset(mine, reference)
    return metrics.forward_transfer_per_task(mine, reference, offset, "largest-area")


if __name__ == "__main__":
    main()
    main_full()
