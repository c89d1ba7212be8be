"""The reset ablation from the per-episode trace: how each reset copes once the guide is gone.

    python results/navigation-v3/campaign/reset_unguided.py [CAMPAIGN_DIR]

CAMPAIGN_DIR (default: this folder) holds nav3-main (dgcrl, reset both) and nav3-studies
(dgcrl with --reset actor and --reset critic). For each reset and each of seeds 6, 14 and 20
that has run, it takes every task whose guide horizon h reaches 0 by episode E - 9 and prints,
for the 10 episodes from the first one with h = 0 (TD3 steers the whole episode), the share of
those tasks whose learning-curve point is below -100 (a failed episode: the agent did not get
near the goal), and the mean number of such episodes per task.
"""
import sys
from pathlib import Path

import numpy as np

SEEDS = (6, 14, 20)
WINDOW = 10
FAILED_BELOW = -100.0
"""About 20 times the guides' mean return (-4.7 to -5.7 on these runs, campaign/curriculum.md)."""


def run_dir(campaign: Path, reset: str, seed: int) -> Path:
    if reset == "both":
        return campaign / "nav3-main" / "navigation-v3" / "dgcrl" / f"seed_{seed}"
    return campaign / "nav3-studies" / "navigation-v3" / f"dgcrl+reset={reset}" / f"seed_{seed}"


def failures_after_guide(curves: np.ndarray, horizons: np.ndarray) -> np.ndarray:
    """(tasks, WINDOW) booleans: episode k after the first h = 0 failed, for tasks that have one."""
    rows = []
    for r, h in zip(curves, horizons):
        first = np.argmax(h == 0)  # 0 also when h never reaches 0: checked next
        if h[first] == 0 and first + WINDOW <= len(h):
            rows.append(r[first:first + WINDOW] < FAILED_BELOW)
    return np.array(rows).reshape(-1, WINDOW)


def main(campaign: Path) -> None:
    print(f"share of tasks failing (return < {FAILED_BELOW:g}) in episode k after the guide's "
          f"horizon first reaches 0, k = 1..{WINDOW}")
    for reset in ("actor", "critic", "both"):
        for seed in SEEDS:
            path = run_dir(campaign, reset, seed) / "results.npz"
            if not path.exists():
                continue
            trace = np.load(path, allow_pickle=False)
            failed = failures_after_guide(trace["learning_curves"], trace["horizons"])
            shares = " ".join(f"{x:.2f}" for x in failed.mean(axis=0))
            print(f"reset={reset:<6} seed {seed:>3}: {len(failed)} tasks; {shares}; "
                  f"{failed.sum(axis=1).mean():.2f} failed episodes per task")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent)
