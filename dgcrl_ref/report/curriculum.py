"""``python -m dgcrl_ref.report.curriculum RUN_DIR ... --out BASE``: what the curriculum did in
dgcrl runs, read from their per-episode trace (SPEC.md section 3, "Trace"): the guide horizon
over episodes, the repository's size over tasks, the learning-curve dip and the tasks that end
worst (BASE.md, BASE.json, BASE.png, BASE.pdf; without --out the table goes to stdout).

The dip of one run. With r_{i,j} the learning-curve point of episode j on task i (line 10) and
g_i = r_thr,i right after guide selection (line 4: the chosen guide's own return on task i), the
gap curve is d_j = 1/N sum_i (r_{i,j} - g_i), over the tasks the run finished:

- depth = min_j d_j (how far below its guide the mixed policy falls, averaged over tasks), at
  episode j* = argmin_j d_j;
- width = the episodes j with d_j < depth / 2 (the dip's width at half its depth);
- rollbacks below r_thr: the episodes whose rollback test passed (h <- h - Delta_h, line 13)
  although r < r_thr. The test is r >= beta_t r_thr, so that happens only when beta_t > 1 and
  r_thr < 0: the horizon shrinks after an episode worse than the guide. Their share of all
  rollbacks, and of the rollbacks in the dip's episodes, says how much this rule drives the dip.

Unfinished runs count with the tasks their checkpoint holds; runs of other methods are skipped
(they have no curriculum).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dgcrl_ref import checkpoint, commandline
from dgcrl_ref.io import load_json, load_npz
from dgcrl_ref.report.files import ReportError, arrays_of, read
from dgcrl_ref.report.output import bundle_parser, save_figure, write_bundle
from dgcrl_ref.report.plots import line_name, plot_panel
from dgcrl_ref.report.captions import context_lines
from dgcrl_ref.report.runs import Run, context_texts, load_runs
from dgcrl_ref.report.unfinished import checkpoint_folder
from dgcrl_ref.report.variants import PLAIN_CURRICULUM
from dgcrl_ref.repository import Repository

PROG = "python -m dgcrl_ref.report.curriculum"
GUIDED_METHOD = "dgcrl"
#: The trace fields read (the learning curve, the guide horizon and the decisions).
FIELDS = ("learning_curves", "horizons", "thresholds", "rolled_back", "added", "initial_thresholds",
          "p_final")
#: Tasks listed in "where it ends worst".
WORST_TASKS = 5


@dataclass(frozen=True)
class Traced:
    """One dgcrl run's trace over its k finished tasks."""

    run: Run
    r: np.ndarray
    """(k, E) learning-curve points r_{i,j}."""
    h: np.ndarray
    """(k, E) guide horizon of each episode."""
    r_thr: np.ndarray
    """(k, E) r_thr of each episode's tests."""
    rolled_back: np.ndarray
    """(k, E) the rollback test passed."""
    g: np.ndarray
    """(k,) r_thr right after guide selection."""
    sizes: np.ndarray
    """(k,) repository size after each task."""
    added: np.ndarray
    """(k,) demonstrations each task added (the first task's: its size less the initial set's)."""
    p_final: np.ndarray | None
    """(N,) p_i(T) (None: unfinished)."""


def _trace_file(run: Run) -> tuple[Path, dict, Path | None]:
    """(the .npz holding the trace, its arrays, the repository saved with it or None)."""
    if run.finished:
        path = run.path / "results.npz"
        return path, read(path, load_npz), None
    config = read(run.path / "config.json", load_json)
    _, folder = checkpoint_folder(run.path, config)
    return folder / "arrays.npz", read(folder / "arrays.npz", load_npz), folder / checkpoint.REPOSITORY


def _initial_size(run: Run, repository: Path | None, added: int) -> int:
    """Demonstrations before the first task: the saved repository's size less those added."""
    if repository is None:
        summary = read(run.path / "summary.json", load_json)
        final = summary.get("repository_size") if isinstance(summary, dict) else None
        if not isinstance(final, int):
            raise ReportError(f"{run.path / 'summary.json'}: no repository_size")
    else:
        try:
            final = len(Repository.load(repository))
        except (OSError, ValueError) as err:
            raise ReportError(str(err)) from err
    return final - added


