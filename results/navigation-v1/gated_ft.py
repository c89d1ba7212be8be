"""python results/navigation-v1/gated_ft.py RUN_FOLDER...: where navigation-v1's DGCRL forward
transfer comes from, task group by task group, from the committed runs under the folders given
(``results/navigation/regenerate.sh`` passes the folders of its tables and writes gated-ft.md).

Under the released code's loop (the default) a navigation task is guided only when its selected
demonstration clears the gate (SPEC.md section 3, "navigation gate"); the others train plain TD3
with the exploration noise the code's agent holds: table A.1's 0.05 until a task of the sequence
has been guided, then the schedule's last value, 0.01. The reference (TD3 from scratch per task)
always explores with 0.05. The script splits the tasks into gated before the first guided task,
gated after it, and guided, and prints for each the mean learning-curve point of episodes 10-99
(DGCRL and reference) and the FT_i, for the main dgcrl runs (learner and buffer reset for every
task), for the runs that reset nothing (``--reset none``, the released code as committed) and
for the diagnostic whose gated tasks explore with 0.05 throughout (``--gated-noise initial``).
FT_i is the report's (``--ft-ceiling shared``: one ceiling over every run of the seed under the
folders given), so the row "all" is the seed's FT in the navigation table and the groups' means,
weighted by their task counts, add up to it. Nothing is run or fitted; a dgcrl run without its
seed's reference is skipped.
"""
import sys

import numpy as np

from dgcrl_ref.io import load_npz
from dgcrl_ref.metrics import mean_over_defined
from dgcrl_ref.report.runs import load_runs
from dgcrl_ref.report.transfer import forward_transfer_by_run, reference_by_run
from dgcrl_ref.trace import tasks_guided

ENV = "navigation-v1"
SHOWN = {"reset both": (), "reset none": (("reset", "none"),),
         "gated noise 0.05": (("gated_noise", "initial"),)}
"""The dgcrl runs shown, by the report's variant of each (the main runs: none)."""
LATE = 10
"""The first episode of the 'late' part of a task (the dip is over by then on the reference)."""

TITLE = """# navigation-v1: DGCRL's forward transfer by task group

Made by `results/navigation/regenerate.sh` (`python results/navigation-v1/gated_ft.py` with the \
folders of the navigation tables) from the committed runs; FT_i as in `table.md` \
(`--ft-ceiling shared`), so each seed's row "all" is its FT there. Seeds with a committed \
reference only. Runs: "reset both", the main runs; "reset none", the runs that reset nothing \
between tasks (`--reset none`); "gated noise 0.05", the main loop whose gated tasks after a guided \
one explore with table A.1's 0.05, as the reference does, not the released code's carried 0.01 \
(`--gated-noise initial`).
"""
"""The head of gated-ft.md."""


def groups(guide_index: np.ndarray) -> dict[str, np.ndarray]:
    """The three task groups; a task is guided when any of its episodes followed a guide (the
    test the runner's ``guided_before`` makes, which sets the gated tasks' noise)."""
    guided = tasks_guided(guide_index)
    before = np.zeros_like(guided)
    before[: int(np.argmax(guided)) if guided.any() else len(guided)] = True
    return {"gated, before the first guided task": before,
            "gated, after it": ~guided & ~before, "guided": guided}


def main(folders: list[str]) -> None:
    runs = [run for run in load_runs(folders) if run.env == ENV]
    ft_by_run, references = forward_transfer_by_run(runs, "shared"), reference_by_run(runs)
    print(TITLE)
    print(f"| run | seed | tasks | n | DGCRL, episodes {LATE}-99 | reference, episodes {LATE}-99 "
          "| median FT_i | mean FT_i |")
    print("|---|---:|---|---:|---:|---:|---:|---:|")
    for shown, variant in SHOWN.items():
        for run in sorted(runs, key=lambda r: r.seed):
            if run.method == "dgcrl" and run.variant == variant and run.key in ft_by_run:
                guide_index = load_npz(run.path / "results.npz")["guide_index"]
                print_seed(shown, run.seed, run.curves, references[run.key].curves,
                           ft_by_run[run.key], guide_index)


def print_seed(shown: str, seed: int, c: np.ndarray, b: np.ndarray, ft: np.ndarray,
               guide_index: np.ndarray) -> None:
    rows = [(name, m) for name, m in groups(guide_index).items() if m.any()]
    for name, m in rows + [("all", np.ones(len(c), dtype=bool))]:
        print(f"| {shown} | {seed} | {name} | {m.sum()} | {c[m, LATE:].mean():.1f} "
              f"| {b[m, LATE:].mean():.1f} | {np.median(ft[m]):.2f} | {mean_text(ft[m])} |")


def mean_text(ft: np.ndarray) -> str:
    """The mean FT_i as the report takes it (:func:`dgcrl_ref.metrics.mean_over_defined`:
    undefined, 0/0, entries left out), saying how many were left out."""
    undefined = int(np.isnan(ft).sum())
    mean = f"{mean_over_defined(ft):.2f}"
    return f"{mean} ({undefined} undefined left out)" if undefined else mean


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__.splitlines()[0])
    main(sys.argv[1:])
