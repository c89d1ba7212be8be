"""Checkpoints after every task: learner, buffer, repository, RNG states and per-episode records.

Each checkpoint is a complete folder ``checkpoint/task-<k>/``, written first as a hidden
``.task-<k>.partial/`` and renamed once complete; only then does ``checkpoint/latest.json``
(replaced atomically) point at it, with the SHA-256 of every file in it. An interruption at any
moment leaves the previous checkpoint usable and no partial files behind, and a resume verifies
every byte before it trusts a checkpoint::

    latest.json  {"format": "dgcrl_ref.checkpoint/2", "tasks_done": k, "folder": "task-k",
                  "files": {"arrays.npz": "<sha256>", "state.json": "...", "learner.npz": ...,
                            "buffer.npz": ..., "repository/demonstrations.npz": ..., ...}}
"""
from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np

from dgcrl_ref.errors import UsageError
from dgcrl_ref.io import load_json, load_npz, save_json, save_npz
from dgcrl_ref.repository import ARRAYS_FILE, META_FILE, Repository

LATEST = "latest.json"
FORMAT = "dgcrl_ref.checkpoint/2"
REPOSITORY = "repository"


class CheckpointError(UsageError):
    """A checkpoint that is missing, damaged or not this run's: refused before any work."""


def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def save_checkpoint(root: Path, tasks_done: int, *, arrays: dict[str, np.ndarray],
                    state: dict, learner=None, buffer=None,
                    repository: Repository | None = None) -> None:
    """Write checkpoint ``tasks_done`` under ``root`` and make it the latest."""
    root = Path(root)
    folder, partial = root / f"task-{tasks_done}", root / f".task-{tasks_done}.partial"
    shutil.rmtree(partial, ignore_errors=True)
    try:
        save_npz(partial / "arrays.npz", arrays)
        if learner is not None:
            save_npz(partial / "learner.npz", learner.state_dict())
        if buffer is not None:
            save_npz(partial / "buffer.npz", buffer.state_dict())
        if repository is not None:
            repository.save(partial / REPOSITORY)
        save_json(partial / "state.json", state)
        files = {p.relative_to(partial).as_posix(): sha256(p)
                 for p in sorted(partial.rglob("*")) if p.is_file()}
        if folder.exists():
            shutil.rmtree(folder)
        partial.rename(folder)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    save_json(root / LATEST, {"format": FORMAT, "tasks_done": tasks_done, "folder": folder.name,
                              "files": files})
    for old in root.glob("task-*"):
        if old.name != folder.name:
            shutil.rmtree(old)


def tasks_done(root: Path) -> int:
    """Tasks finished according to ``root/latest.json``, unverified (0 without a checkpoint)."""
    try:
        return int(load_json(Path(root) / LATEST)["tasks_done"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0


def expected_files(learner: bool, buffer: bool, repository: bool) -> set[str]:
    """The files a checkpoint of a run with these parts must hold, relative to its folder."""
    names = {"arrays.npz", "state.json"}
    names |= {"learner.npz"} if learner else set()
    names |= {"buffer.npz"} if buffer else set()
    names |= {f"{REPOSITORY}/{ARRAYS_FILE}", f"{REPOSITORY}/{META_FILE}"} if repository else set()
    return names


def verified_folder(root: Path, max_tasks: int, files: set[str]) -> tuple[int, Path]:
    """(tasks_done, folder) of the latest checkpoint after checking everything but the contents'
    meaning: its index lies in 1..max_tasks, its folder is ``task-<tasks_done>`` right under
    ``root``, it holds exactly ``files``, and every file has the SHA-256 latest.json records."""
    root = Path(root)
    latest_path = root / LATEST
    try:
        latest = load_json(latest_path)
    except (OSError, ValueError) as err:
        raise CheckpointError(f"{latest_path}: unreadable ({err})") from err
    if not isinstance(latest, dict) or latest.get("format") != FORMAT:
        raise CheckpointError(f"{latest_path}: not a {FORMAT} checkpoint record")
    done = latest.get("tasks_done")
    if not isinstance(done, int) or isinstance(done, bool) or not 1 <= done <= max_tasks:
        raise CheckpointError(f"{latest_path}: tasks_done must be an integer in 1..{max_tasks}, got {done!r}")
    if latest.get("folder") != f"task-{done}":
        raise CheckpointError(f"{latest_path}: folder must be 'task-{done}', got {latest.get('folder')!r}")
    recorded = latest.get("files")
    if not isinstance(recorded, dict) or set(recorded) != files:
        got = sorted(recorded) if isinstance(recorded, dict) else recorded
        raise CheckpointError(f"{latest_path}: lists files {got}, this run's checkpoints hold {sorted(files)}")
    folder = root / f"task-{done}"
    for name, digest in recorded.items():
        path = folder / name
        if not path.is_file():
            raise CheckpointError(f"{path}: missing")
        if sha256(path) != digest:
            raise CheckpointError(f"{path}: damaged (its SHA-256 differs from the one recorded)")
    return done, folder


def load_checkpoint(root: Path, max_tasks: int, array_shapes: dict[str, tuple],
                    learner=None, buffer=None, repository: bool = False) -> tuple[int, dict, dict, Repository | None]:
    """Verify the latest checkpoint and restore it into ``learner`` and ``buffer``.

    Returns (tasks_done, arrays, state, repository or None). Any fault, down to an array of the
    wrong shape, raises CheckpointError naming the file (the run must not go on then: the
    learner and buffer may be partly overwritten).
    """
    files = expected_files(learner is not None, buffer is not None, repository)
    done, folder = verified_folder(root, max_tasks, files)
    try:
        arrays = load_npz(folder / "arrays.npz")
        _check_shapes(folder / "arrays.npz", arrays, array_shapes)
        state = load_json(folder / "state.json")
        if not isinstance(state, dict):
            raise ValueError(f"{folder / 'state.json'}: expected a JSON object")
        repo = Repository.load(folder / REPOSITORY) if repository else None
        if learner is not None:
            learner.load_state_dict(load_npz(folder / "learner.npz"))
        if buffer is not None:
            buffer.load_state_dict(load_npz(folder / "buffer.npz"))
    except (KeyError, TypeError, ValueError) as err:
        raise CheckpointError(f"checkpoint {folder}: {err}") from err
    return done, arrays, state, repo


def _check_shapes(path: Path, arrays: dict, shapes: dict[str, tuple]) -> None:
    if set(arrays) != set(shapes):
        raise ValueError(f"{path}: holds arrays {sorted(arrays)}, expected {sorted(shapes)}")
    for name, shape in shapes.items():
        if arrays[name].shape != shape or arrays[name].dtype.kind not in "fiub":
            raise ValueError(f"{path}: {name} has {arrays[name].dtype} {arrays[name].shape}, expected {shape}")