def load_traced(run: Run) -> Traced:
    path, arrays, repository = _trace_file(run)
    names = FIELDS if run.finished else FIELDS[:-1]
    got = dict(zip(names, arrays_of(path, arrays, names)))
    k = run.tasks_done
    part = {name: got[name][:k] for name in names if name != "p_final"}
    shapes = {name: a.shape for name, a in part.items()}
    expected = dict.fromkeys(shapes, run.curves.shape) | {"initial_thresholds": run.curves.shape[:1]}
    if shapes != expected:
        wrong = next(name for name in shapes if shapes[name] != expected[name])
        raise ReportError(f"{path}: {wrong} has shape {shapes[wrong]}, expected {expected[wrong]} "
                          f"(the finished tasks' learning_curves {run.curves.shape})")
    # Runs made since 2026-12-19 count each task's additions (the released code's loop can add
    # several in one episode); older ones flag episodes that added one.
    counts = arrays.get("additions")
    added = (counts[:k] if counts is not None else part["added"]).sum(axis=1)
    sizes = _initial_size(run, repository, int(added.sum())) + np.cumsum(added)
    return Traced(run, part["learning_curves"], part["horizons"], part["thresholds"],
                  part["rolled_back"].astype(bool), part["initial_thresholds"], sizes,
                  added.astype(int), got.get("p_final"))


def load_traced_runs(paths, seeds: tuple[int, ...] = (),
                     plain_curriculum: str = PLAIN_CURRICULUM) -> list[Traced]:
    """Every dgcrl run at or below ``paths`` (of ``seeds``, when given), those of
    ``plain_curriculum`` unlabelled, labelled as the report's tables label them (settings every
    run of an env shares are its context); ReportError when there is none."""
    runs = load_runs(paths, seeds, plain_curriculum)
    traced = [load_traced(run) for run in runs if run.method == GUIDED_METHOD]
    if not traced:
        raise ReportError(f"no {GUIDED_METHOD} runs under {', '.join(map(str, paths))}")
    return sorted(traced, key=lambda t: (t.run.env, t.run.variant, t.run.seed))


# --------------------------------------------------------------------------- the dip


def gap_curve(t: Traced, tasks: int | None = None) -> np.ndarray:
    """d_j = mean over tasks (the first ``tasks``; default all) of r_{i,j} - g_i."""
    return (t.r[:tasks] - t.g[:tasks, None]).mean(axis=0)


def dip(t: Traced) -> dict:
    """Depth, its episode, width at half depth and the rollbacks below r_thr (module docstring)."""
    d = gap_curve(t)
    depth = float(d.min())
    in_dip = d < depth / 2 if depth < 0 else np.zeros_like(d, dtype=bool)
    below = t.rolled_back & (t.r < t.r_thr)
    rollbacks, rollbacks_in_dip = int(t.rolled_back.sum()), int(t.rolled_back[:, in_dip].sum())
    return {"env": t.run.env, "label": t.run.label, "seed": t.run.seed, "tasks": t.run.tasks_done,
            "guide_return": float(t.g.mean()), "depth": depth, "at_episode": int(d.argmin()) + 1,
            "width": int(in_dip.sum()), "rollbacks": rollbacks,
            "below_share": float(below.sum() / rollbacks) if rollbacks else None,
            "below_share_in_dip": (float(below[:, in_dip].sum() / rollbacks_in_dip)
                                   if rollbacks_in_dip else None)}


def worst_tasks(group: list[Traced]) -> list[dict]:
    """The tasks with the lowest mean p_i(T) over a group's finished runs, with what their trace
    says: the guide's return g_i, the last horizon, demonstrations added."""
    done = [t for t in group if t.p_final is not None]
    if not done:
        return []
    p = np.stack([t.p_final for t in done])
    rows = []
    for i in np.argsort(p.mean(axis=0))[:WORST_TASKS]:
        rows.append({"task": int(i) + 1, "p_final": float(p[:, i].mean()),
                     "p_final_range": [float(p[:, i].min()), float(p[:, i].max())],
                     "guide_return": float(np.mean([t.g[i] for t in done])),
                     "last_horizon": float(np.mean([t.h[i, -1] for t in done])),
                     "added": float(np.mean([t.added[i] for t in done]))})
    return rows


def _groups(traced: list[Traced]) -> dict[tuple, list[Traced]]:
    out: dict[tuple, list[Traced]] = {}
    for t in traced:
        out.setdefault((t.run.env, t.run.label), []).append(t)
    return out


