"""The sweep's driver loop: start every point whose needs are done, as workers free up; record
each outcome in the index as it arrives; skip the points whose needs failed."""
from __future__ import annotations

from dgcrl_ref.config import LEARNING_METHODS
from dgcrl_ref.sweep.index import SweepIndex

POLL_S = 1.0
"""How often the driver wakes to redraw the display when no point finishes."""


def _skip_orphans(index: SweepIndex) -> bool:
    """Mark pending points skipped when something they need failed or was skipped."""
    changed = False
    for point in index.points:
        if index.status[point.id] != "pending":
            continue
        lost = [n for n in point.needs if index.status.get(n) in ("failed", "skipped")]
        if lost:
            index.status[point.id] = "skipped"
            index.error[point.id] = f"needs {lost[0]}, which {index.status[lost[0]]}"
            changed = True
    return changed


def _ready(index: SweepIndex) -> list:
    """The pending points whose needs are done; those that do not learn (itr, etr: seconds
    each) before the learning ones, so a table's cheap rows fill in while the long runs go on."""
    ready = [p for p in index.points if index.status[p.id] == "pending"
             and all(index.status.get(n) == "done" for n in p.needs)]
    return sorted(ready, key=lambda p: p.method in LEARNING_METHODS)


def drive(index: SweepIndex, engine, jobs: int, display=None) -> dict[str, int]:
    """Run every pending point of ``index`` on ``engine``, at most ``jobs`` at a time, in the
    index's order with the points that do not learn first (:func:`_ready`); returns the final counts by status. The index is saved after every change,
    so a sweep killed at any moment resumes from it (and from the runs' checkpoints)."""
    running: dict = {}
    _skip_orphans(index)
    index.save()
    while True:
        for point in _ready(index)[: jobs - len(running)]:
            running[engine.submit(index.dir, point.to_json())] = point
            index.status[point.id] = "running"
            index.save()
        if not running:
            break
        for handle, result in engine.finished(list(running), POLL_S):
            point = running.pop(handle)
            index.status[point.id], index.error[point.id] = result["status"], result["error"]
            index.wall_time[point.id] = result["wall_time_s"]
            _skip_orphans(index)
            index.save()
            if display is not None:
                display.finished(point, result)
        if display is not None:
            display.draw(index)
    return index.counts()
