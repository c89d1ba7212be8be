"""Command line of ``python -m dgcrl_ref report``: options, input checks and the entry point.

Every bad input (options, paths, run files, a bootstrap too large for memory) stops before any
computation with one line ``python -m dgcrl_ref report: error: ...`` on stderr and exit code 2;
the exit codes are every command's (:mod:`dgcrl_ref.errors`).
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

from dgcrl_ref import commandline, provenance
from dgcrl_ref.io import save_bytes
from dgcrl_ref.report.output import add_plain_curriculum
from dgcrl_ref.report.plots import MAX_PLOT_POINTS, plot_returns
from dgcrl_ref.report.rows import build_report
from dgcrl_ref.report.sweeps import missing_points
from dgcrl_ref.report.runs import ReportError, Run, groups, load_runs
from dgcrl_ref.report.settings import FINAL_READINGS, FORGETTING_READINGS, FT_CEILINGS, LAYOUTS, UNITS, Settings
from dgcrl_ref.report.tables import FORMATTERS

PROG = "python -m dgcrl_ref report"
#: A bootstrap whose estimated size exceeds this share of the physical memory is refused.
MEMORY_SHARE = 0.5


def _choices_help(choices: dict[str, str], default: str) -> str:
    return "; ".join(f"{name}{' (default)' if name == default else ''}: {text}"
                     for name, text in choices.items())


def _parser() -> commandline.ArgumentParser:
    defaults = Settings()
    p = commandline.ArgumentParser(prog=PROG, description="Tables (markdown, LaTeX, CSV) and return plots from finished and unfinished runs.")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run directories or folders containing them")
    p.add_argument("--format", choices=sorted(FORMATTERS), default="markdown")
    p.add_argument("--out", type=Path, help="table file (default: stdout); plots go beside it")
    p.add_argument("--plot-dir", type=Path, help="folder for returns.png/.pdf (default: beside --out)")
    p.add_argument("--reps", type=commandline.positive_int, default=defaults.reps, help="bootstrap replicates (default 2000)")
    p.add_argument("--seed", type=commandline.seed, default=defaults.seed, help="bootstrap seed (default 0)")
    p.add_argument("--unit", choices=list(UNITS), default=defaults.unit,
                   help=_choices_help(UNITS, defaults.unit))
    p.add_argument("--ft-ceiling", choices=list(FT_CEILINGS), default=defaults.ft_ceiling,
                   help="max(A, AUC^b) of FT: " + _choices_help(FT_CEILINGS, defaults.ft_ceiling))
    p.add_argument("--forgetting", choices=list(FORGETTING_READINGS), default=defaults.forgetting,
                   help="p_i(i Delta) of F_i: " + _choices_help(FORGETTING_READINGS, defaults.forgetting))
    p.add_argument("--final", choices=list(FINAL_READINGS), default=defaults.final,
                   help="p_i(T) of AP and F_i: " + _choices_help(FINAL_READINGS, defaults.final))
    p.add_argument("--layout", choices=list(LAYOUTS), default=defaults.layout,
                   help=_choices_help(LAYOUTS, defaults.layout))
    p.add_argument("--paper", action="store_true",
                   help="show the paper's published values (Yang et al.) beside ours")
    commandline.add_seeds_filter(p)
    add_plain_curriculum(p)
    return p


# --------------------------------------------------------------------------- input checks


def _check_output(path: Path | None, option: str, *, folder: bool) -> None:
    """``path`` can be created or replaced: not of the wrong kind, below a writable folder."""
    if path is None:
        return
    if path.is_dir() and not folder:
        raise ReportError(f"{option} {path}: is a directory; give a file name")
    if path.exists() and folder and not path.is_dir():
        raise ReportError(f"{option} {path}: exists and is not a directory")
    ancestor = path if folder and path.is_dir() else path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ReportError(f"{option} {path}: cannot be created, {ancestor} is a file")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ReportError(f"{option} {path}: cannot be written, no write permission in {ancestor}")


def _bytes_text(count: float) -> str:
    units = ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB")
    power = 0
    while count >= 1024 and power < len(units) - 1:
        count, power = count / 1024, power + 1
    return f"{count:.3g} {units[power]}"


def _check_memory(reps: int, scores: int) -> None:
    """Refuse when reps x scores x 8 bytes (one float64 per resampled score and replicate)
    exceeds MEMORY_SHARE of the physical memory."""
    memory = provenance.physical_memory()
    needed = reps * scores * 8
    if memory is not None and needed > MEMORY_SHARE * memory:
        raise ReportError(
            f"--reps {reps}: the bootstrap would need about {_bytes_text(needed)} ({reps} replicates x "
            f"{scores} scores x 8 bytes), more than half of this machine's {_bytes_text(memory)}")


def _largest_scores(runs: list[Run], unit: str, plots: bool) -> int:
    """The most scores one bootstrap resamples: a group's score matrix, or a plotted curve set."""
    sizes = []
    for group in groups(runs).values():
        tasks = max(run.tasks for run in group)
        sizes.append(len(group) * (tasks if unit == "task" else 1))
        if plots:
            sizes.append(len(group) * min(max(run.curves.size for run in group), MAX_PLOT_POINTS))
    return max(sizes)


# --------------------------------------------------------------------------- output


def _plot_base(args) -> Path | None:
    if args.plot_dir is not None:
        return args.plot_dir / "returns"
    if args.out is not None:
        return args.out.with_name(args.out.stem + "_returns")
    return None


def _has_matplotlib() -> bool:
    try:
        import matplotlib.figure  # noqa: F401  (optional dependency, extra "plot")
    except ImportError:
        return False
    return True


def _write(args, table: str, runs: list[Run], plots: bool) -> None:
    """The table (stdout or --out), then the plots or a note saying why there are none."""
    if args.out is None:
        sys.stdout.write(table)
    else:
        save_bytes(args.out, table.encode())
    if _plot_base(args) is None:
        print("note: no --out or --plot-dir given, plots not written", file=sys.stderr)
    elif not plots:
        print("note: matplotlib is not installed, plots skipped (pip install -c lock.txt -e '.[plot]')",
              file=sys.stderr)
    else:
        written = plot_returns(runs, _plot_base(args), reps=args.reps, seed=args.seed)
        print("wrote " + ", ".join(map(str, written)), file=sys.stderr)


def _run(argv) -> int:
    args = _parser().parse_args(argv)
    settings = Settings(args.unit, args.reps, args.seed, args.ft_ceiling, args.forgetting, args.final,
                        args.layout, args.paper, tuple(args.seeds), args.plain_curriculum)
    _check_output(args.out, "--out", folder=False)
    _check_output(args.plot_dir, "--plot-dir", folder=True)
    _check_memory(args.reps, 1)
    runs = load_runs(args.run_dirs, settings.seeds, settings.plain_curriculum)
    plots = _plot_base(args) is not None and _has_matplotlib()
    _check_memory(args.reps, _largest_scores(runs, args.unit, plots))
    report = build_report(runs, settings, tuple(missing_points(args.run_dirs, settings.seeds)))
    _write(args, FORMATTERS[args.format](report), runs, plots)
    return 0


def main(argv=None) -> int:
    """Entry point of ``python -m dgcrl_ref report``; exit codes as every command's."""
    return commandline.run_command(PROG, lambda: _run(argv))
