"""One experiment run: an environment, a method, a seed, the paper's protocol (SPEC.md section 3).

A run directory holds::

    config.json      the resolved configuration (dgcrl_ref.config.RunConfig)
    tasks.npz        the task sequence ("tasks", shape (N, task_dim))
    results.npz      the per-episode trace (N, E) per field of dgcrl_ref.trace.FIELDS
                     (learning_curves, horizons, thresholds, betas, rolled_back, added, ...),
                     p_end_of_task (N,), p_final (N,), initial_thresholds (N,)
    progress.csv     the same trace, one row per episode, written as the run goes
    summary.json     average performance, forgetting, wall time, machine, library versions
    repository/      the final demonstration repository (methods that keep one)
    checkpoint/      the latest per-task checkpoint (kept, so a finished run can be inspected)
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from dgcrl_ref import checkpoint, metrics, released_loop, task_free, trace
from dgcrl_ref.blas_threads import fixed_blas_threads
from dgcrl_ref.config import (
    LEARNING_METHODS,
    REPOSITORY_METHODS,
    RunConfig,
    RunError,
    curriculum_config,
    load_initial_repository,
    make_env,
)
from dgcrl_ref.curriculum import TaskRecord, evaluate_agent, evaluate_on_tasks, learn_task
from dgcrl_ref.episode_log import EpisodeLog
from dgcrl_ref.io import is_unfinished_write, load_json, load_npz, save_json, save_npz, unwritable_reason
from dgcrl_ref.learner import action_bound, make_learner, with_noise_unit
from dgcrl_ref.presets import get_preset
from dgcrl_ref.progress import Progress
from dgcrl_ref.provenance import machine_info, versions
from dgcrl_ref.replay import ReplayBuffer
from dgcrl_ref.repository import Selection
from dgcrl_ref.rollout import zero_policy


RUN_LOG = "run.log"
"""The log a driver (the sweep) keeps in a run directory; it does not make the folder a run."""


def stored_config_path(run_dir: Path, resume: bool) -> Path | None:
    """The config.json of the run ``run_dir`` holds, which a resume must match; None for a new
    or empty folder. RunError for a file, a place that cannot be written, a folder holding
    anything but a run, or a run without ``resume``.

    A folder that holds only a driver's log and the temporary files of writes cut short (a run
    killed while it wrote its first config.json) holds no run: those temporary files are
    removed and the run starts afresh."""
    run_dir = Path(run_dir)
    reason = unwritable_reason(run_dir)
    if reason:
        raise RunError(f"{reason}: choose another --out")
    if not run_dir.exists():
        return None
    entries = list(run_dir.iterdir())
    if all(p.name == RUN_LOG or (is_unfinished_write(p) and p.is_file()) for p in entries):
        for p in entries:
            if p.name != RUN_LOG:
                p.unlink()
        return None
    config_path = run_dir / "config.json"
    if not resume:
        raise RunError(f"{run_dir} already holds files; pass --resume to continue that run "
                       "or choose another --out")
    if not config_path.is_file():
        raise RunError(f"{run_dir} holds files of something other than a dgcrl_ref run")
    return config_path


def check_against_stored(config, run_dir: Path, resume: bool, read, files: set[str]) -> None:
    """Refuse a run directory that cannot take this run (:func:`stored_config_path`), or one
    whose run has another configuration (``read(config_path)`` gives the stored one) or a
    damaged checkpoint (which must hold ``files``). For every kind of run configuration."""
    run_dir = Path(run_dir)
    config_path = stored_config_path(run_dir, resume)
    if config_path is None:
        return
    try:
        stored = read(config_path)
    except (TypeError, KeyError, ValueError) as err:
        raise RunError(f"{config_path}: unreadable run configuration ({err})") from err
    if stored != config:
        diff = [f.name for f in dataclasses.fields(config)
                if getattr(stored, f.name) != getattr(config, f.name)]
        raise RunError(f"{run_dir} holds a run with a different configuration "
                       f"(differs in: {', '.join(diff)}); choose another --out")
    root = run_dir / "checkpoint"
    if (root / checkpoint.LATEST).is_file() and not is_complete(run_dir):
        checkpoint.verified_folder(root, config.tasks, files)


def check_run_dir(config: RunConfig, run_dir: Path, resume: bool) -> None:
    """:func:`check_against_stored` for a TD3 method's run."""
    learning = config.method in LEARNING_METHODS
    check_against_stored(config, run_dir, resume,
                         lambda path: RunConfig.from_json(load_json(path), run_dir),
                         checkpoint.expected_files(learning, learning, config.method == "dgcrl"))