def _num(x, digits=2) -> str:
    return "" if x is None else f"{x:.{digits}f}"


def _count(x: float) -> str:
    """A count, or a mean of counts over seeds: an integer when it is one (85, not 85.0)."""
    return f"{x:.0f}" if float(x).is_integer() else f"{x:.1f}"


def markdown(traced: list[Traced]) -> str:
    lines = ["| env | run | seed | tasks | mean guide return g | dip depth | at episode | "
             "width (episodes) | rollbacks | below r_thr: all | below r_thr: in the dip |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for t in traced:
        m = dip(t)
        lines.append(f"| {m['env']} | {m['label']} | {m['seed']} | {m['tasks']} | "
                     f"{_num(m['guide_return'])} | {_num(m['depth'])} | {m['at_episode']} | "
                     f"{m['width']} | {m['rollbacks']} | {_num(m['below_share'])} | "
                     f"{_num(m['below_share_in_dip'])} |")
    for (env, label), group in _groups(traced).items():
        rows = worst_tasks(group)
        if rows:
            lines += ["", f"Tasks where {label} ends worst on {env} (mean p_i(T) over "
                      f"{sum(t.p_final is not None for t in group)} finished seeds):", "",
                      "| task | p_i(T) mean | range over seeds | guide return g_i | last horizon | "
                      "demonstrations added |", "|---:|---:|---|---:|---:|---:|"]
            lines += [f"| {r['task']} | {r['p_final']:.2f} | [{r['p_final_range'][0]:.2f}, "
                      f"{r['p_final_range'][1]:.2f}] | {r['guide_return']:.2f} | "
                      f"{r['last_horizon']:.1f} | {_count(r['added'])} |" for r in rows]
    shared = context_texts([t.run for t in traced])
    if shared:
        lines += ["", *context_lines(shared)]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- figure


def plot(traced: list[Traced], base: Path, *, reps: int, seed: int) -> list[Path]:
    """Per env (rows): mean guide horizon over episodes, repository size over tasks and the gap
    d_j over episodes; lines per run label, IQM over seeds with a 95% bootstrap band, over the
    tasks every run of the line finished."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    grouped = _groups(traced)
    envs = sorted({env for env, _ in grouped})
    fig = Figure(figsize=(13.0, 3.4 * len(envs)), layout="constrained")
    axes = fig.subplots(len(envs), 3, squeeze=False)
    panels = (("guide horizon h (mean over tasks)", "episode within task", lambda t, k: t.h[:k].mean(axis=0)),
              ("repository size", "task", lambda t, k: t.sizes[:k].astype(float)),
              ("gap d_j = r - g (mean over tasks)", "episode within task", gap_curve))
    for row, env in enumerate(envs):
        for k, ((_, label), group) in enumerate((g for g in grouped.items() if g[0][0] == env)):
            done = min(t.run.tasks_done for t in group)
            for ax, (ylabel, xlabel, series) in zip(axes[row], panels):
                plot_panel(ax, {label: np.stack([series(t, done) for t in group])},
                           {label: f"C{k % 10}"}, reps, seed,
                           {label: line_name(label, len(group), done)})
                ax.set(title=env, xlabel=xlabel, ylabel=ylabel)
        axes[row, 0].legend(fontsize="x-small")
        axes[row, 1].yaxis.set_major_locator(MaxNLocator(integer=True))  # sizes are counts
        low, high = axes[row, 1].get_ylim()
        if high - low < 2:  # a flat size (nothing added): a range the integer ticks can mark
            axes[row, 1].set_ylim(np.floor(low) - 1, np.ceil(high) + 1)
    return save_figure(fig, base)


def _run(argv: list[str]) -> int:
    args = bundle_parser(PROG, __doc__.split("\n\n")[0]).parse_args(argv)
    traced = load_traced_runs(args.run_dirs, tuple(args.seeds), args.plain_curriculum)
    table = markdown(traced)
    numbers = {"dips": [dip(t) for t in traced],
               "worst_tasks": {f"{env} {label}": worst_tasks(g)
                               for (env, label), g in _groups(traced).items()}}
    write_bundle(args.out, table, numbers,
                 lambda base: plot(traced, base, reps=args.reps, seed=args.seed))
    return 0


def main(argv: list[str] | None = None) -> int:
    return commandline.run_command(PROG, lambda: _run(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
