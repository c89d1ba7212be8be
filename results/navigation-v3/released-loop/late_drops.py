"""The late drops of the faithful loop's mean curve (episodes 49-50 and 66-67), from the trace.

    python results/navigation-v3/released-loop/late_drops.py > results/navigation-v3/released-loop/late_drops.md

Under the released code's loop a test comes every 100 environment steps of a task. On a task
whose goal lies a few steps from the start, the guide reaches it in L steps (L = 3 or 4) and
every episode lasts L steps, so the tests come every 100 / L episodes: the second one after
episode 49 (L = 4) or 66 (L = 3). For each seed and window this prints the drop of the mean
curve (the mean over the 50 tasks of the learning-curve point, last episode of the window minus
the episode before it), the tasks whose horizon h went from above 0 to 0 inside the window,
their guides' lengths, and their share of the drop (their summed change / 50).
"""
from pathlib import Path

import numpy as np

RUNS = Path(__file__).resolve().parent / "nav3-faithful" / "navigation-v3" / "dgcrl"
SEEDS = (6, 14, 20, 202, 405)
WINDOWS = ((48, 50), (65, 67))
"""(episode before, last episode), 0-based."""


def rows():
    for seed in SEEDS:
        r = np.load(RUNS / f"seed_{seed}" / "results.npz")
        curve, h, length = r["learning_curves"], r["horizons"], r["guide_length"]
        for before, last in WINDOWS:
            change = curve[:, last] - curve[:, before]
            hit = [i for i in range(len(curve)) if h[i, before] > 0 and h[i, last] == 0]
            yield (seed, f"{before}-{last}", change.mean(), hit,
                   [int(length[i, before]) for i in hit], change[hit].sum() / len(curve))


if __name__ == "__main__":
    print("| seed | episodes | mean curve change | tasks whose h reached 0 | their guides' L | their share |")
    print("|---:|---|---:|---|---|---:|")
    for seed, window, mean, hit, lengths, share in rows():
        print(f"| {seed} | {window} | {mean:.1f} | {', '.join(map(str, hit))} | "
              f"{', '.join(map(str, lengths))} | {share:.1f} |")
