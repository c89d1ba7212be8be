"""The sweep directory's index, ``sweep.json``: the definition of the sweep and the state of every
point, written atomically by the one process that drives the sweep (it holds ``sweep.lock``).

    {"format": "dgcrl_ref.sweep/1", "definition": {...the grid and campaigns...},
     "points": [{"id": "navigation-v3/dgcrl/seed_6", "env": ..., "method": ..., "seed": ...,
                 "variant": {...}, "common": {...}, "needs": [...],
                 "status": "pending|running|done|failed|skipped", "error": null | "...",
                 "attempts": times started, "wall_time_s": null | seconds, every segment's sum}]}

A point's run directory is ``SWEEP/<id>``; whether a run is finished is read from its own files
(summary.json), so the index can always be rebuilt from the runs.
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path

from dgcrl_ref.checkpoint import CheckpointError
from dgcrl_ref.config import RunError
from dgcrl_ref.methods import check_run_dir, resolve
from dgcrl_ref.errors import UsageError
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
        self.attempts = {p.id: 0 for p in points}
        self.wall_time: dict[str, float | None] = {p.id: None for p in points}

    def run_dir(self, point: Point) -> Path:
        return self.dir / point.id

    def save(self) -> None:
        save_json(self.dir / INDEX, {"format": FORMAT, "definition": self.definition, "points": [
            {**p.to_json(), "status": self.status[p.id], "error": self.error[p.id],
             "attempts": self.attempts[p.id], "wall_time_s": self.wall_time[p.id]}
            for p in self.points]})

    def refresh_from_runs(self, retry_failed: bool) -> list[Point]:
        """Read each point's state from its run directory: finished runs are done, anything that
        was running when the sweep stopped is pending again (it resumes from its checkpoint),
        failed and skipped points stay so unless ``retry_failed``. Returns the points it
        retries that way."""
        retried = []
        for point in self.points:
            if is_complete(self.run_dir(point)):
                self.status[point.id] = "done"
                continue
            if self.status[point.id] in ("failed", "skipped"):
                if not retry_failed:
                    continue
                retried.append(point)
            self.status[point.id], self.error[point.id] = "pending", None
        return retried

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
                # absent from the indexes written before attempts were counted
                index.attempts[entry["id"]] = int(entry.get("attempts", 0))
                index.wall_time[entry["id"]] = entry.get("wall_time_s")
        except FileNotFoundError as err:
            raise RunError(f"{sweep_dir} holds no sweep ({INDEX} is missing)") from err
        except (AttributeError, KeyError, TypeError, ValueError) as err:
            raise RunError(f"{path}: damaged sweep index ({err})") from err
        return index


def check_sweep_dir(sweep_dir: Path) -> None:
    """Refuse a directory that holds files but no sweep (a lock alone is a sweep that died
    before its first index)."""
    sweep_dir = Path(sweep_dir)
    if (sweep_dir / INDEX).is_file() or not sweep_dir.exists():
        return
    if any(p.name != LOCK for p in sweep_dir.iterdir()):
        raise RunError(f"{sweep_dir} already holds files that are not a sweep; choose another --out")


def open_index(sweep_dir: Path, definition: dict, points: list[Point]) -> SweepIndex:
    """The sweep's index: a new one, or the one already there when it holds this very sweep
    (:meth:`SweepIndex.refresh_from_runs` then says which points are left to run). A directory
    holding another sweep, or other files, is refused."""
    sweep_dir = Path(sweep_dir)
    check_sweep_dir(sweep_dir)
    if (sweep_dir / INDEX).is_file():
        index = SweepIndex.load(sweep_dir)
        if index.definition != definition:
            raise RunError(f"{sweep_dir} holds another sweep (its definition differs); "
                           "choose another --out, or run the command that made it")
    else:
        index = SweepIndex(sweep_dir, definition, points)
        for point in points:
            if holds_run(index.run_dir(point)):  # cannot happen in a fresh directory
                raise RunError(f"{index.run_dir(point)} already holds a run")
    return index


# --------------------------------------------------------------------------- damaged checkpoints


def checkpoint_damage(index: SweepIndex, point: Point) -> str | None:
    """Why the checkpoint of the point's unfinished run cannot be resumed (the byte-by-byte check
    of every resume), or None: no run, a finished one, a sound checkpoint, or a problem that is
    not the checkpoint's (the point's own run then says what it is)."""
    run_dir = index.run_dir(point)
    if not holds_run(run_dir) or is_complete(run_dir):
        return None
    try:
        config = resolve(point.env, point.method, point.seed, **point.settings(index.dir))
        check_run_dir(config, run_dir, resume=True)
    except CheckpointError as err:
        return str(err)
    except UsageError:  # not the checkpoint's fault: the point's own run will say what it is
        pass
    return None


def set_aside_damaged(index: SweepIndex, points: list[Point]) -> list[str]:
    """Move each of these points' run directories whose checkpoint is damaged to
    ``<run_dir>.damaged-<n>`` (kept, not deleted: it may be worth a look), so the point starts
    over from scratch; one line per point moved says why and where its old run went."""
    lines = []
    for point in points:
        damage = checkpoint_damage(index, point)
        if damage is None:
            continue
        run_dir = index.run_dir(point)
        aside = _free_name(run_dir)
        run_dir.rename(aside)
        index.wall_time[point.id] = None
        lines.append(f"{point.id}: its checkpoint is damaged ({damage}); the point starts over "
                     f"from scratch, its old run moved to {aside}")
    return lines


def _free_name(run_dir: Path) -> Path:
    n = 1
    while run_dir.with_name(f"{run_dir.name}.damaged-{n}").exists():
        n += 1
    return run_dir.with_name(f"{run_dir.name}.damaged-{n}")


# --------------------------------------------------------------------------- the driver's lock


class SweepLock:
    """``sweep.lock``, locked with flock(2) for the driver's life: two drivers never run one
    sweep (taking the lock is one atomic step, so of two drivers started at once exactly one
    wins), and the kernel drops the lock of a driver that dies however it dies, so a killed
    sweep's lock is taken over. The file also holds the driver's pid, for ``sweep status``."""

    def __init__(self, sweep_dir: Path):
        self.path = Path(sweep_dir) / LOCK
        self.fd: int | None = None

    def __enter__(self) -> "SweepLock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise RunError(f"another sweep (pid {_pid_in(self.path) or 'not written yet'}) is "
                           f"running in {self.path.parent}") from None
        # The pid goes into the locked file itself, not through save_json: its rename would
        # put a new file, which nobody has locked, in the lock's place.
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        # Emptied, not removed: a driver that opened the file before a removal could lock it
        # while a third locks a new file in its place.
        os.ftruncate(self.fd, 0)
        os.close(self.fd)


def _pid_in(path: Path) -> int | None:
    try:
        return int(Path(path).read_text().strip())
    except (OSError, ValueError):
        return None


def driver_alive(sweep_dir: Path) -> bool:
    """Whether a driver holds the sweep now (its lock names a live process)."""
    pid = _pid_in(Path(sweep_dir, LOCK))
    return pid is not None and _alive(pid)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
