"""python results/navigation-v3/released-loop/counts.py RUN_DIR ...: how many tests, rollbacks and
additions each dgcrl run made, from its results.npz alone.

One line per dgcrl run: its label (as the report gives it, the released code's runs plain), seed, tests, tests passed (each rolls h back by Delta_h),
rollouts added, replays of the guide that passed the adding test (``repeats``, released code
only), tasks trained without a guide (navigation gate: selected r_thr <= -25, released code
only) and the repository's final size (summary.json). Runs made before the released code's loop
have no ``tests`` field: one test per episode, ``rolled_back`` and ``added`` are their counts.
"""
import sys
from pathlib import Path

import numpy as np

from dgcrl_ref.config import stored_curriculum
from dgcrl_ref.io import load_json
from dgcrl_ref.released_loop import NAVIGATION_GATE
from dgcrl_ref.report.variants import label, variant_of


def counts(run: Path) -> dict:
    config, summary = load_json(run / "config.json"), load_json(run / "summary.json")
    with np.load(run / "results.npz", allow_pickle=False) as z:
        t = {name: z[name] for name in z.files}
    reading = stored_curriculum(config)
    if "tests" in t:
        tests, passes, added, repeats = (int(t[k].sum()) for k in ("tests", "passes", "additions", "repeats"))
    else:
        tests, passes, added, repeats = t["rolled_back"].size, int(t["rolled_back"].sum()), int(t["added"].sum()), 0
    gated = int(np.sum(t["initial_thresholds"] <= NAVIGATION_GATE)) if reading == "released-code" else 0
    return {"run": label("dgcrl", variant_of(run / "config.json", config)), "seed": config["seed"], "tests": tests, "passes": passes,
            "added": added, "repeats": repeats, "unguided tasks": gated,
            "repository": summary.get("repository_size", "")}


def main(paths: list[str]) -> None:
    runs = sorted({p.parent for path in paths for p in Path(path).rglob("config.json")
                   if load_json(p)["method"] == "dgcrl" and (p.parent / "results.npz").is_file()})
    rows = sorted((counts(run) for run in runs), key=lambda r: (r["run"], r["seed"]))
    print("| " + " | ".join(rows[0]) + " |")
    print("|---|" + "---:|" * (len(rows[0]) - 1))
    for r in rows:
        print("| " + " | ".join(str(v) for v in r.values()) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
