"""The external, self-evolving demonstration repository (paper section 4; SPEC.md section 3).

A demonstration is an open-loop action sequence (a_1, ..., a_L), L <= H, with metadata. The
repository stores them, replays them to pick the guide of a new task, and saves itself as
``demonstrations.npz`` (arrays, never pickled) plus ``repository.json`` (metadata).
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dgcrl_ref.io import load_json, load_npz, save_json, save_npz
from dgcrl_ref.rollout import Policy, run_batched, run_episode, steps_in_batches

FORMAT = "dgcrl_ref.repository/1"
ARRAYS_FILE = "demonstrations.npz"
META_FILE = "repository.json"


@dataclass(frozen=True)
class Demonstration:
    """One stored action sequence and where it came from."""

    actions: np.ndarray
    """(L, act_dim) float64, 1 <= L <= H."""
    source: str
    """"initial" (the shipped or user-given starting set) or "task" (grown by self-evolution)."""
    task: int
    """Index of the task it was recorded on (default-task index for initial demonstrations)."""
    episode: int
    """Episode of that task in which it was recorded."""
    stored_return: float
    """Undiscounted return it earned when stored."""
    order: int
    """Arrival order in this repository, 0 for the first."""

    @property
    def length(self) -> int:
        return len(self.actions)


@dataclass(frozen=True)
class Selection:
    """Result of replaying every demonstration on one task."""

    index: int
    """Position of the best demonstration (the guide pi_g)."""
    threshold: float
    """Its undiscounted return: the threshold r_thr."""
    returns: np.ndarray
    """Return of every demonstration, in repository order."""

    @classmethod
    def best_of(cls, returns: np.ndarray) -> "Selection":
        """The highest return; ties go to the earliest demonstration."""
        best = int(np.argmax(returns))
        return cls(best, float(returns[best]), returns)


class Repository:
    """An ordered collection of demonstrations for one action space and horizon."""

    def __init__(self, act_dim: int, horizon: int):
        if act_dim <= 0 or horizon <= 0:
            raise ValueError(f"act_dim and horizon must be positive, got {act_dim}, {horizon}")
        self.act_dim = act_dim
        self.horizon = horizon
        self._demos: list[Demonstration] = []
        self.provenance: dict = {}
        """How the repository was made (command, budget, library versions); saved as JSON."""
        self.quality: dict = {}
        """Measured quality of an initial set (its ITR AP on the evaluation tasks); saved as JSON."""
        self._padded: tuple[np.ndarray, np.ndarray] | None = None

    def __len__(self) -> int:
        return len(self._demos)

    def __getitem__(self, i: int) -> Demonstration:
        return self._demos[i]

    def __iter__(self):
        return iter(self._demos)

    def add(self, actions: np.ndarray, source: str, task: int, episode: int,
            stored_return: float) -> Demonstration:
        """Append a demonstration (self-evolution, Algorithm 1) and return it."""
        actions = np.array(actions, dtype=np.float64)
        if actions.ndim != 2 or actions.shape[1] != self.act_dim:
            raise ValueError(f"actions must have shape (L, {self.act_dim}), got {actions.shape}")
        if not 1 <= len(actions) <= self.horizon:
            raise ValueError(f"demonstration length must be in [1, {self.horizon}], got {len(actions)}")
        if not np.isfinite(actions).all() or not np.isfinite(stored_return):
            raise ValueError("demonstration actions and return must be finite")
        if source not in ("initial", "task"):
            raise ValueError(f"source must be 'initial' or 'task', got {source!r}")
        actions.setflags(write=False)
        demo = Demonstration(actions, source, int(task), int(episode), float(stored_return), len(self))
        self._demos.append(demo)
        self._padded = None
        return demo

    def subsample(self, fraction: float, rng: np.random.Generator) -> "Repository":
        """A new repository holding round(fraction * n) demonstrations drawn without replacement
        (the demonstration-quantity study: 20%, 60%, 100%), kept in their original order."""
        if not 0 < fraction <= 1:
            raise ValueError(f"fraction must be in (0, 1], got {fraction}")
        keep = max(1, int(round(fraction * len(self)))) if len(self) else 0
        chosen = np.sort(rng.choice(len(self), size=keep, replace=False)) if keep else []
        out = Repository(self.act_dim, self.horizon)
        for i in chosen:
            d = self._demos[i]
            out.add(d.actions, d.source, d.task, d.episode, d.stored_return)
        return out

    # --- selection -------------------------------------------------------------------------

    def padded_actions(self) -> tuple[np.ndarray, np.ndarray]:
        """All sequences as one (n, H, act_dim) array (zeros past each end) and their lengths."""
        if self._padded is None:
            actions = np.zeros((len(self), self.horizon, self.act_dim))
            lengths = np.array([d.length for d in self._demos], dtype=np.int64)
            for i, d in enumerate(self._demos):
                actions[i, : d.length] = d.actions
            self._padded = (actions, lengths)
        return self._padded

    def select(self, env, continuation: Policy) -> Selection:
        """Pick the guide for the environment's current task (Algorithm 1 lines 3-4).

        Replays every demonstration (its actions, then ``continuation`` once the sequence is
        exhausted, until termination or H) and takes the highest undiscounted return; ties go
        to the earliest. How the replays run: :func:`replay_returns`.
        """
        if not len(self):
            raise ValueError("cannot select a guide from an empty repository")
        return Selection.best_of(replay_returns(env, self, continuation))

    # --- files -----------------------------------------------------------------------------

    def content_sha256(self) -> str:
        """A SHA-256 of the demonstrations alone (actions as float64, lengths, tasks, episodes,
        stored returns, sources, in order), not of the files: provenance and quality notes may
        change without changing what a run starts from."""
        digest = hashlib.sha256(f"{self.act_dim} {self.horizon} {len(self)}".encode())
        for d in self._demos:
            digest.update(np.ascontiguousarray(d.actions, dtype="<f8").tobytes())
            digest.update(np.array([d.length, d.task, d.episode], dtype="<i8").tobytes())
            digest.update(np.array([d.stored_return], dtype="<f8").tobytes())
            digest.update(d.source.encode() + b"\0")
        return digest.hexdigest()

    def save(self, directory: Path) -> None:
        """Write ``demonstrations.npz`` and ``repository.json`` into ``directory`` atomically."""
        directory = Path(directory)
        actions, lengths = self.padded_actions()
        save_npz(directory / ARRAYS_FILE, {
            "actions": actions,
            "lengths": lengths,
            "task": np.array([d.task for d in self._demos], dtype=np.int64),
            "episode": np.array([d.episode for d in self._demos], dtype=np.int64),
            "stored_return": np.array([d.stored_return for d in self._demos]),
        })
        save_json(directory / META_FILE, {
            "format": FORMAT,
            "act_dim": self.act_dim,
            "horizon": self.horizon,
            "count": len(self),
            "sources": [d.source for d in self._demos],
            **({"provenance": self.provenance} if self.provenance else {}),
            **({"quality": self.quality} if self.quality else {}),
        })

    @classmethod
    def load(cls, directory: Path) -> "Repository":
        """Read a repository written by :meth:`save`.

        Raises FileNotFoundError when ``directory`` holds no repository, and ValueError naming
        the file and the fault for anything damaged: JSON of the wrong types, arrays of the
        wrong shapes or kinds, lengths out of range, non-finite actions or returns.
        """
        directory = Path(directory)
        meta_path, arrays_path = directory / META_FILE, directory / ARRAYS_FILE
        if not directory.is_dir():
            raise FileNotFoundError(f"{directory}: not a directory (a repository is a folder "
                                    f"holding {META_FILE} and {ARRAYS_FILE})")
        for path in (meta_path, arrays_path):
            if not path.is_file():
                raise FileNotFoundError(f"{path}: missing (not a dgcrl_ref repository directory?)")
        meta = _checked_meta(meta_path, load_json(meta_path))
        arrays = _checked_arrays(arrays_path, load_npz(arrays_path), meta)
        repo = cls(meta["act_dim"], meta["horizon"])
        repo.provenance, repo.quality = meta.get("provenance", {}), meta.get("quality", {})
        for i in range(meta["count"]):
            try:
                repo.add(arrays["actions"][i, : int(arrays["lengths"][i])], meta["sources"][i],
                         arrays["task"][i], arrays["episode"][i], arrays["stored_return"][i])
            except ValueError as err:
                raise ValueError(f"{arrays_path}: demonstration {i}: {err}") from err
        return repo


def _checked_meta(path: Path, meta) -> dict:
    """The metadata of repository.json, or ValueError naming what is wrong."""
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError(f"{path}: not a dgcrl_ref repository (expected format {FORMAT!r})")
    for key in ("act_dim", "horizon", "count"):
        value = meta.get(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < (0 if key == "count" else 1):
            raise ValueError(f"{path}: {key!r} must be a {'non-negative' if key == 'count' else 'positive'} "
                             f"integer, got {value!r}")
    sources = meta.get("sources")
    if not isinstance(sources, list) or len(sources) != meta["count"]:
        raise ValueError(f"{path}: 'sources' must be a list of {meta['count']} entries")
    for key in ("provenance", "quality"):
        if not isinstance(meta.get(key, {}), dict):
            raise ValueError(f"{path}: {key!r} must be an object")
    return meta


def _checked_arrays(path: Path, arrays: dict, meta: dict) -> dict:
    """The arrays of demonstrations.npz, checked against the metadata (ValueError if not)."""
    n, shapes = meta["count"], {"actions": (meta["count"], meta["horizon"], meta["act_dim"])}
    shapes.update({name: (n,) for name in ("lengths", "task", "episode", "stored_return")})
    for name, shape in shapes.items():
        if name not in arrays:
            raise ValueError(f"{path}: array {name!r} is missing")
        value = arrays[name]
        kinds = "f" if name in ("actions", "stored_return") else "iu"
        if value.shape != shape or value.dtype.kind not in kinds:
            raise ValueError(f"{path}: array {name!r} has {value.dtype} {value.shape}, expected "
                             f"{'float' if kinds == 'f' else 'integer'} {shape}")
    lengths = arrays["lengths"]
    if n and not ((1 <= lengths) & (lengths <= meta["horizon"])).all():
        raise ValueError(f"{path}: demonstration lengths must lie in [1, {meta['horizon']}], "
                         f"got {int(lengths.min())}..{int(lengths.max())}")
    return arrays


def replay_returns(env, repository: Repository, continuation: Policy) -> np.ndarray:
    """Undiscounted return of every demonstration replayed on the env's current task.

    Each replay is an episode as :mod:`dgcrl_ref.rollout` defines it: the sequence, then
    ``continuation``, until termination or the env's horizon H. All replays run as one batched
    rollout where :func:`~dgcrl_ref.rollout.steps_in_batches` allows it, else one by one.
    """
    if steps_in_batches(env):
        actions, lengths = repository.padded_actions()
        return run_batched(env, actions, lengths, continuation)
    return np.array([run_episode(env, continuation, d.actions, d.length).ret for d in repository])
