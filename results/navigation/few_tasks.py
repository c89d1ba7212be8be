"""python results/navigation/few_tasks.py RUN_FOLDER...: how few tasks make the differences in
AP (and forgetting) between navigation DGCRL runs, from the committed runs under the folders
given (``results/navigation/regenerate.sh`` passes the folders of its tables and writes
few-tasks.md).

Two tables, nothing run or fitted:

1. **Each seed's AP and the tasks that move it**, for the plain dgcrl runs (the main tables'
   rows) of every navigation version: AP = mean_i p_i(T), and the tasks where the seed's p_i(T)
   lies furthest from that task's median over the seeds, with their share of AP (the sum of
   their departures divided by N).
2. **The tasks no main run guides**, per version: the tasks that the released code's
   navigation gate leaves unguided in every plain dgcrl run of the env (a task is guided when any
   of its episodes followed a guide, ``trace.tasks_guided``), and, when they are at most
   :data:`SHOWN`, every dgcrl run's (every variant's) p_i(i Delta) and p_i(T) there, its AP and
   forgetting, and both without those tasks.
"""
import sys

import numpy as np

from dgcrl_ref import metrics
from dgcrl_ref.io import load_npz
from dgcrl_ref.report.runs import Run, groups, load_runs
from dgcrl_ref.report.variants import label
from dgcrl_ref.trace import tasks_guided

SHOWN = 3
"""How many of a seed's largest departures from the task medians table 1 lists, and the most
never-guided tasks table 2 lists values for."""

TITLE = """# How few tasks make the differences between navigation DGCRL runs

Made by `results/navigation/regenerate.sh` (`python results/navigation/few_tasks.py` with the \
folders of the navigation tables) from the committed runs; nothing is run. p_i(T): the \
evaluation after the last task, p_i(i Delta): right after task i (the tables' default \
readings); AP = mean_i p_i(T), forgetting = mean_i [p_i(i Delta) - p_i(T)].
"""
"""The head of few-tasks.md."""


def dgcrl_runs(runs: list[Run], env: str, plain_only: bool) -> list[Run]:
    """The env's finished dgcrl runs (only the plain ones when ``plain_only``), in the report's
    order (:func:`dgcrl_ref.report.runs.groups`: plain first, then by variant; by seed)."""
    return [r for (e, method, variant), group in groups(runs).items()
            if e == env and method == "dgcrl" and not (plain_only and variant)
            for r in group if r.finished]


def departures_table(runs: list[Run], envs: list[str]) -> None:
    print("\n## Each seed's AP and the tasks that move it\n")
    print(f"The {SHOWN} tasks where a seed's p_i(T) lies furthest from the task's median over the "
          "env's plain dgcrl runs (task: the seed's value / the median), and their departures' "
          "sum over N, the share of AP they make.\n")
    print("| env | seed | AP | tasks furthest from the median | their share of AP |")
    print("|---|---:|---:|---|---:|")
    for env in envs:
        plain = dgcrl_runs(runs, env, plain_only=True)
        if len(plain) < 2:
            continue
        finals = np.stack([r.p_final for r in plain])
        departure = finals - np.median(finals, axis=0)
        for run, final, d in zip(plain, finals, departure):
            furthest = np.argsort(-np.abs(d), kind="stable")[:SHOWN]
            tasks = ", ".join(f"{i + 1}: {final[i]:.1f} / {final[i] - d[i]:.1f}" for i in furthest)
            print(f"| {env} | {run.seed} | {final.mean():.2f} | {tasks} | {d[furthest].sum() / len(d):+.2f} |")


def unguided_table(runs: list[Run], envs: list[str]) -> None:
    print("\n## The tasks no main run guides\n")
    for env in envs:
        every = dgcrl_runs(runs, env, plain_only=False)
        if not every:
            continue
        guided = {r.key: tasks_guided(load_npz(r.path / "results.npz")["guide_index"]) for r in every}
        plain = [guided[r.key] for r in every if not r.variant]
        never = ~np.any(np.stack(plain), axis=0) if plain else np.zeros(every[0].tasks, dtype=bool)
        tasks = ", ".join(str(i + 1) for i in np.flatnonzero(never))
        if not never.any():
            print(f"{env}: every task is guided in some main run ({len(plain)} runs).\n")
            continue
        if never.sum() > SHOWN:
            print(f"{env}: no main run ({len(plain)} runs) guides tasks {tasks} ({never.sum()} "
                  "tasks; not tabulated).\n")
            continue
        print(f"{env}: no main run ({len(plain)} runs) guides task(s) {tasks}; every dgcrl run "
              "there:\n")
        print("| run | seed | guided tasks | p_i(i Delta) there | p_i(T) there | AP | AP without them "
              "| forgetting | forgetting without them |")
        print("|---|---:|---:|---|---|---:|---:|---:|---:|")
        for run in every:
            forgetting = metrics.forgetting_per_task(run.p_end_of_task, run.p_final)
            print(f"| {label(run.method, run.variant)} | {run.seed} | {int(guided[run.key].sum())} "
                  f"| {values_text(run.p_end_of_task[never])} | {values_text(run.p_final[never])} "
                  f"| {run.p_final.mean():.2f} | {run.p_final[~never].mean():.2f} "
                  f"| {forgetting.mean():.2f} | {forgetting[~never].mean():.2f} |")
        print()


def values_text(values: np.ndarray) -> str:
    return ", ".join(f"{v:.1f}" for v in values)


def main(folders: list[str]) -> None:
    runs = load_runs(folders)
    envs = sorted({r.env for r in runs if r.env.startswith("navigation")})
    print(TITLE)
    departures_table(runs, envs)
    unguided_table(runs, envs)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__.splitlines()[0])
    main(sys.argv[1:])
