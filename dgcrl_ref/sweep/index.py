"""The sweep directory's index, ``sweep.json``: the definition of the sweep and the state of every
point, written atomically by the one process that drives the sweep (``sweep.lock`` holds its pid).

    {"format": "dgcrl_ref.sweep/1", "definition": {...the grid and campaigns...},
     "points": [{"id": "navigation-v3/dgcrl/seed_6", "env": ..., "method": ..., "seed": ...,
                 "variant": {...}, "common": {...}, "needs": [...],
                 "status": "pending|running|done|failed|skipped", "error": null | "...",
                 "wall_time_s": null | seconds}]}

A point's run directory is ``SWEEP/<id>``; whether a run is finished is read from its own files
(summary.json), so the index can always be rebuilt from the runs.
"""
from __future__ import annotations

import os
from pathlib import Path

from dgcrl_ref.config import RunError
from dgcrl_ref.io import load_json, save_json
from dgcrl_ref.runner import holds_run, is_complete
from dgcrl_ref.sweep.points import Point

FORMAT = "dgcrl_ref.sweep/1"
INDEX = "sweep.json"
LOCK = "sweep.lock"
STATUSES = ("pending", "running", "done", "failed", "skipped", "stopped")
"""A point's state; "stopped" is only shown, by ``sweep status``, for points a vanished driver
left running (the next run of the sweep resumes them)."""


class SweepIndex:
    """The points of a sweep with their status; :meth:`save` writes ``sweep.json``."""

    def __init__(self, sweep_dir: Path, definition: dict, points: list[Point]):
        self.dir, self.definition, self.points = Path(sweep_dir), definition, points
        self.status = {p.id: "pending" for p in points}
        self.error: dict[str, str | None] = {p.id: None for p in points}
        self.wall_time: dict[str, float | None] = {p.id: None for p in points}

    def run_dir(self, point: Point) -> Path:
        return self.dir / point.id

    def save(self) -> None:
        save_json(self.dir / INDEX, {"format": FORMAT, "definition": self.definition, "points": [
            {**p.to_json(), "status": self.status[p.id], "error": self.error[p.id],
             "wall_time_s": self.wall_time[p.id]} for p in self.points]})

    def refresh_from_runs(self, retry_failed: bool) -> None:
        """Read each point's state from its run directory: finished runs are done, anything that
        was running when the sweep stopped is pending again (it resumes from its checkpoint),
        failed and skipped points stay so unless ``retry_failed``."""
        for point in self.points:
            if is_complete(self.run_dir(point)):
                self.status[point.id] = "done"
            elif self.status[point.id] in ("failed", "skipped") and not retry_failed:
                continue
            else:
                self.status[point.id], self.error[point.id] = "pending", None

    def counts(self) -> dict[str, int]:
        return {s: sum(1 for v in self.status.values() if v == s) for s in STATUSES}

    @classmethod
    def load(cls, sweep_dir: Path) -> "SweepIndex":
        path = Path(sweep_dir) / INDEX
        try:
            data = load_json(path)
            if data.get("format") != FORMAT:
                raise ValueError(f"not a {FORMAT} index")
            index = cls(sweep_dir, data["definition"], [Point.from_json(p) for p in data["points"]])
            for entry in data["points"]:
                if entry["status"] not in STATUSES:
                    raise ValueError(f"unknown status {entry['status']!r}")
                index.status[entry["id"]] = entry["status"]
                index.error[entry["id"]] = entry.get("error")
                index.wall_time[entry["id"]] = entry.get("wall_time_s")
        except FileNotFoundError as err:
            raise RunError(f"{sweep_dir} holds no sweep ({INDEX} is missing)") from err
        except (AttributeError, KeyError, TypeError, ValueError) as err:
            raise RunError(f"{path}: damaged sweep index ({err})") from err
        return index


def open_index(sweep_dir: Path, definition: dict, points: list[Point], retry_failed: bool) -> SweepIndex:
    """The sweep's index: a new one, or the one already there when it holds this very sweep
    (then finished points are kept and interrupted ones resume). A directory holding another
    sweep, or other files, is refused."""
    sweep_dir = Path(sweep_dir)
    if (sweep_dir / INDEX).is_file():
        index = SweepIndex.load(sweep_dir)
        if index.definition != definition:
            raise RunError(f"{sweep_dir} holds another sweep (its definition differs); "
                           "choose another --out, or run the command that made it")
    elif sweep_dir.exists() and any(sweep_dir.iterdir()):
        raise RunError(f"{sweep_dir} already holds files that are not a sweep; choose another --out")
    else:
        index = SweepIndex(sweep_dir, definition, points)
        for point in points:
            if holds_run(index.run_dir(point)):  # cannot happen in a fresh directory
                raise RunError(f"{index.run_dir(point)} already holds a run")
    index.refresh_from_runs(retry_failed)
    return index


class SweepLock:
    """``sweep.lock`` with the driver's pid: two drivers must never run one sweep. A lock whose
    process is gone (a killed sweep) is taken over."""

    def __init__(self, sweep_dir: Path):
        self.path = Path(sweep_dir) / LOCK

    def __enter__(self) -> "SweepLock":
        if self.path.is_file():
            try:
                pid = int(self.path.read_text().strip())
            except ValueError:
                pid = None
            if pid is not None and pid != os.getpid() and _alive(pid):
                raise RunError(f"another sweep (pid {pid}) is running in {self.path.parent}")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        save_json(self.path, os.getpid())
        return self

    def __exit__(self, *exc) -> None:
        self.path.unlink(missing_ok=True)


def driver_alive(sweep_dir: Path) -> bool:
    """Whether a driver holds the sweep now (its lock names a live process)."""
    try:
        return _alive(int(Path(sweep_dir, LOCK).read_text().strip()))
    except (OSError, ValueError):
        return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
