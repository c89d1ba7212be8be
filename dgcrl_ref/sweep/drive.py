"""The sweep's driver loop: start every point whose needs are done, as workers free up; record
each outcome in the index as it arrives; retry failed points up to ``--max-failures`` times;
stop points that run past ``--timeout``; skip the points whose needs failed."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from dgcrl_ref.config import LEARNING_METHODS
from dgcrl_ref.pg.config import PG_METHODS
from dgcrl_ref.runner import RUN_LOG
from dgcrl_ref.sweep.index import SweepIndex
from dgcrl_ref.sweep.points import Point

POLL_S = 1.0
"""How often the driver wakes to redraw the display (and to look for overdue points) when no
point finishes."""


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
    return sorted(ready, key=lambda p: p.method in LEARNING_METHODS or p.method in PG_METHODS)


def note_in_run_log(run_dir: Path, text: str) -> None:
    """Append the driver's word on a point to its run.log (a worker that was killed could not
    write it); a run directory that cannot be written has it in sweep.json only."""
    try:
        Path(run_dir).mkdir(parents=True, exist_ok=True)
        with open(Path(run_dir) / RUN_LOG, "a") as log:
            log.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} sweep: {text}\n")
    except OSError:
        pass


@dataclass
class _Running:
    point: Point
    started: float
    """time.monotonic() at its start: the driver's own measure of a segment and of a timeout."""


class _Driver:
    """The state of one :func:`drive`: the points running, by engine handle, and the failed
    attempts each point has had in this drive (``--max-failures`` counts these)."""

    def __init__(self, index: SweepIndex, engine, jobs: int, display, max_failures: int,
                 timeout: float | None):
        self.index, self.engine, self.jobs, self.display = index, engine, jobs, display
        self.max_failures, self.timeout = max_failures, timeout
        self.running: dict = {}
        self.failures = dict.fromkeys(index.status, 0)

    def start_ready(self) -> None:
        for point in _ready(self.index)[: self.jobs - len(self.running)]:
            handle = self.engine.submit(self.index.dir, point.to_json())
            self.running[handle] = _Running(point, time.monotonic())
            self.index.status[point.id] = "running"
            self.index.attempts[point.id] += 1
            self.index.save()

    def wait_s(self) -> float:
        """How long to wait for an outcome: until the next redraw, or sooner, until the first
        running point's time is up (so a timeout stops a point on time)."""
        if self.timeout is None or not self.running:
            return POLL_S
        first_deadline = min(r.started for r in self.running.values()) + self.timeout
        return max(0.0, min(POLL_S, first_deadline - time.monotonic()))

    def stop_overdue(self) -> None:
        """Stop the points running past the timeout, as failed (a retry resumes each from its
        checkpoint)."""
        if self.timeout is None:
            return
        now = time.monotonic()
        for handle in [h for h, r in self.running.items() if now - r.started >= self.timeout]:
            self.engine.cancel(handle)
            self.settle(handle, {"status": "failed", "error": f"timed out after {self.timeout:g} s",
                                 "wall_time_s": None})

    def settle(self, handle, outcome: dict) -> None:
        """Record a point's outcome: its wall time added to the earlier segments', a failure
        noted in its run.log and retried (pending again) while the point has retries left."""
        entry = self.running.pop(handle)
        point_id, index = entry.point.id, self.index
        seconds = outcome["wall_time_s"]
        seconds = time.monotonic() - entry.started if seconds is None else seconds
        index.wall_time[point_id] = round((index.wall_time[point_id] or 0.0) + seconds, 1)
        retrying = False
        if outcome["status"] == "failed":
            self.failures[point_id] += 1
            retrying = self.failures[point_id] <= self.max_failures
            note_in_run_log(index.run_dir(entry.point),
                            f"attempt {index.attempts[point_id]} failed: {outcome['error']}"
                            + ("; retrying from its checkpoint" if retrying else ""))
        index.status[point_id] = "pending" if retrying else outcome["status"]
        index.error[point_id] = outcome["error"]
        _skip_orphans(index)
        index.save()
        if self.display is not None:
            self.display.finished(entry.point, {**outcome, "wall_time_s": seconds},
                                  index.attempts[point_id], retrying)


def drive(index: SweepIndex, engine, jobs: int, display=None, max_failures: int = 0,
          timeout: float | None = None) -> dict[str, int]:
    """Run every pending point of ``index`` on ``engine``, at most ``jobs`` at a time, in the
    index's order with the points that do not learn first (:func:`_ready`); a failed point runs
    again up to ``max_failures`` more times, a point running over ``timeout`` seconds is stopped
    as failed. Returns the final counts by status. The index is saved after every change, so a
    sweep killed at any moment resumes from it (and from the runs' checkpoints)."""
    driver = _Driver(index, engine, jobs, display, max_failures, timeout)
    _skip_orphans(index)
    index.save()
    while True:
        driver.start_ready()
        if not driver.running:
            break
        for handle, outcome in engine.finished(list(driver.running), driver.wait_s()):
            driver.settle(handle, outcome)
        driver.stop_overdue()
        if display is not None:
            display.draw(index)
    return index.counts()
