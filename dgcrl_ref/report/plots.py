"""Return plots: IQM over seeds with a stratified bootstrap band, one column per env, one line
per (method, variant); unfinished runs count with their finished tasks."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from dgcrl_ref import metrics, stats
from dgcrl_ref.report.output import save_figure
from dgcrl_ref.report.runs import REFERENCE, Run, groups
from dgcrl_ref.report.text import counted
from dgcrl_ref.report.unfinished import task_span

#: Longer curves are averaged over bins of consecutive episodes before the bootstrap (plots only).
MAX_PLOT_POINTS = 1000


def iqm_band(curves: np.ndarray, reps: int, seed: int) -> stats.Interval:
    """Per-point IQM over seeds of (seeds, points) curves, seeds resampled within each point."""
    return stats.stratified_bootstrap_ci(
        curves, {"iqm": lambda x: stats.iqm(x, axis=0)}, reps=reps, rng=np.random.default_rng(seed)
    )["iqm"]


def _binned(curves: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Episode numbers (1-based bin centres) and curves averaged over runs of consecutive
    episodes, with the fewest equal bins (the last may be shorter) that give <= max_points."""
    episodes = curves.shape[1]
    width = -(-episodes // max_points)
    starts = np.arange(0, episodes, width)
    counts = np.diff(np.append(starts, episodes))
    return starts + (counts + 1) / 2, np.add.reduceat(curves, starts, axis=1) / counts


def line_name(label: str, seeds: int, tasks: int) -> str:
    """A legend entry: the line's label, how many seeds it averages and over how many tasks."""
    return f"{label} ({counted([seeds], 'seed')}, {counted([tasks], 'task')})"


def plot_panel(ax, series: dict[str, np.ndarray], colors: dict[str, str], reps: int, seed: int,
               names: dict[str, str]) -> None:
    """One line per ``series`` entry (seeds, points): its IQM over seeds and the 95% bootstrap
    band, in ``colors[label]``, labelled ``names.get(label, label)``."""
    for label, curves in series.items():
        x, binned = _binned(curves, MAX_PLOT_POINTS)
        band = iqm_band(binned, reps, seed)
        ax.plot(x, band.point, label=names.get(label, label), color=colors[label], linewidth=1.2)
        ax.fill_between(x, band.lower, band.upper, color=colors[label], alpha=0.25, linewidth=0)


def _sequence(group: list[Run]) -> tuple[np.ndarray, str]:
    """(seeds, k E) returns over the first k tasks, those every run of ``group`` finished, and
    the legend's note when k is short of the tasks the runs were started for."""
    done = min(run.tasks_done for run in group)
    curves = np.stack([run.curves[:done].ravel() for run in group])
    planned = max(run.tasks for run in group)
    return curves, "" if done == planned else f" ({task_span(1, done)} of {planned})"


def plot_returns(runs: list[Run], base: Path, *, reps: int = 2000, seed: int = 0) -> list[Path]:
    """PNG and PDF of returns per env (columns), IQM over seeds with a 95% bootstrap band.

    Top row: Avg. Return r_j = 1/N sum_i r_{i,j} (:func:`metrics.average_return_curve`) against
    the episode index j within a task, over each run's finished tasks. Bottom row: the return of
    each episode against the global episode index across the task sequence (task i's episodes at
    (i-1) E + 1 .. i E), over the tasks every run of the line finished (the legend says when
    that is fewer than N); a curve longer than MAX_PLOT_POINTS is first averaged over bins of
    consecutive episodes.
    Returns the written paths; raises ImportError when matplotlib is missing.
    """
    from matplotlib.figure import Figure

    grouped = groups(runs)
    envs = sorted({env for env, _, _ in grouped})
    labels = list(dict.fromkeys(g[0].label for g in sorted(
        grouped.values(), key=lambda g: (g[0].method == REFERENCE, g[0].method, g[0].variant))))
    colors = {label: f"C{k % 10}" for k, label in enumerate(labels)}
    fig = Figure(figsize=(5.0 * len(envs), 7.0), layout="constrained")
    axes = fig.subplots(2, len(envs), squeeze=False)
    for col, env in enumerate(envs):
        mine = {g[0].label: g for (e, _, _), g in grouped.items() if e == env}
        top = {k: np.stack([metrics.average_return_curve(r.curves) for r in g]) for k, g in mine.items()}
        bottom = {k: _sequence(g) for k, g in mine.items()}
        plot_panel(axes[0, col], top, colors, reps, seed, {})
        plot_panel(axes[1, col], {k: curves for k, (curves, _) in bottom.items()}, colors, reps,
                   seed, {k: k + note for k, (_, note) in bottom.items()})
        axes[0, col].set(
            title=env, xlabel="episode within task", ylabel="avg. return over tasks (IQM over seeds)"
        )
        axes[1, col].set(xlabel="global episode index", ylabel="return (IQM over seeds)")
        axes[0, col].legend(fontsize="small")
        axes[1, col].legend(fontsize="small")
    return save_figure(fig, base)
