"""Command line of ``python -m dgcrl_ref report``: options, checks and the entry point."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dgcrl_ref import metrics
from dgcrl_ref.io import save_bytes
from dgcrl_ref.report.plots import plot_returns
from dgcrl_ref.report.rows import build_rows
from dgcrl_ref.report.runs import ReportError, Run, load_runs
from dgcrl_ref.report.tables import FORMATTERS


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dgcrl_ref report", description="Tables (markdown, LaTeX, CSV) and return plots from finished runs.")
    parser.add_argument(
        "run_dirs", nargs="+", metavar="RUN_DIR", help="run directories or folders containing them"
    )
    parser.add_argument("--format", choices=sorted(FORMATTERS), default="markdown")
    parser.add_argument("--out", type=Path, help="table file (default: stdout); plots go beside it")
    parser.add_argument(
        "--plot-dir", type=Path, help="folder for returns.png/.pdf (default: beside --out)"
    )
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap replicates (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    parser.add_argument("--unit", choices=("task", "run"), default="task",
                        help="score-matrix columns: per-task values (default) or per-run averages")
    parser.add_argument("--ft-ceiling", choices=metrics.CEILINGS, default="largest-area",
                        help="max(A, AUC^b) of FT: largest area (default) or peak return "
                        "(authors' code)")
    return parser


def _plot_base(args) -> Path | None:
    if args.plot_dir is not None:
        return args.plot_dir / "returns"
    if args.out is not None:
        return args.out.with_name(args.out.stem + "_returns")
    return None


def _write_plots(runs: list[Run], args) -> None:
    base = _plot_base(args)
    if base is None:
        print("note: no --out or --plot-dir given, plots not written", file=sys.stderr)
        return
    try:
        written = plot_returns(runs, base, reps=args.reps, seed=args.seed)
    except ImportError:
        print("note: matplotlib is not installed, plots skipped", file=sys.stderr)
        return
    print("wrote " + ", ".join(map(str, written)), file=sys.stderr)


def main(argv=None) -> int:
    """Entry point of ``python -m dgcrl_ref report``; returns 0, or 2 on bad input."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    if args.reps < 1:
        print("error: --reps must be at least 1", file=sys.stderr)
        return 2
    try:
        runs = load_runs(args.run_dirs)
        rows = build_rows(
            runs, unit=args.unit, reps=args.reps, seed=args.seed, ft_ceiling=args.ft_ceiling
        )
    except ReportError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    table = FORMATTERS[args.format](rows, args.unit, args.reps, args.seed)
    if args.out is None:
        sys.stdout.write(table)
    else:
        save_bytes(args.out, table.encode())
    _write_plots(runs, args)
    return 0
