"""Where DGCRL's forward transfer comes from, task by task, in the navigation-v3 campaign.

    python results/navigation-v3/campaign/ft_tasks.py

For every seed with a reference run: FT_i of dgcrl (the report's default, the ceiling shared
with etr and itr), its mean over the 50 tasks (the report's per-run value), median, share of
tasks with FT_i > 0, and the tasks with the lowest FT_i with their areas (the mean return over
the task's 100 episodes, C = 0): a task the reference solves fast has an area close to the
ceiling, so a small denominator turns DGCRL's dip into a large negative FT_i.
"""
from pathlib import Path

import numpy as np

from dgcrl_ref import metrics

HERE = Path(__file__).parent
SEEDS = (6, 14, 20, 202, 405)
LOWEST = 4


def curves(sweep: str, method: str, seed: int) -> np.ndarray | None:
    path = HERE / sweep / "navigation-v3" / method / f"seed_{seed}" / "results.npz"
    return np.load(path, allow_pickle=False)["learning_curves"] if path.exists() else None


def main() -> None:
    for seed in SEEDS:
        reference = curves("nav3-baselines", "reference", seed)
        if reference is None:
            print(f"seed {seed}: no reference run yet")
            continue
        dgcrl, etr, itr = (curves("nav3-main", m, seed) for m in ("dgcrl", "etr", "itr"))
        ft = metrics.forward_transfer_per_task(dgcrl, reference, compared=(etr, itr))
        area, area_b = metrics.area_under_curve(dgcrl, 0.0), metrics.area_under_curve(reference, 0.0)
        ceiling = max(a.max() for a in (area, area_b, metrics.area_under_curve(etr, 0.0),
                                        metrics.area_under_curve(itr, 0.0)))
        print(f"seed {seed}: FT mean {ft.mean():.3f}, median {np.median(ft):.3f}, "
              f"FT_i > 0 on {np.mean(ft > 0):.0%} of tasks; mean area dgcrl {area.mean():.1f}, "
              f"reference {area_b.mean():.1f}; ceiling {ceiling:.2f}; mean without the "
              f"{LOWEST} lowest: {np.sort(ft)[LOWEST:].mean():.3f}")
        for i in np.argsort(ft)[:LOWEST]:
            print(f"    task {i + 1}: FT_i {ft[i]:.2f}, area dgcrl {area[i]:.1f}, "
                  f"reference {area_b[i]:.1f}")


if __name__ == "__main__":
    main()
