"""What the sweeps under the report's paths still lack: every point of a ``sweep.json`` that has
no finished run (not started, failed or skipped), so a table made from a partly finished sweep
says what is missing from it (runs started but unfinished are listed by the tables themselves)."""
from __future__ import annotations

import os
from pathlib import Path

from dgcrl_ref.config import RunError
from dgcrl_ref.report.files import ReportError
from dgcrl_ref.runner import holds_run, is_complete
from dgcrl_ref.sweep.index import INDEX, SweepIndex


def missing_points(paths, seeds: tuple[int, ...] = ()) -> list[str]:
    """One line per sweep under ``paths`` whose points (of ``seeds``, when given) are not all
    finished, naming them."""
    lines = []
    for raw in paths:
        for folder, _, files in os.walk(raw):
            if INDEX not in files:
                continue
            try:
                index = SweepIndex.load(Path(folder))
            except RunError as err:
                raise ReportError(str(err)) from err
            points = [p for p in index.points if not seeds or p.seed in seeds]
            absent = [f"{p.id} ({index.status[p.id]})" for p in points
                      if not is_complete(index.run_dir(p)) and not holds_run(index.run_dir(p))]
            absent += [f"{p.id} (failed)" for p in points
                       if index.status[p.id] == "failed" and holds_run(index.run_dir(p))]
            if absent:
                lines.append(f"Sweep {folder}: {len(absent)} of {len(points)} points have no "
                             f"run here yet: {', '.join(absent)}.")
    return lines
