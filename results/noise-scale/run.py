"""python results/noise-scale/run.py ENV OUT [TASKS]: TD3 from scratch per task (`reference`)
on a navigation version, seed 6, with the released code's noise scale.

The released code adds its noise as absolute values (SPEC.md section 5, "noise scale on
navigation"): exploration N(0, 0.05) and target smoothing N(0, 0.02) clipped to 0.02, against an
action bound of 0.1. Ours are fractions of the bound, so this run sets the fractions to the
released absolute values over the bound: exploration 0.5, smoothing 0.2 clipped to 0.2. Every
other setting is the committed reference run's of that version (its campaign's baselines sweep),
whose first TASKS tasks are the comparison: same seed, same tasks, only the noise differs.
"""
import dataclasses
import sys
from pathlib import Path

from dgcrl_ref.config import resolve_config
from dgcrl_ref.progress import Progress
from dgcrl_ref.runner import run

BOUND = 0.1
"""The navigation action bound (SPEC.md section 1)."""
RELEASED = {"exploration": 0.05, "policy_noise": 0.02, "noise_clip": 0.02}
"""The released code's absolute noise (DGTD3.py, DG_train.py's navigation agent)."""

if __name__ == "__main__":
    env, out = sys.argv[1], Path(sys.argv[2])
    tasks = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    config = resolve_config(env, "reference", 6, tasks=tasks,
                            exploration_noise=RELEASED["exploration"] / BOUND)
    config = dataclasses.replace(config, td3=dataclasses.replace(
        config.td3, policy_noise=RELEASED["policy_noise"] / BOUND, noise_clip=RELEASED["noise_clip"] / BOUND))
    run(config, out, progress=Progress(tasks * config.episodes, enabled=True),
        command=f"python results/noise-scale/run.py {env} {out} {tasks}")
