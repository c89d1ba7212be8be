"""``python -m dgcrl_ref.report.figure RUN_DIR ... --out BASE``: the paper's "average return per
episode" figure, one panel per experiment (BASE.md, BASE.json, BASE.png, BASE.pdf; without
--out the table goes to stdout).

Every line is the Avg. Return curve r_j = 1/N sum_i r_{i,j} (:func:`metrics.average_return_curve`,
the mean over tasks of episode j's training return) against the episode j within a task, IQM
over the line's seeds with a 95% stratified bootstrap band. One row per env; its panels:

- **methods**: the plain run of every method (no variant), the reference included;
- **ablation-reset**, **sensitivity**, **curriculum**: the columns of the paper's layout of that
  name (:func:`~dgcrl_ref.report.layouts.columns`; plain dgcrl stands for "both", "1.0" and
  the ``--plain-curriculum`` reading), drawn only when a run of one of its variants is there.

The table gives, per line, the seeds, the tasks every seed finished (the curves average over
those), and the IQM over seeds of the curve's first point, its lowest point (the dip) with
its episode, its last point and its mean over the episodes.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from dgcrl_ref import commandline, metrics, stats
from dgcrl_ref.report.layouts import columns
from dgcrl_ref.report.output import bundle_parser, save_figure, write_bundle
from dgcrl_ref.report.plots import line_name, plot_panel
from dgcrl_ref.report.runs import Run, groups, load_runs
from dgcrl_ref.report.variants import PLAIN_CURRICULUM

PROG = "python -m dgcrl_ref.report.figure"
METHODS_PANEL = "methods"
STUDY_PANELS = ("ablation-reset", "sensitivity", "curriculum")


def panels(runs: list[Run], plain_curriculum: str = PLAIN_CURRICULUM) -> dict[tuple[str, str], dict[str, list[Run]]]:
    """{(env, panel): {line title: runs}}, envs sorted, panels in the order of the module
    docstring, a study panel only when one of its variants has runs (``plain_curriculum``: the
    reading of the runs loaded as plain)."""
    grouped = groups(runs)
    out: dict[tuple[str, str], dict[str, list[Run]]] = {}
    for env in sorted({env for env, _, _ in grouped}):
        out[env, METHODS_PANEL] = {method: g for (e, method, variant), g in sorted(grouped.items())
                                   if e == env and variant == ()}
        for name in STUDY_PANELS:
            study = columns(name, plain_curriculum)
            lines = {c.title: grouped[env, c.method, c.variant] for c in study
                     if (env, c.method, c.variant) in grouped}
            if any(c.variant and c.title in lines for c in study):
                out[env, name] = lines
    return {key: lines for key, lines in out.items() if lines}


def average_curves(group: list[Run]) -> tuple[np.ndarray, int]:
    """(seeds, E) Avg. Return curves over the first k tasks, those every run finished; and k."""
    done = min(run.tasks_done for run in group)
    return np.stack([metrics.average_return_curve(run.curves[:done]) for run in group]), done


def line_numbers(curves: np.ndarray) -> dict:
    """The first, lowest and last point of the IQM-over-seeds curve, the episode (1-based) of
    the lowest, and the IQM over seeds of each seed's mean over the episodes."""
    iqm_curve = stats.iqm(curves, axis=0)
    means = curves.mean(axis=1, keepdims=True)
    return {"first": float(iqm_curve[0]), "lowest": float(iqm_curve.min()),
            "lowest_at_episode": int(iqm_curve.argmin()) + 1, "last": float(iqm_curve[-1]),
            "mean": stats.iqm(means)}


def numbers(runs: list[Run], plain_curriculum: str = PLAIN_CURRICULUM) -> list[dict]:
    rows = []
    for (env, panel), lines in panels(runs, plain_curriculum).items():
        for title, group in lines.items():
            curves, done = average_curves(group)
            rows.append({"env": env, "panel": panel, "line": title, "seeds": len(group),
                         "tasks": done, **line_numbers(curves)})
    return rows


def markdown(rows: list[dict]) -> str:
    lines = ["Avg. return over tasks per episode, IQM over seeds: its first point, its lowest "
             "point (the dip) and that episode, its last point, its mean over the episodes.", "",
             "| env | panel | line | seeds | tasks | first | lowest | at episode | last | mean |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['env']} | {r['panel']} | {r['line']} | {r['seeds']} | {r['tasks']} | "
              f"{r['first']:.2f} | {r['lowest']:.2f} | {r['lowest_at_episode']} | {r['last']:.2f} | "
              f"{r['mean']:.2f} |" for r in rows]
    return "\n".join(lines) + "\n"


def plot(runs: list[Run], base: Path, *, reps: int, seed: int,
         plain_curriculum: str = PLAIN_CURRICULUM) -> list[Path]:
    """One row per env, one panel per experiment with runs (module docstring)."""
    from matplotlib.figure import Figure

    by_panel = panels(runs, plain_curriculum)
    envs = sorted({env for env, _ in by_panel})
    width = max(sum(e == env for e, _ in by_panel) for env in envs)
    fig = Figure(figsize=(4.6 * width, 3.6 * len(envs)), layout="constrained")
    axes = fig.subplots(len(envs), width, squeeze=False)
    for row, env in enumerate(envs):
        mine = [(panel, lines) for (e, panel), lines in by_panel.items() if e == env]
        for col, (panel, lines) in enumerate(mine):
            ax = axes[row, col]
            averaged = {title: average_curves(group) for title, group in lines.items()}
            plot_panel(ax, {title: curves for title, (curves, _) in averaged.items()},
                       {title: f"C{k % 10}" for k, title in enumerate(lines)}, reps, seed,
                       {title: line_name(title, len(lines[title]), done)
                        for title, (_, done) in averaged.items()})
            ax.set(title=f"{env}: {panel}", xlabel="episode within task",
                   ylabel="avg. return over tasks (IQM over seeds)")
            ax.legend(fontsize="x-small")
        for col in range(len(mine), width):
            axes[row, col].set_axis_off()
    return save_figure(fig, base)


def _run(argv: list[str]) -> int:
    args = bundle_parser(PROG, __doc__.split("\n\n")[0]).parse_args(argv)
    runs = load_runs(args.run_dirs, tuple(args.seeds), args.plain_curriculum)
    rows = numbers(runs, args.plain_curriculum)
    write_bundle(args.out, markdown(rows), rows,
                 lambda base: plot(runs, base, reps=args.reps, seed=args.seed,
                                   plain_curriculum=args.plain_curriculum))
    return 0


def main(argv: list[str] | None = None) -> int:
    return commandline.run_command(PROG, lambda: _run(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
