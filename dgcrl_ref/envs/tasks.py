"""Navigation task layout, legality, seeded sampling and task files (SPEC.md section 1).

A navigation task is a flat float vector whose layout depends on the version:

=======  ===  ============================================================
version  dim  layout
=======  ===  ============================================================
v1       2    goal (g_x, g_y)
v2       6    puddle centres (c1_x, c1_y, c2_x, c2_y, c3_x, c3_y); goal fixed
v3       8    puddle centres (first 6, as in v2), then the goal (last 2)
=======  ===  ============================================================

Puddle j has radius ``PUDDLE_RADII[j]`` (0.1, 0.15, 0.2 in that order, as in both released
codes). The start is fixed per version. This module holds that geometry; the dynamics in
``dgcrl_ref.envs.navigation`` import it from here.

Legality (the paper: start and goal never lie inside a puddle; both released codes break this):
a task is legal iff its numbers are finite and, for every puddle (c_j, r_j) and for p in
{start, goal}, ``||p - c_j|| > r_j + LEGAL_MARGIN``.
"""
from __future__ import annotations

import operator
from pathlib import Path

import numpy as np

from dgcrl_ref.io import load_npz, save_npz

VERSIONS = (1, 2, 3)
TASK_DIMS = {1: 2, 2: 6, 3: 8}
"""Numbers per task (SPEC.md section 1; LLIRL and the authors' ``reset_task``)."""

_LAYOUT = {
    1: "goal x, y",
    2: "puddle centres x1, y1, x2, y2, x3, y3",
    3: "puddle centres x1, y1, x2, y2, x3, y3, then goal x, y",
}

PUDDLE_RADII = np.array([0.1, 0.15, 0.2])
"""Radii of puddles 1, 2, 3 (SPEC.md section 1; authors' r_small/r_medium/r_large)."""

_STARTS = {1: (0.0, 0.0), 2: (-0.5, -0.5), 3: (0.0, 0.0)}
"""Fixed start per version (SPEC.md section 1; both released codes' ``reset``)."""

V2_GOAL = (0.5, 0.5)
"""The fixed goal of v2 (SPEC.md section 1; both released codes)."""

TASK_LOW, TASK_HIGH = -0.5, 0.5
"""Goals and puddle centres are drawn from U[-0.5, 0.5]^2 (SPEC.md section 1)."""

LEGAL_MARGIN = 0.01
"""Start and goal must be farther than radius + 0.01 from every puddle centre (the paper: never inside a puddle)."""

DEFAULT_TASKS = {
    1: (0.25, 0.25),
    2: (-0.3, 0.2, 0.25, 0.25, 0.1, -0.1),
    3: (-0.25, 0.25, 0.0, -0.25, 0.25, 0.25, 0.5, 0.5),
}
"""The authors' code's default goal / puddles (``Navigation2DEnvV*.__init__``); all legal."""


def check_version(version) -> int:
    """Return ``version`` as an int, or raise ValueError unless it is 1, 2 or 3."""
    if isinstance(version, bool) or version not in VERSIONS:
        raise ValueError(f"navigation version must be one of {VERSIONS}, got {version!r}")
    return int(version)


def start_state(version, task=None) -> np.ndarray:
    """Fixed start s_0 of ``version``: (0, 0) for v1 and v3, (-0.5, -0.5) for v2.

    ``task`` is accepted so that the three helpers share one signature; no version's start
    depends on it (paper: "each episode starts from a fixed initial state").
    """
    return np.array(_STARTS[check_version(version)], dtype=np.float64)


def goal(version, task) -> np.ndarray:
    """Goal g of ``task``, (..., dim) -> (..., 2): task[0:2] (v1), (0.5, 0.5) (v2), task[6:8] (v3)."""
    version = check_version(version)
    task = np.asarray(task, dtype=np.float64)
    if version == 2:
        return np.broadcast_to(np.array(V2_GOAL), task.shape[:-1] + (2,)).copy()
    return task[..., TASK_DIMS[version] - 2:].copy()


def puddles(version, task) -> tuple[np.ndarray, np.ndarray]:
    """Puddle centres (..., k, 2) and radii (k,) of ``task``; k = 0 for v1, 3 for v2 and v3."""
    version = check_version(version)
    task = np.asarray(task, dtype=np.float64)
    k = 0 if version == 1 else len(PUDDLE_RADII)
    centres = task[..., : 2 * k].reshape(task.shape[:-1] + (k, 2))
    return centres, PUDDLE_RADII[:k].copy()


