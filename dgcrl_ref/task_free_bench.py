"""``python -m dgcrl_ref.bench replay``: what recording each replay once buys (:mod:`dgcrl_ref.task_free`).

    python -m dgcrl_ref.bench replay [--env hopper] [--demos default] [--tasks 50]

Two measurements on a locomotion env, each made both ways: per task (every demonstration
replayed on every task, the path the navigation envs keep) and recorded (every demonstration
replayed once, its return on each task computed from the recorded velocities):

1. selection: the guide of each of ``--tasks`` evaluation tasks, with the zero continuation
   (ITR's, ETR's and a set's quality measure);
2. an ITR run of ``--tasks`` tasks (``python -m dgcrl_ref ENV --method itr``): per task a
   selection and p_i(i Delta), then p_i(T) on every task.

Each line gives both wall times, their ratio and whether the two ways agree to the bit (the
selections' returns; the runs' ``results.npz`` arrays). The per-task way is the same code with
:func:`dgcrl_ref.task_free.reusable` answering False.
"""
from __future__ import annotations

import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

import gymnasium as gym
import numpy as np

from dgcrl_ref import commandline, task_free
from dgcrl_ref.config import resolve_config
from dgcrl_ref.initial_demos import SHIPPED_SETS, shipped_demos_dir
from dgcrl_ref.io import load_npz
from dgcrl_ref.presets import EVALUATION_TASK_SEED, get_preset
from dgcrl_ref.repository import Repository
from dgcrl_ref.rollout import zero_policy
from dgcrl_ref.runner import run

LOCOMOTION = ("hopper", "half-cheetah", "ant")


@contextmanager
def per_task():
    """Every replay on every task: the recorded path switched off."""
    with mock.patch.object(task_free, "reusable", lambda env: False):
        yield


def _timed(work):
    started = time.perf_counter()
    result = work()
    return time.perf_counter() - started, result


def selection(env_name: str, demos: str, tasks: int) -> tuple[float, float, bool]:
    """(per-task s, recorded s, bit-identical) for the guides of ``tasks`` evaluation tasks."""
    env = gym.make(get_preset(env_name).env_id)
    repository = Repository.load(shipped_demos_dir(env_name, demos))
    task_list = get_preset(env_name).sample_tasks(tasks, EVALUATION_TASK_SEED)
    zeros = zero_policy(repository.act_dim)

    def select():
        return task_free.select_on_tasks(env, repository, zeros, task_list)

    with per_task():
        slow, replayed = _timed(select)
    fast, recorded = _timed(select)
    same = all(a.returns.tobytes() == b.returns.tobytes() for a, b in zip(recorded, replayed))
    return slow, fast, same


def itr_run(env_name: str, demos: str, tasks: int) -> tuple[float, float, bool]:
    """(per-task s, recorded s, bit-identical results.npz) of one ITR run."""
    config = resolve_config(env_name, "itr", 6, tasks=tasks,
                            **({} if demos == "default" else {"demos": demos}))
    with tempfile.TemporaryDirectory() as root:
        with per_task():
            slow, _ = _timed(lambda: run(config, Path(root) / "per-task"))
        fast, _ = _timed(lambda: run(config, Path(root) / "recorded"))
        a, b = (load_npz(Path(root) / name / "results.npz") for name in ("per-task", "recorded"))
        same = a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)
    return slow, fast, same


def table(env_name: str, demos: str, tasks: int) -> str:
    count = len(Repository.load(shipped_demos_dir(env_name, demos)))
    lines = [f"{env_name}, set {demos} ({count} demonstrations), {tasks} tasks",
             "| part | per task (s) | recorded (s) | speed-up | bit-identical |",
             "|---|---:|---:|---:|---|"]
    for name, measure in (("selection", selection), ("ITR run", itr_run)):
        slow, fast, same = measure(env_name, demos, tasks)
        lines.append(f"| {name} | {slow:.2f} | {fast:.2f} | {slow / fast:.1f}x | {'yes' if same else 'NO'} |")
    return "\n".join(lines)


def add_parser(sub) -> None:
    replay = sub.add_parser("replay", help="recorded replays against replays per task (dgcrl_ref.task_free_bench)")
    replay.add_argument("--env", choices=LOCOMOTION, default="hopper")
    replay.add_argument("--demos", choices=SHIPPED_SETS, default="default", help="shipped set (default: default)")
    replay.add_argument("--tasks", type=commandline.positive_int, default=50,
                        help="evaluation tasks (default 50, the protocol's N)")
