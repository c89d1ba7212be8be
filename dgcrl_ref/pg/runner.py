"""One run of a policy-gradient baseline: an environment, a method, a seed, the LLIRL protocol.

Its run directory holds the same kinds of files as a TD3 run's (:mod:`dgcrl_ref.runner`)::

    config.json      the resolved configuration (dgcrl_ref.pg.config.PGConfig)
    tasks.npz        the task sequence ("tasks", shape (N, task_dim)), the TD3 runs' sequence
    results.npz      learning_curves (N, I): one point per iteration, the mean return of its 16
                     rollouts before its update; p_end_of_task (N,), p_final (N,); the method's
                     extras (pretrain_curve, meta_returns, cluster_ids, copied_from, crp_choice)
    progress.csv     one row per iteration as the run goes: task (-1 for pre-/meta-training),
                     iteration, value
    summary.json     average performance, forgetting, wall time, machine, library versions
    checkpoint/      the latest per-task checkpoint (dgcrl_ref.checkpoint): the loop's arrays,
                     every policy's parameters and learner state, the generators' states

A run stopped at any moment resumes (``--resume``) from the last finished task and ends with
the same bits as one never stopped; pre-training (or meta-training, or clustering) counts as
part of task 1.
"""
from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

from dgcrl_ref import checkpoint, metrics
from dgcrl_ref.blas_threads import fixed_blas_threads
from dgcrl_ref.io import load_json, save_bytes, save_json, save_npz
from dgcrl_ref.pg.config import PGConfig
from dgcrl_ref.pg.protocol import PRETRAIN
from dgcrl_ref.pg.task_loop import TaskLoop
from dgcrl_ref.progress import Progress
from dgcrl_ref.provenance import machine_info, versions
from dgcrl_ref.runner import check_against_stored, is_complete

CSV_NAME = "progress.csv"
COLUMNS = ("task", "iteration", "value")
CHECKPOINT_FILES = checkpoint.expected_files(learner=True, buffer=False, repository=False)
"""arrays.npz, state.json and learner.npz (every slot's parameters and learner state)."""


def check_run_dir(config: PGConfig, run_dir: Path, resume: bool) -> None:
    """:func:`dgcrl_ref.runner.check_against_stored` for a policy-gradient run."""
    check_against_stored(config, run_dir, resume, lambda path: PGConfig.from_json(load_json(path)),
                         CHECKPOINT_FILES)


class _Params:
    """What :func:`dgcrl_ref.checkpoint.load_checkpoint` restores as the "learner": the loop's
    parameter arrays, kept until the loop can take them with its arrays and state."""

    def __init__(self, loop: TaskLoop):
        self.loop, self.params = loop, None

    def state_dict(self) -> dict[str, np.ndarray]:
        return self.loop.state_dict()

    def load_state_dict(self, params: dict[str, np.ndarray]) -> None:
        self.params = params


class IterationLog:
    """``progress.csv``: one row per iteration, flushed as it ends; rewritten from the checkpoint
    on resume (so it never holds rows of a task that is being run again)."""

    def __init__(self, run_dir: Path):
        self.path, self._file, self._writer = Path(run_dir) / CSV_NAME, None, None

    def start(self, loop: TaskLoop) -> None:
        lines = [",".join(COLUMNS)]
        if loop.tasks_done:  # the pre-/meta-training rows first, as they were written
            lines += [f"{PRETRAIN},{k},{float(v)!r}" for k, v in enumerate(pretraining_values(loop))]
        for i in range(loop.tasks_done):
            lines += [f"{i},{k},{float(v)!r}" for k, v in enumerate(loop.curves[i])]
        save_bytes(self.path, ("\n".join(lines) + "\n").encode())
        self._file = open(self.path, "a", newline="")
        self._writer = csv.writer(self._file, lineterminator="\n")

    def row(self, task: int, iteration: int, value: float) -> None:
        self._writer.writerow([task, iteration, repr(float(value))])
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()


def pretraining_values(loop: TaskLoop) -> np.ndarray:
    """The values ``on_iteration`` got before task 1: Robust's and Adaptive's pre-training curve,
    MAML's pre-adaptation meta-training returns; none for pg-naive and llirl."""
    if "pretrain_curve" in loop.extras:
        return loop.extras["pretrain_curve"]
    if "meta_returns" in loop.extras:
        return loop.extras["meta_returns"][0]
    return np.empty(0)