def _as_task_matrix(version: int, tasks) -> np.ndarray:
    """Copy ``tasks`` into an (n, dim) float64 array; errors name the first bad task index."""
    dim = TASK_DIMS[version]
    try:
        rows = list(tasks)
    except TypeError:  # a scalar, or a 0-d array
        rows = []
    if not rows:
        raise ValueError(f"need a non-empty sequence of Navigation-v{version} tasks, got {tasks!r}")
    matrix = np.empty((len(rows), dim))
    for i, task in enumerate(rows):
        try:
            row = np.asarray(task, dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise ValueError(f"task {i}: not a vector of numbers ({err})") from err
        if row.shape != (dim,):
            raise ValueError(
                f"task {i}: has shape {row.shape}, Navigation-v{version} tasks need {dim} numbers "
                f"({_LAYOUT[version]})"
            )
        matrix[i] = row
    return matrix


def _too_close(version: int, tasks: np.ndarray, margin: float) -> np.ndarray:
    """(n, 2, k) bool: [i, p, j] iff ||p - c_j|| <= r_j + margin, p = start (0) or goal (1) of task i."""
    starts = np.broadcast_to(start_state(version), (len(tasks), 2))
    points = np.stack([starts, goal(version, tasks)], axis=1)
    centres, radii = puddles(version, tasks)
    distances = np.sqrt(((points[:, :, None, :] - centres[:, None, :, :]) ** 2).sum(axis=-1))
    return distances <= radii + margin


def validate_tasks(version, tasks, margin: float = LEGAL_MARGIN) -> np.ndarray:
    """Return ``tasks`` as a validated (n, dim) float64 copy, or raise ValueError naming the task.

    Refused: an empty set, a task with the wrong number of entries, non-finite entries, and a task
    whose start or goal p has ||p - c_j|| <= r_j + margin for some puddle j.
    """
    version = check_version(version)
    matrix = _as_task_matrix(version, tasks)
    non_finite = np.flatnonzero(~np.isfinite(matrix).all(axis=1))
    if non_finite.size:
        i = non_finite[0]
        raise ValueError(f"task {i}: has non-finite entries {matrix[i].tolist()}")
    close = _too_close(version, matrix, margin)
    if close.any():
        i, p, j = np.argwhere(close)[0]
        point = (start_state(version), goal(version, matrix[i]))[p]
        centre = puddles(version, matrix[i])[0][j]
        raise ValueError(
            f"task {i}: the {('start', 'goal')[p]} {point.tolist()} lies within radius "
            f"{PUDDLE_RADII[j]} + margin {margin} of puddle {j + 1} centred at {centre.tolist()} "
            f"(distance {np.linalg.norm(point - centre):.6g})"
        )
    return matrix


def _draw_legal_task(version: int, rng: np.random.Generator) -> np.ndarray:
    """Draw every entry from U[-0.5, 0.5]; redraw the whole task until it is legal."""
    while True:
        task = rng.uniform(TASK_LOW, TASK_HIGH, size=TASK_DIMS[version])
        if not _too_close(version, task[None], LEGAL_MARGIN).any():
            return task


def sample_tasks(version, n, seed) -> np.ndarray:
    """Draw ``n`` legal tasks (n, dim), one after another, with ``np.random.default_rng(seed)``.

    A drawn task whose start or goal lies within radius + LEGAL_MARGIN of a puddle is discarded
    whole and redrawn. ``seed`` is anything ``default_rng`` takes except None (task sequences must
    be reproducible from a seed, SPEC.md section 1).
    """
    version = check_version(version)
    if isinstance(n, bool) or operator.index(n) <= 0:
        raise ValueError(f"number of tasks must be a positive integer, got {n!r}")
    if seed is None:
        raise ValueError("sample_tasks needs an explicit seed (task sequences must be reproducible)")
    rng = np.random.default_rng(seed)
    return np.stack([_draw_legal_task(version, rng) for _ in range(operator.index(n))])


def save_tasks(path, version, tasks) -> None:
    """Validate and atomically write ``tasks`` to ``path`` as .npz arrays ``version`` and ``tasks``."""
    version = check_version(version)
    save_npz(Path(path), {"version": np.array(version), "tasks": validate_tasks(version, tasks)})


def load_tasks(path) -> tuple[int, np.ndarray]:
    """Read a file written by ``save_tasks`` (never unpickling); returns (version, tasks (n, dim)).

    Raises ValueError naming ``path`` for an unreadable file, missing or malformed arrays, and any
    task that ``validate_tasks`` refuses.
    """
    path = Path(path)
    data = load_npz(path)
    if set(data) != {"version", "tasks"}:
        raise ValueError(
            f"{path}: not a task file (arrays {sorted(data)}, expected ['tasks', 'version'])"
        )
    version, tasks = data["version"], data["tasks"]
    if version.shape != () or version.dtype.kind not in "iu":
        raise ValueError(f"{path}: 'version' must be an integer scalar, got {version!r}")
    if tasks.ndim != 2 or tasks.dtype.kind != "f":
        raise ValueError(
            f"{path}: 'tasks' must be a 2-D float array, got {tasks.dtype} {tasks.shape}"
        )
    try:
        version = check_version(int(version))
        return version, validate_tasks(version, tasks)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from err
