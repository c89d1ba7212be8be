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
            absent = [(p, _status(index.status[p.id])) for p in points
                      if not is_complete(index.run_dir(p)) and not holds_run(index.run_dir(p))]
            absent += [(p, "failed") for p in points
                       if index.status[p.id] == "failed" and holds_run(index.run_dir(p))]
            if absent:
                lines.append(f"Sweep {folder}: {len(absent)} of {len(points)} points have no "
                             f"run here yet: {_by_row(absent)}.")
    return lines


def _status(recorded: str) -> str:
    """A point's status as the line gives it: "done" with no run here (a sweep copied in part)
    is "not here"."""
    return "not here" if recorded == "done" else recorded


def _by_row(absent: list) -> str:
    """The absent points, one entry per env, label and status, its seeds listed:
    ``navigation-v1/robust seeds 6, 14 (pending)``."""
    seeds: dict[tuple[str, str], list[int]] = {}
    for point, status in absent:
        seeds.setdefault((f"{point.env}/{point.label}", status), []).append(point.seed)
    return ", ".join(f"{row} seed{'s' if len(found) > 1 else ''} {', '.join(map(str, found))} ({status})"
                     for (row, status), found in seeds.items())
