"""Task layout, legality, seeded sampling and task files (SPEC.md section 1)."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dgcrl_ref.envs.tasks import (
    DEFAULT_TASKS,
    TASK_DIMS,
    goal,
    load_tasks,
    puddles,
    sample_tasks,
    save_tasks,
    start_state,
    validate_tasks,
)

RADII = (0.1, 0.15, 0.2)
STARTS = {1: (0.0, 0.0), 2: (-0.5, -0.5), 3: (0.0, 0.0)}
versions = st.sampled_from((1, 2, 3))
seeds = st.integers(0, 2**63 - 1)


def clearances(version, task):
    """min over puddles j and p in {start, goal} of ||p - c_j|| - r_j (inf without puddles)."""
    g = task[0:2] if version == 1 else (0.5, 0.5) if version == 2 else task[6:8]
    centres = [] if version == 1 else [task[2 * j : 2 * j + 2] for j in range(3)]
    return min(
        (math.dist(p, c) - r for p in (STARTS[version], g) for c, r in zip(centres, RADII)),
        default=math.inf,
    )


def test_layout():
    assert TASK_DIMS == {1: 2, 2: 6, 3: 8}
    task3 = np.arange(8.0) / 10
    np.testing.assert_array_equal(goal(3, task3), [0.6, 0.7])
    centres, radii = puddles(3, task3)
    np.testing.assert_array_equal(centres, [[0.0, 0.1], [0.2, 0.3], [0.4, 0.5]])
    np.testing.assert_array_equal(radii, RADII)
    np.testing.assert_array_equal(goal(2, task3[:6]), [0.5, 0.5])
    np.testing.assert_array_equal(goal(1, task3[:2]), [0.0, 0.1])
    assert puddles(1, task3[:2])[0].shape == (0, 2)
    for version, start in STARTS.items():
        np.testing.assert_array_equal(start_state(version), start)


def test_default_tasks_are_legal():
    for version, task in DEFAULT_TASKS.items():
        validate_tasks(version, [task])


@given(versions, st.integers(1, 30), seeds)
def test_sampled_tasks_are_legal_and_in_range(version, n, seed):
    tasks = sample_tasks(version, n, seed)
    assert tasks.shape == (n, TASK_DIMS[version]) and tasks.dtype == np.float64
    assert np.all((tasks >= -0.5) & (tasks <= 0.5))
    assert all(clearances(version, task) > 0.01 for task in tasks)
    np.testing.assert_array_equal(validate_tasks(version, tasks), tasks)


@given(versions, seeds)
def test_same_seed_same_tasks_different_seed_different_tasks(version, seed):
    tasks = sample_tasks(version, 5, seed)
    np.testing.assert_array_equal(tasks, sample_tasks(version, 5, seed))
    assert not np.array_equal(tasks, sample_tasks(version, 5, seed + 1))


@pytest.mark.parametrize("version", (1, 2, 3))
def test_save_load_round_trip(tmp_path, version):
    tasks = sample_tasks(version, 50, seed=version)
    path = tmp_path / "tasks.npz"
    save_tasks(path, version, tasks)
    loaded_version, loaded = load_tasks(path)
    assert loaded_version == version
    np.testing.assert_array_equal(loaded, tasks)


@pytest.mark.parametrize(
    "version, tasks, message",
    [
        (2, [[0.0] * 6, [0.1] * 5], r"task 1: has shape \(5,\).*6 numbers"),
        (1, [[0.1, 0.2], [0.3, math.nan]], "task 1: has non-finite"),
        (3, [[0.3, 0.3, -0.3, -0.3, 0.4, -0.4, math.inf, 0.1]], "task 0: has non-finite"),
        (3, [DEFAULT_TASKS[3], (0.05, 0.0, 0.4, 0.4, -0.4, -0.4, -0.2, 0.2)], "task 1: the start"),
        (2, [(-0.44, -0.5, 0.3, -0.3, 0.0, 0.4)], "task 0: the start"),
        (3, [(0.3, 0.3, -0.3, -0.3, 0.4, -0.4, 0.25, 0.25)], "task 0: the goal.*puddle 1"),
        (2, [(0.0, 0.0, 0.5, 0.6, -0.4, 0.4)], "task 0: the goal.*puddle 2"),
        (1, [], "non-empty"),
        (1, [["a", "b"]], "task 0: not a vector of numbers"),
        (5, [[0.0, 0.0]], "version"),
    ],
)
def test_validate_refuses_with_clear_messages(version, tasks, message):
    with pytest.raises(ValueError, match=message):
        validate_tasks(version, tasks)


def test_margin_applies_on_the_boundary():
    # Start (0, 0) at distance 0.105 from puddle 1 (radius 0.1): inside the 0.01 margin.
    task = (0.105, 0.0, 0.4, 0.4, -0.4, -0.4, -0.2, 0.2)
    with pytest.raises(ValueError, match="margin 0.01"):
        validate_tasks(3, [task])
    validate_tasks(3, [task], margin=0.0)


@pytest.mark.parametrize(
    "kwargs", [{"n": 0}, {"n": -3}, {"version": 0}, {"version": True}, {"seed": None}]
)
def test_sample_refuses_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        sample_tasks(**{"version": 2, "n": 3, "seed": 0, **kwargs})


def test_save_refuses_illegal_tasks(tmp_path):
    with pytest.raises(ValueError, match="task 0: the start"):
        save_tasks(tmp_path / "t.npz", 2, [(-0.5, -0.45, 0.3, 0.3, 0.0, 0.0)])
    assert not (tmp_path / "t.npz").exists()


def test_load_refuses_corrupt_file(tmp_path):
    path = tmp_path / "corrupt.npz"
    path.write_bytes(b"PK\x03\x04 definitely not a zip archive")
    with pytest.raises(ValueError, match="corrupt.npz"):
        load_tasks(path)


@pytest.mark.parametrize(
    "arrays, message",
    [
        ({"tasks": np.zeros((2, 2))}, "not a task file"),
        ({"version": np.array(1), "tasks": np.zeros((2, 2)), "extra": np.zeros(1)}, "not a task file"),
        ({"version": np.array(1.0), "tasks": np.zeros((2, 2))}, "integer scalar"),
        ({"version": np.array(1), "tasks": np.zeros(2)}, "2-D float"),
        ({"version": np.array(7), "tasks": np.zeros((2, 2))}, "version"),
        ({"version": np.array(2), "tasks": np.zeros((2, 2))}, "task 0: has shape"),
        ({"version": np.array(1), "tasks": np.array([[0.1, np.nan]])}, "task 0: has non-finite"),
        ({"version": np.array(2), "tasks": np.array([[-0.5, -0.5, 0.3, 0.3, 0, 0]])}, "task 0: the start"),
    ],
)
def test_load_refuses_malformed_files_naming_them(tmp_path, arrays, message):
    path = tmp_path / "bad_tasks.npz"
    np.savez(path, **arrays)
    with pytest.raises(ValueError, match=f"bad_tasks.npz.*{message}"):
        load_tasks(path)


def test_load_never_unpickles(tmp_path):
    path = tmp_path / "pickled.npz"
    np.savez(path, version=np.array(1), tasks=np.array([[0.1, 0.2]], dtype=object))
    with pytest.raises(ValueError, match="pickled.npz"):
        load_tasks(path)