@fixed_blas_threads
def run(config: PGConfig, run_dir: Path, resume: bool = False, progress: Progress | None = None,
        command: str = "") -> dict:
    """Run (or continue) one seed of one policy-gradient method; returns summary.json's contents."""
    run_dir = Path(run_dir)
    check_run_dir(config, run_dir, resume)
    if is_complete(run_dir):
        return load_json(run_dir / "summary.json")
    progress = progress or Progress(config.tasks * config.iterations, enabled=False)
    log = IterationLog(run_dir)

    def on_iteration(task: int, k: int, value: float) -> None:
        log.row(task, k, value)
        if task != PRETRAIN:
            progress.episode(config.seed, task, config.tasks, k, config.iterations, None, value, "iteration")

    loop = config.make_loop(on_iteration)
    run_dir.mkdir(parents=True, exist_ok=True)
    save_json(run_dir / "config.json", config.to_json())
    save_npz(run_dir / "tasks.npz", {"tasks": loop.tasks})
    elapsed = 0.0
    root = run_dir / "checkpoint"
    if resume and (root / checkpoint.LATEST).is_file():
        elapsed = _restore(loop, root)
        progress.skip(loop.tasks_done * config.iterations)
        progress.message(f"[{config.method} seed {config.seed}] resumed after task {loop.tasks_done}")
    log.start(loop)
    try:
        if loop.tasks_done == 0:
            started = time.monotonic()
            loop.prepare()
            elapsed += time.monotonic() - started
        for i in range(loop.tasks_done, config.tasks):
            started = time.monotonic()
            loop.learn(i)
            elapsed += time.monotonic() - started
            checkpoint.save_checkpoint(root, loop.tasks_done, arrays=loop.arrays(),
                                       state={"elapsed_s": elapsed, "loop": loop.json_state()},
                                       learner=_Params(loop))
            progress.message(f"[{config.method} seed {config.seed}] task {i + 1}/{config.tasks}: "
                             f"last value {loop.curves[i, -1]:.3f}, p_i {loop.p_end[i]:.3f}")
    finally:
        log.close()
    started = time.monotonic()
    p_final = loop.result().p_final
    elapsed += time.monotonic() - started
    return _finish(config, run_dir, {**loop.arrays(), "p_final": p_final}, elapsed, command)


def load_loop(run_dir: Path) -> TaskLoop:
    """The loop of the run in ``run_dir`` as its latest checkpoint left it: its policies (and
    learners) after the last task it finished, for analyses that evaluate them in other ways.
    A finished run keeps its checkpoint in the run directory (results/ does not)."""
    run_dir = Path(run_dir)
    config = PGConfig.from_json(load_json(run_dir / "config.json"))
    root = run_dir / "checkpoint"
    if not (root / checkpoint.LATEST).is_file():
        raise checkpoint.CheckpointError(f"{root}: no checkpoint to load")
    loop = config.make_loop()
    _restore(loop, root)
    return loop


def _restore(loop: TaskLoop, root: Path) -> float:
    """Put ``loop`` back into the latest checkpoint; the run's elapsed seconds so far."""
    shapes = {name: array.shape for name, array in loop.arrays().items()}
    holder = _Params(loop)
    _, arrays, state, _ = checkpoint.load_checkpoint(root, len(loop.tasks), shapes, learner=holder)
    try:
        loop.restore(arrays, holder.params, state["loop"])
        return float(state["elapsed_s"])
    except (KeyError, TypeError, ValueError) as err:
        raise checkpoint.CheckpointError(f"{root}: damaged checkpoint ({err})") from err


def _finish(config: PGConfig, run_dir: Path, results: dict[str, np.ndarray], elapsed: float,
            command: str) -> dict:
    save_npz(run_dir / "results.npz", results, compressed=True)
    summary = {
        "env": config.env, "method": config.method, "seed": config.seed, "tasks": config.tasks,
        "iterations": config.iterations,
        "average_performance": metrics.average_performance(results["p_final"]),
        "forgetting": metrics.forgetting(results["p_end_of_task"], results["p_final"]),
        "forward_transfer": None,
        "forward_transfer_note": "needs the reference method's run: python -m dgcrl_ref report",
        "wall_time_s": round(elapsed, 3),
        "machine": machine_info(),
        "versions": versions(),
        "command": command,
    }
    save_json(run_dir / "summary.json", summary)
    return summary
