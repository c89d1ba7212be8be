"""What a sweep shows: points done, running and failed, each running point's task and episode,
and an ETA from the progress measured so far. The same figures come from the files alone
(``sweep status DIR``), for a sweep running in another terminal or already finished: a point's
progress is the number of rows of its live ``progress.csv``."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from dgcrl_ref.episode_log import CSV_NAME
from dgcrl_ref.presets import get_preset
from dgcrl_ref.progress import clock
from dgcrl_ref.sweep import cost
from dgcrl_ref.sweep.index import SweepIndex, driver_alive


def episodes_done(run_dir: Path) -> int:
    """Rows of the run's progress.csv: the episodes it has finished (0 before it starts)."""
    path = Path(run_dir) / CSV_NAME
    if not path.is_file():
        return 0
    with open(path, "rb") as f:
        return max(sum(1 for _ in f) - 1, 0)


def point_size(point) -> tuple[int, int]:
    """(tasks, episodes) of a point: its settings, else the protocol's (50, table A.1's E)."""
    common = dict(point.common)
    return common.get("tasks", cost.FULL_TASKS), common.get("episodes", get_preset(point.env).episodes)


class SweepProgress:
    """Fractions done per point, and the work left in estimated core-minutes."""

    def __init__(self, index: SweepIndex):
        self.index = index
        self.sizes = {p.id: point_size(p) for p in index.points}
        self.minutes = {p.id: cost.point_minutes(p.env, p.method, dict(p.common)) for p in index.points}

    def fraction(self, point) -> float:
        status = self.index.status[point.id]
        if status == "done":
            return 1.0
        tasks, episodes = self.sizes[point.id]
        return min(episodes_done(self.index.run_dir(point)) / (tasks * episodes), 1.0)

    def work(self) -> tuple[float, float]:
        """(estimated core-minutes done, left), failed and skipped points counting as neither."""
        done = left = 0.0
        for point in self.index.points:
            if self.index.status[point.id] in ("failed", "skipped"):
                continue
            f = self.fraction(point)
            done, left = done + f * self.minutes[point.id], left + (1 - f) * self.minutes[point.id]
        return done, left

    def describe(self, point) -> str:
        tasks, episodes = self.sizes[point.id]
        n = episodes_done(self.index.run_dir(point))
        return f"{point.id}: task {min(n // episodes + 1, tasks)}/{tasks} episode {n % episodes + 1}/{episodes}"


def counts_text(index: SweepIndex) -> str:
    c = index.counts()
    return (f"{c['done']}/{len(index.points)} done, {c['running']} running, {c['failed']} failed, "
            f"{c['skipped']} skipped, {c['pending']} pending" + (f", {c['stopped']} stopped" if c["stopped"] else ""))


class Display:
    """The driver's view: one line redrawn on a terminal, a line per finished point otherwise."""

    def __init__(self, index: SweepIndex, jobs: int, stream=None, enabled: bool = True):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.tty = enabled and getattr(self.stream, "isatty", lambda: False)()
        self.progress = SweepProgress(index)
        self.start, self.start_work = time.monotonic(), self.progress.work()[0]
        self.jobs = jobs

    def eta(self) -> str:
        done, left = self.progress.work()
        elapsed, measured = time.monotonic() - self.start, done - self.start_work
        return clock(left / measured * elapsed) if measured > 0 and elapsed > 0 else "?"

    def draw(self, index: SweepIndex) -> None:
        if not self.tty:
            return
        running = [p for p in index.points if index.status[p.id] == "running"]
        line = f"sweep: {counts_text(index)} | ETA {self.eta()}"
        if running:
            line += " | " + "; ".join(self.progress.describe(p) for p in running)
        self.stream.write("\r" + line[:200].ljust(200))
        self.stream.flush()

    def finished(self, point, result: dict, attempt: int, retrying: bool) -> None:
        """One line for the end of a point's ``attempt`` (``retrying``: it failed and runs again)."""
        if not self.enabled:
            return
        prefix = "\r" + " " * 200 + "\r" if self.tty else ""
        text = f"{point.id}: {result['status']} in {result['wall_time_s']:.0f} s"
        if result["error"]:
            text += f" ({result['error']}; see {point.id}/run.log)"
        if retrying:
            text += f"; retrying from its checkpoint (attempt {attempt + 1})"
        self.stream.write(prefix + text + "\n")
        self.stream.flush()


def attempts_text(index: SweepIndex, point) -> str:
    """The text ", N attempts" for a point started more than once (interrupted, failed, retried)."""
    attempts = index.attempts[point.id]
    return f", {attempts} attempts" if attempts > 1 else ""


def status_text(index: SweepIndex) -> str:
    """``sweep status DIR``: the counts, the ETA estimate's inputs and one line per point."""
    progress = SweepProgress(index)
    done, left = progress.work()
    if not driver_alive(index.dir):  # points left "running" by a driver that is gone
        for point_id, status in index.status.items():
            index.status[point_id] = "stopped" if status == "running" else status
    lines = [f"{index.dir}: {counts_text(index)}" + ("" if driver_alive(index.dir) else
             " (no driver: rerun the sweep's command to go on)"),
             f"estimated work: {done / 60:.1f} core-hours done, {left / 60:.1f} left "
             f"(one BLAS thread per point; dgcrl_ref.sweep.cost)"]
    for point in index.points:
        status = index.status[point.id]
        detail = {"running": lambda: progress.describe(point).split(": ", 1)[1],
                  "stopped": lambda: progress.describe(point).split(": ", 1)[1] + ", resumes from its checkpoint",
                  "done": lambda: f"{index.wall_time[point.id] or 0:.0f} s" + attempts_text(index, point),
                  "failed": lambda: f"{index.error[point.id]}" + attempts_text(index, point),
                  "skipped": lambda: index.error[point.id],
                  "pending": lambda: f"{progress.fraction(point):.0%} done before"}[status]()
        lines.append(f"  {status:8s} {point.id}  {detail}")
    return "\n".join(lines) + "\n"
