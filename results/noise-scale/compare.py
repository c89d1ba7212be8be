"""python results/noise-scale/compare.py > results/noise-scale/compare.md: TD3 from scratch per
task under our noise scale and under the released code's, task by task.

For each navigation version with a run here (ENV/reference/seed_6, TD3 under the released scale), the same
tasks of the committed reference run of that version (seed 6, our noise: fractions of the
action bound) beside it: per task, the mean of the learning curve over its 100 episodes, the
last episode's point and p_i(i Delta) (the evaluation right after the task).
"""
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OURS = {"navigation-v1": "results/navigation-v1/noise-bound/nav1-baselines",
        "navigation-v3": "results/navigation-v3/campaign/nav3-baselines"}
"""Each version's committed reference runs, from the repository's root."""
ROOT = HERE.parents[1]


def load(run_dir: Path) -> dict:
    return dict(np.load(run_dir / "results.npz")) | {"tasks": np.load(run_dir / "tasks.npz")["tasks"]}


def main() -> None:
    print("| env | task | noise | curve mean | last episode | p_i(i Delta) |")
    print("|---|---:|---|---:|---:|---:|")
    for env, ours_root in OURS.items():
        run_dir = HERE / env / "reference" / "seed_6"
        if not run_dir.is_dir():
            continue
        released = load(run_dir)
        ours = load(ROOT / ours_root / env / "reference" / "seed_6")
        n = len(released["p_end_of_task"])
        assert np.array_equal(ours["tasks"][:n], released["tasks"]), "the runs must share their tasks"
        for i in range(n):
            for name, r in (("ours", ours), ("released", released)):
                curve = r["learning_curves"][i]
                print(f"| {env} | {i} | {name} | {curve.mean():.1f} | {curve[-1]:.2f} | "
                      f"{r['p_end_of_task'][i]:.2f} |")
        for name, r in (("ours", ours), ("released", released)):
            print(f"| {env} | 0-{n - 1} | {name} | {r['learning_curves'][:n].mean():.1f} | "
                  f"{r['learning_curves'][:n, -1].mean():.2f} | {r['p_end_of_task'][:n].mean():.2f} |")


if __name__ == "__main__":
    main()
