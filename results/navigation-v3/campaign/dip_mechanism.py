"""What drives DGCRL's learning-curve dip in the navigation-v3 campaign, from the per-episode trace.

    python results/navigation-v3/campaign/dip_mechanism.py [SWEEP_DIR] [--point P] [--seeds S ...]

SWEEP_DIR (default: this folder's nav3-main) holds the runs of sweep point P (default dgcrl;
`dgcrl+curriculum=paper` in nav3-studies for the paper's reading of Algorithm 1) for the given
seeds (default 6, 14, 20, 202, 405). Prints, pooled over the seeds' 50 tasks:

1. the gap r - g (learning-curve point minus the guide's own return) by guide horizon h and
   episode window, with the share of all episodes in each cell: is the gap a matter of h, of
   how long TD3 has trained, or both?
2. per episode window, how often the rollback test passed (h <- h - Delta_h) on episodes with
   h > 0, and the share of those that followed a return below r_thr (allowed only because
   beta_t > 1 and r_thr < 0);
3. the episode at which h first reaches 0 (median and quartiles over tasks and seeds);
4. the guided episodes (h > 0) split by whether h reaches the guide's length L: with h >= L the
   guide's actions run out and the policy in training finishes the episode (under `--curriculum
   paper` h starts at H, above most guides' L), with h < L the policy steers the end only.
"""
import argparse
from pathlib import Path

import numpy as np

SEEDS = (6, 14, 20, 202, 405)
H_BINS = ((0, 0), (1, 5), (6, 10), (11, 20), (21, 40), (41, 100))
WINDOWS = ((1, 10), (11, 17), (18, 30), (31, 60), (61, 100))
FAR_BELOW = 50.0
"""A gap to the guide counted as a bad episode: about 10 times the guides' mean return (-3.8 to
-5.5 on these runs, campaign/curriculum.md)."""


def load(sweep: Path, point: str, seeds: list[int]) -> dict[str, np.ndarray]:
    """(seeds, N, E) arrays of the trace, and g as (seeds, N, 1)."""
    runs = [np.load(sweep / "navigation-v3" / point / f"seed_{s}" / "results.npz",
                    allow_pickle=False) for s in seeds]
    out = {k: np.stack([r[k] for r in runs])
           for k in ("learning_curves", "horizons", "rolled_back", "thresholds", "guide_length")}
    out["g"] = np.stack([r["initial_thresholds"] for r in runs])[:, :, None]
    return out


def main(sweep: Path, point: str, seeds: list[int]) -> None:
    t = load(sweep, point, seeds)
    r, h, rolled, r_thr = t["learning_curves"], t["horizons"], t["rolled_back"].astype(bool), t["thresholds"]
    gap = r - t["g"]
    episode = np.broadcast_to(np.arange(1, r.shape[2] + 1), r.shape)
    print("1. mean gap r - g (share of all episodes), by horizon h (rows) and episode (columns)")
    print("          " + "".join(f"{f'ep {a}-{b}':>18}" for a, b in WINDOWS))
    for lo, hi in H_BINS:
        cells = []
        for a, b in WINDOWS:
            m = (h >= lo) & (h <= hi) & (episode >= a) & (episode <= b)
            cells.append(f"{gap[m].mean():8.1f} ({m.mean():5.1%})" if m.any() else f"{'-':>18}")
        print(f"h {lo:>3}-{hi:<3} " + "".join(f"{c:>18}" for c in cells))
    print("2. rollback test on episodes with h > 0")
    for a, b in WINDOWS:
        window = slice(a - 1, b)
        guided = h[:, :, window] > 0
        passed = rolled[:, :, window] & guided
        below = passed & (r[:, :, window] < r_thr[:, :, window])
        if guided.any():
            print(f"   episodes {a}-{b}: passed on {passed.sum() / guided.sum():.0%} of them; "
                  f"{below.sum() / max(passed.sum(), 1):.0%} of the passes followed r < r_thr")
    first_zero = np.where((h == 0).any(axis=2), np.argmax(h == 0, axis=2) + 1, np.nan)
    print(f"3. h first reaches 0 at episode {np.nanmedian(first_zero):.0f} (median; quartiles "
          f"{np.nanpercentile(first_zero, 25):.0f}-{np.nanpercentile(first_zero, 75):.0f}); "
          f"never on {np.isnan(first_zero).mean():.0%} of the tasks; h at episode 1: mean "
          f"{h[:, :, 0].mean():.1f}")
    print("4. guided episodes (h > 0), by h against the guide's length L")
    for name, m in (("h >= L", (h > 0) & (h >= t["guide_length"])),
                    ("h < L ", (h > 0) & (h < t["guide_length"]))):
        if m.any():
            print(f"   {name}: {m.sum() / (h > 0).sum():.0%} of them; mean gap {gap[m].mean():.1f}, "
                  f"{(gap[m] < -FAR_BELOW).mean():.0%} more than {FAR_BELOW:g} below the guide")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", nargs="?", type=Path, default=Path(__file__).parent / "nav3-main")
    parser.add_argument("--point", default="dgcrl", help="the sweep point's folder name")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    args = parser.parse_args()
    main(args.sweep, args.point, args.seeds)
