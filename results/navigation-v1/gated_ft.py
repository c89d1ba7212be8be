"""python results/navigation-v1/gated_ft.py [SEED...]: where navigation-v1's DGCRL forward
transfer comes from, task group by task group, from the committed dgcrl and reference runs.

Under the released code's loop (the default) a navigation task is guided only when its selected
demonstration clears the gate (SPEC.md section 3, "navigation gate"); the others train plain TD3
with the exploration noise the code's agent holds: table A.1's 0.05 until a task of the sequence
has been guided, then the schedule's last value, 0.01. The reference (TD3 from scratch per task)
always explores with 0.05. The script splits the tasks into gated before the first guided task,
gated after it, and guided, and prints for each the mean learning-curve point of episodes 10-99
(DGCRL and reference) and the FT_i (metrics.forward_transfer_per_task, the run's own ceiling;
the mean leaves out the task whose reference reaches that ceiling, where FT_i is undefined),
for the main runs (learner and buffer reset for every task) and for the runs that reset nothing
(``--reset none``, the released code as committed), each against the same seed's reference.
Nothing is run or fitted; a seed without both committed runs is skipped.
"""
import sys
from pathlib import Path

import numpy as np

from dgcrl_ref import metrics
from dgcrl_ref.io import load_npz

CAMPAIGN = Path(__file__).parent / "campaign"
DGCRL_RUNS = {"both": "nav1-main", "none": "nav1-reset-none"}
"""The dgcrl runs by their --reset setting: the sweep folder each is committed in."""
LATE = 10
"""The first episode of the 'late' part of a task (the dip is over by then on the reference)."""


def groups(guide_index: np.ndarray) -> dict[str, np.ndarray]:
    """The three task groups; a task is guided when any of its episodes followed a guide (the
    runner's own test of ``guided_before``, which sets the gated tasks' noise)."""
    guided = (guide_index >= 0).any(axis=1)
    before = np.zeros_like(guided)
    before[: int(np.argmax(guided)) if guided.any() else len(guided)] = True
    return {"gated, before the first guided task": before,
            "gated, after it": ~guided & ~before, "guided": guided}


def main(seeds: list[int]) -> None:
    print(f"| reset | seed | tasks | n | DGCRL, episodes {LATE}-99 | reference, episodes {LATE}-99 "
          "| median FT_i | mean FT_i |")
    print("|---|---:|---|---:|---:|---:|---:|---:|")
    for reset, sweep in DGCRL_RUNS.items():
        for seed in seeds:
            dgcrl = CAMPAIGN / f"{sweep}/navigation-v1/dgcrl/seed_{seed}/results.npz"
            reference = CAMPAIGN / f"nav1-baselines/navigation-v1/reference/seed_{seed}/results.npz"
            if dgcrl.is_file() and reference.is_file():
                print_seed(reset, seed, load_npz(dgcrl), load_npz(reference))


def print_seed(reset: str, seed: int, ours: dict, theirs: dict) -> None:
    c, b = ours["learning_curves"], theirs["learning_curves"]
    ft = metrics.forward_transfer_per_task(c, b)
    rows = [(name, m) for name, m in groups(ours["guide_index"]).items() if m.any()]
    for name, m in rows + [("all", np.ones(len(c), dtype=bool))]:
        print(f"| {reset} | {seed} | {name} | {m.sum()} | {c[m, LATE:].mean():.1f} "
              f"| {b[m, LATE:].mean():.1f} | {np.median(ft[m]):.2f} | {finite_mean(ft[m])} |")


def finite_mean(ft: np.ndarray) -> str:
    """The mean FT_i over the tasks where it is defined: with the run's own ceiling, the task
    whose reference has the largest area has a zero denominator (metrics: -inf, or NaN at 0/0)."""
    defined = np.isfinite(ft)
    mean = f"{ft[defined].mean():.2f}"
    return mean if defined.all() else f"{mean} ({(~defined).sum()} undefined left out)"


if __name__ == "__main__":
    main([int(s) for s in sys.argv[1:]] or [6, 14, 20, 202, 405])