def _check_same_demos(state: "_Run", run_dir: Path) -> None:
    """A run continued (or rerun) from its config.json must start from the demonstrations it
    recorded: their content hash, where config.json holds one (runs made before it do not)."""
    path = run_dir / "config.json"
    recorded = load_json(path).get("demos_sha256") if path.is_file() else None
    if recorded is not None and recorded != state.demos_sha256:
        raise RunError(f"{path} records demonstrations with SHA-256 {recorded[:12]}..., but "
                       f"{state.config.demos or 'the shipped set'} now holds {state.demos_sha256[:12]}...: "
                       "the starting repository changed since the run was made")


def holds_run(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds a run that ``--resume`` can continue (or that is finished)."""
    return (Path(run_dir) / "config.json").is_file()


def is_complete(run_dir: Path) -> bool:
    return (Path(run_dir) / "summary.json").is_file()


class _Run:
    """The objects of one run and the arrays it fills in, task by task."""

    def __init__(self, config: RunConfig, run_dir: Path):
        self.config, self.run_dir = config, Path(run_dir)
        self.env = make_env(config.env)
        self.curriculum = curriculum_config(config)
        # The released code's loop tests on a second env holding the same task (DG_train.py's eval_env).
        self.eval_env = (make_env(config.env) if config.method == "dgcrl"
                         and self.curriculum.curriculum == "released-code" else None)
        self.tasks = get_preset(config.env).sample_tasks(config.tasks, config.task_seed)
        learner_seq, batch_seq, subsample_seq = np.random.SeedSequence(config.seed).spawn(3)
        self.batch_rng = np.random.default_rng(batch_seq)
        obs_dim = self.env.observation_space.shape[0]
        act_dim = self.env.action_space.shape[0]
        self.learner = self.buffer = None
        if config.method in LEARNING_METHODS:
            try:
                max_action = action_bound(self.env.action_space)
            except ValueError as err:
                raise RunError(str(err)) from err
            self.learner = make_learner(config.backend, obs_dim, act_dim, max_action,
                                        with_noise_unit(config.td3, self.curriculum.noise_unit),
                                        np.random.default_rng(learner_seq), device=config.device)
            self.buffer = ReplayBuffer(obs_dim, act_dim, config.buffer_size)
        self.repository = self.demos_sha256 = None
        if config.method in REPOSITORY_METHODS:
            repo = load_initial_repository(config, self.env)
            self.demos_sha256 = repo.content_sha256()
            self.repository = (repo if config.demo_fraction == 1.0 else
                               repo.subsample(config.demo_fraction, np.random.default_rng(subsample_seq)))
        N, E = config.tasks, config.episodes
        self.arrays = {**trace.empty(N, E), "p_end_of_task": np.full(N, np.nan),
                       "initial_thresholds": np.full(N, np.nan)}
        self.tasks_done, self.elapsed = 0, 0.0
        self.recorded = None
        """ITR/ETR on an env where the task enters only the reward: every demonstration's
        replay, recorded once (the repository and the zero continuation never change)."""

    @property
    def act(self):
        """The continuation policy after a demonstration: TD3's actor, or zeros for ITR/ETR."""
        if self.learner is not None:
            return self.learner.act
        return zero_policy(self.env.action_space.shape[0])

    # --- checkpoints ---------------------------------------------------------------------------

    def save_checkpoint(self) -> None:
        state = {"elapsed_s": self.elapsed, "batch_rng": self.batch_rng.bit_generator.state}
        if self.learner is not None:
            state["learner_rng"] = self.learner.rng.bit_generator.state
        checkpoint.save_checkpoint(
            self.run_dir / "checkpoint", self.tasks_done, arrays=self.arrays, state=state,
            learner=self.learner, buffer=self.buffer,
            repository=self.repository if self.config.method == "dgcrl" else None)

    def restore_checkpoint(self) -> bool:
        """Continue from the latest checkpoint, verified byte by byte (CheckpointError if damaged)."""
        root = self.run_dir / "checkpoint"
        if not (root / checkpoint.LATEST).is_file():
            return False
        shapes = {name: array.shape for name, array in self.arrays.items()}
        done, arrays, state, repo = checkpoint.load_checkpoint(
            root, self.config.tasks, shapes, self.learner, self.buffer,
            repository=self.config.method == "dgcrl")
        try:
            self.elapsed = float(state["elapsed_s"])
            self.batch_rng.bit_generator.state = state["batch_rng"]
            if self.learner is not None:
                self.learner.rng.bit_generator.state = state["learner_rng"]
        except (KeyError, TypeError, ValueError) as err:
            raise checkpoint.CheckpointError(f"{root}: damaged random-generator state ({err})") from err
        self.tasks_done = done
        self.arrays.update(arrays)
        if repo is not None:
            self.repository = repo
        return True

    # --- the protocol ----------------------------------------------------------------------------

    def run_task(self, i: int, progress: Progress, log: EpisodeLog) -> TaskRecord:
        c = self.config
        self.env.unwrapped.set_task(self.tasks[i])

        def on_episode(e: int, row: dict) -> None:
            log.episode(i, e, row)
            progress.episode(c.seed, i, c.tasks, e, c.episodes, row["horizons"], row["learning_curves"])

        if self.eval_env is not None:
            self.eval_env.unwrapped.set_task(self.tasks[i])
            guided_before = bool(trace.tasks_guided(self.arrays["guide_index"][:i]).any())
            return released_loop.learn_task(i, self.env, self.eval_env, self.learner, self.buffer,
                                            self.repository, self.curriculum, self.batch_rng, on_episode,
                                            guided_before=guided_before)
        if self.learner is not None:
            return learn_task(i, self.env, self.learner, self.buffer, self.repository,
                              self.curriculum, self.batch_rng, on_episode)
        # ITR / ETR: no learning, so every episode executes the same best demonstration in full.
        selection = self.replay_selection(i)
        rows = trace.empty(c.episodes)
        length = self.repository[selection.index].length
        for e in range(c.episodes):
            row = {"learning_curves": selection.threshold, "horizons": length,
                   "guide_index": selection.index, "guide_length": length}
            for name, value in row.items():
                rows[name][e] = value
            on_episode(e, {name: rows[name][e] for name in rows})
        return TaskRecord(rows, selection.threshold)

    def replay_selection(self, i: int) -> Selection:
        """ITR / ETR: the guide of task i, from replays recorded once for the whole run where
        the env allows it (:mod:`dgcrl_ref.task_free`; the same returns to the bit)."""
        self.env.unwrapped.set_task(self.tasks[i])
        if not task_free.reusable(self.env):
            return self.repository.select(self.env, self.act)
        if self.recorded is None:
            self.recorded = task_free.record(self.env, self.repository, self.act)
        return self.recorded.select(self.env, self.tasks[i])

    def evaluate(self, i: int) -> float:
        """p_i with the current policy and repository (SPEC.md section 4)."""
        if self.learner is None:
            return self.replay_selection(i).threshold
        self.env.unwrapped.set_task(self.tasks[i])
        return evaluate_agent(self.env, self.act, self.repository)

    def evaluate_all(self) -> np.ndarray:
        """p_i(T) of every task with the final policy and repository."""
        if self.learner is None:
            return np.array([self.evaluate(i) for i in range(self.config.tasks)])
        return evaluate_on_tasks(self.env, self.act, self.repository, self.tasks)


@fixed_blas_threads
def run(config: RunConfig, run_dir: Path, resume: bool = False, progress: Progress | None = None,
        command: str = "", tensorboard: Path | None = None) -> dict:
    """Run (or continue) one seed of one method; returns the summary written to summary.json.

    ``tensorboard``: a folder for TensorBoard scalars of the trace (needs tensorboardX).
    """
    run_dir = Path(run_dir)
    check_run_dir(config, run_dir, resume)
    if is_complete(run_dir):
        return load_json(run_dir / "summary.json")
    state = _Run(config, run_dir)
    progress = progress or Progress(config.tasks * config.episodes, enabled=False)
    log = EpisodeLog(run_dir, tensorboard, config.episodes)
    _check_same_demos(state, run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    save_json(run_dir / "config.json", {**config.to_json(run_dir), **(
        {"demos_sha256": state.demos_sha256} if state.demos_sha256 else {})})
    save_npz(run_dir / "tasks.npz", {"tasks": state.tasks})
    if resume and state.restore_checkpoint():
        progress.skip(state.tasks_done * config.episodes)
        progress.message(f"[{config.method} seed {config.seed}] resumed after task {state.tasks_done}")
    log.start(state.arrays, state.tasks_done)
    try:
        for i in range(state.tasks_done, config.tasks):
            _run_task(state, i, progress, log)
    finally:
        log.close()
    return _finish(state, command)


def _run_task(state: _Run, i: int, progress: Progress, log: EpisodeLog) -> None:
    """Task i: Algorithm 1 (or ITR/ETR), p_i(i Delta), then the checkpoint."""
    started, c = time.monotonic(), state.config
    record = state.run_task(i, progress, log)
    for name, values in record.trace.items():
        state.arrays[name][i] = values
    state.arrays["initial_thresholds"][i] = record.initial_threshold
    state.arrays["p_end_of_task"][i] = state.evaluate(i)
    state.tasks_done = i + 1
    state.elapsed += time.monotonic() - started
    state.save_checkpoint()
    progress.message(
        f"[{c.method} seed {c.seed}] task {i + 1}/{c.tasks}: "
        f"last return {record.curve[-1]:.3f}, p_i {state.arrays['p_end_of_task'][i]:.3f}"
        + (f", repository {len(state.repository)}" if state.repository is not None else ""))


def _finish(state: _Run, command: str) -> dict:
    started = time.monotonic()
    c = state.config
    p_final = state.evaluate_all()
    results = {**state.arrays, "p_final": p_final}
    save_npz(state.run_dir / "results.npz", results, compressed=True)
    if state.repository is not None:
        state.repository.save(state.run_dir / "repository")
    state.elapsed += time.monotonic() - started
    summary = {
        "env": c.env, "method": c.method, "seed": c.seed, "tasks": c.tasks, "episodes": c.episodes,
        "average_performance": metrics.average_performance(p_final),
        "forgetting": metrics.forgetting(results["p_end_of_task"], p_final),
        "forward_transfer": None,
        "forward_transfer_note": "needs the reference method's run: python -m dgcrl_ref report",
        "repository_size": None if state.repository is None else len(state.repository),
        "wall_time_s": round(state.elapsed, 3),
        "machine": machine_info(),
        "backend": c.backend if c.method in LEARNING_METHODS else None,
        "versions": versions(),
        "command": command,
    }
    save_json(state.run_dir / "summary.json", summary)
    return summary


def load_results(run_dir: Path) -> dict[str, np.ndarray]:
    """The arrays of a finished run."""
    return load_npz(Path(run_dir) / "results.npz")
