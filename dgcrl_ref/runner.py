"""One experiment run: an environment, a method, a seed, the paper's protocol (method page 5-6).

A run directory holds::

    config.json      the resolved configuration
    tasks.npz        the task sequence ("tasks", shape (N, task_dim))
    results.npz      learning_curves (N, E), horizons (N, E), p_end_of_task (N,), p_final (N,),
                     initial_thresholds (N,), demonstrations_added (N,)
    summary.json     average performance, forgetting, wall time, machine
    repository/      the final demonstration repository (methods that keep one)
    checkpoint/      the latest per-task checkpoint (kept, so a finished run can be inspected)
"""
from __future__ import annotations

import dataclasses
import os
import platform
import time
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

import gymnasium as gym
import numpy as np

import dgcrl_ref  # noqa: F401  (registers the environments)
from dgcrl_ref import checkpoint, metrics
from dgcrl_ref.curriculum import CurriculumConfig, TaskRecord, evaluate_agent, learn_task
from dgcrl_ref.io import load_json, load_npz, save_json, save_npz
from dgcrl_ref.learner import TD3Config, action_bound, make_learner
from dgcrl_ref.presets import EVALUATION_TASK_SEED, get_preset
from dgcrl_ref.progress import Progress
from dgcrl_ref.replay import ReplayBuffer
from dgcrl_ref.repository import Repository
from dgcrl_ref.rollout import zero_policy

METHODS = ("dgcrl", "naive", "reference", "itr", "etr")
"""dgcrl (the paper), naive (one TD3 through all tasks), reference (TD3 from scratch per task),
itr / etr (execute the best demonstration of the initial / DGCRL-grown repository)."""
LEARNING_METHODS = ("dgcrl", "naive", "reference")
REPOSITORY_METHODS = ("dgcrl", "itr", "etr")


class RunError(ValueError):
    """A bad configuration or run directory, found before any work starts."""


@dataclass(frozen=True)
class RunConfig:
    """The resolved configuration of one run, saved as config.json."""

    env: str
    """CLI environment name (dgcrl_ref.presets.PRESETS)."""
    method: str
    """One of METHODS."""
    seed: int
    """Seeds every random draw of the run (learner, minibatches, demonstration subsample)."""
    tasks: int
    """N, tasks in the sequence (50 in the paper)."""
    episodes: int
    """E, episodes per task."""
    task_seed: int
    """Seed of the task sequence (the same for every method and run seed)."""
    reset: str
    """Learner reset at each task: both / actor / critic / none."""
    beta_schedule: str
    noise_schedule: str
    exploration_noise: float
    delta_h: int
    batch_size: int
    buffer_size: int
    demos: str | None
    """Repository directory; None means the initial set shipped with the package."""
    demo_fraction: float
    """Fraction of the initial repository kept (sensitivity study: 0.2, 0.6, 1.0)."""
    backend: str
    device: str
    td3: TD3Config

    def to_json(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> "RunConfig":
        data = dict(data)
        data["td3"] = TD3Config(**{**data["td3"], "hidden": tuple(data["td3"]["hidden"])})
        return cls(**data)


def resolve_config(env: str, method: str = "dgcrl", seed: int = 6, **overrides) -> RunConfig:
    """The paper's settings for ``env`` and ``method`` (table A.1), with ``overrides`` applied.

    ``overrides`` may name any RunConfig field, and ``hidden``/``dtype`` for the learner.
    """
    preset = get_preset(env)
    if method not in METHODS:
        raise RunError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
    td3_fields = {k: overrides.pop(k) for k in ("hidden", "dtype", "layer_norm") if k in overrides}
    default_reset = {"naive": "none", "reference": "both"}.get(method, "both")
    if method != "dgcrl" and overrides.get("reset") not in (None, default_reset):
        raise RunError(f"--reset applies to dgcrl only ({method} always uses {default_reset!r})")
    values = dict(
        env=env, method=method, seed=seed, tasks=50, episodes=preset.episodes,
        task_seed=EVALUATION_TASK_SEED, reset=default_reset, beta_schedule="paper",
        noise_schedule="constant", exploration_noise=preset.exploration_noise,
        delta_h=preset.delta_h, batch_size=preset.batch_size, buffer_size=preset.buffer_size,
        demos=None, demo_fraction=1.0, backend="numpy", device="cpu",
        td3=dataclasses.replace(preset.td3, **td3_fields),
    )
    values.update({k: v for k, v in overrides.items() if v is not None})
    config = RunConfig(**values)
    _validate(config)
    return config


def _validate(config: RunConfig) -> None:
    for name in ("tasks", "episodes", "batch_size", "buffer_size"):
        if getattr(config, name) <= 0:
            raise RunError(f"--{name.replace('_', '-')} must be positive, got {getattr(config, name)}")
    if config.delta_h < 0 or config.exploration_noise < 0:
        raise RunError("delta_h and exploration_noise must be non-negative")
    if not 0 < config.demo_fraction <= 1:
        raise RunError(f"demonstration fraction must be in (0, 1], got {config.demo_fraction}")
    if config.method == "etr" and config.demos is None:
        raise RunError("etr executes a DGCRL-grown repository: pass --demos DGCRL_RUN_DIR")
    if config.demos is not None and not Path(config.demos).exists():
        raise RunError(f"demonstration repository {config.demos} does not exist")
    try:
        curriculum_config(config)
    except ValueError as err:
        raise RunError(str(err)) from err


def curriculum_config(config: RunConfig) -> CurriculumConfig:
    """The curriculum's share of a run's configuration (validated by CurriculumConfig)."""
    return CurriculumConfig(
        episodes=config.episodes, delta_h=config.delta_h, batch_size=config.batch_size,
        exploration_noise=config.exploration_noise, noise_schedule=config.noise_schedule,
        beta_schedule=config.beta_schedule, reset=config.reset,
        use_demonstrations=config.method == "dgcrl")


def shipped_demos_dir(env: str) -> Path:
    """Where the package keeps the initial demonstrations it ships for ``env``."""
    return Path(str(files("dgcrl_ref") / "data" / "initial_demos" / env))


def repository_dir(path: str | Path) -> Path:
    """Accept a repository directory or a run directory that contains ``repository/``."""
    path = Path(path)
    return path / "repository" if (path / "repository").is_dir() else path


def check_run_dir(config: RunConfig, run_dir: Path, resume: bool) -> None:
    """Refuse to start in a directory that holds another run, or a run without ``--resume``."""
    run_dir = Path(run_dir)
    if not run_dir.exists() or not any(run_dir.iterdir()):
        return
    config_path = run_dir / "config.json"
    if not resume:
        raise RunError(f"{run_dir} already holds files; pass --resume to continue that run "
                       "or choose another --out")
    if not config_path.is_file():
        raise RunError(f"{run_dir} holds files of something other than a dgcrl_ref run")
    try:
        stored = RunConfig.from_json(load_json(config_path))
    except (TypeError, KeyError, ValueError) as err:
        raise RunError(f"{config_path}: unreadable run configuration ({err})") from err
    if stored != config:
        diff = [f.name for f in dataclasses.fields(config)
                if getattr(stored, f.name) != getattr(config, f.name)]
        raise RunError(f"{run_dir} holds a run with a different configuration "
                       f"(differs in: {', '.join(diff)}); choose another --out")


def is_complete(run_dir: Path) -> bool:
    return (Path(run_dir) / "summary.json").is_file()


class _Run:
    """The objects of one run and the arrays it fills in, task by task."""

    def __init__(self, config: RunConfig, run_dir: Path):
        self.config, self.run_dir = config, Path(run_dir)
        preset = get_preset(config.env)
        self.env = gym.make(preset.env_id)
        self.tasks = preset.sample_tasks(config.tasks, config.task_seed)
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
            options = {} if config.device == "cpu" else {"device": config.device}
            self.learner = make_learner(config.backend, obs_dim, act_dim, max_action, config.td3,
                                        np.random.default_rng(learner_seq), **options)
            self.buffer = ReplayBuffer(obs_dim, act_dim, config.buffer_size)
        self.repository = None
        if config.method in REPOSITORY_METHODS:
            self.repository = self._initial_repository(np.random.default_rng(subsample_seq), act_dim)
        N, E = config.tasks, config.episodes
        self.arrays = {
            "learning_curves": np.full((N, E), np.nan),
            "horizons": np.zeros((N, E), dtype=np.int64),
            "p_end_of_task": np.full(N, np.nan),
            "initial_thresholds": np.full(N, np.nan),
            "demonstrations_added": np.zeros(N, dtype=np.int64),
        }
        self.tasks_done, self.elapsed = 0, 0.0

    def _initial_repository(self, rng: np.random.Generator, act_dim: int) -> Repository:
        c = self.config
        path = repository_dir(c.demos) if c.demos is not None else shipped_demos_dir(c.env)
        if not (path / "repository.json").is_file():
            raise RunError(f"no demonstration repository at {path}" + (
                "" if c.demos else f"; build one with: python -m dgcrl_ref build-demos {c.env}"))
        repo = Repository.load(path)
        if repo.act_dim != act_dim:
            raise RunError(f"{path}: demonstrations have act_dim {repo.act_dim}, {c.env} needs {act_dim}")
        return repo if c.demo_fraction == 1.0 else repo.subsample(c.demo_fraction, rng)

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
        root = self.run_dir / "checkpoint"
        if not (root / checkpoint.LATEST).is_file():
            return False
        done, arrays, state, repo = checkpoint.load_checkpoint(root, self.learner, self.buffer)
        self.tasks_done, self.elapsed = done, float(state["elapsed_s"])
        self.arrays.update(arrays)
        self.batch_rng.bit_generator.state = state["batch_rng"]
        if self.learner is not None:
            self.learner.rng.bit_generator.state = state["learner_rng"]
        if repo is not None:
            self.repository = repo
        return True

    # --- the protocol ----------------------------------------------------------------------------

    def run_task(self, i: int, progress: Progress) -> TaskRecord:
        c = self.config
        self.env.unwrapped.set_task(self.tasks[i])

        def on_episode(e: int, h: int, r: float) -> None:
            progress.episode(c.seed, i, c.tasks, e, c.episodes, h, r)

        if self.learner is not None:
            return learn_task(i, self.env, self.learner, self.buffer, self.repository,
                              curriculum_config(c), self.batch_rng, on_episode)
        # ITR / ETR: no learning, so every episode's evaluation is the selection's return.
        r = self.repository.select(self.env, self.act).threshold
        for e in range(c.episodes):
            on_episode(e, 0, r)
        return TaskRecord(np.full(c.episodes, r), np.zeros(c.episodes, dtype=np.int64), r, 0)

    def evaluate(self, i: int) -> float:
        """p_i with the current policy and repository (method page 5)."""
        self.env.unwrapped.set_task(self.tasks[i])
        return evaluate_agent(self.env, self.act, self.repository)


def run(config: RunConfig, run_dir: Path, resume: bool = False,
        progress: Progress | None = None, command: str = "") -> dict:
    """Run (or continue) one seed of one method; returns the summary written to summary.json."""
    run_dir = Path(run_dir)
    check_run_dir(config, run_dir, resume)
    if is_complete(run_dir):
        return load_json(run_dir / "summary.json")
    state = _Run(config, run_dir)
    progress = progress or Progress(config.tasks * config.episodes, enabled=False)
    run_dir.mkdir(parents=True, exist_ok=True)
    save_json(run_dir / "config.json", config.to_json())
    save_npz(run_dir / "tasks.npz", {"tasks": state.tasks})
    if resume and state.restore_checkpoint():
        progress.skip(state.tasks_done * config.episodes)
        progress.message(f"[{config.method} seed {config.seed}] resumed after task {state.tasks_done}")
    for i in range(state.tasks_done, config.tasks):
        started = time.monotonic()
        record = state.run_task(i, progress)
        state.arrays["learning_curves"][i] = record.curve
        state.arrays["horizons"][i] = record.horizons
        state.arrays["initial_thresholds"][i] = record.initial_threshold
        state.arrays["demonstrations_added"][i] = record.added
        state.arrays["p_end_of_task"][i] = state.evaluate(i)
        state.tasks_done = i + 1
        state.elapsed += time.monotonic() - started
        state.save_checkpoint()
        progress.message(
            f"[{config.method} seed {config.seed}] task {i + 1}/{config.tasks}: "
            f"last return {record.curve[-1]:.3f}, p_i {state.arrays['p_end_of_task'][i]:.3f}"
            + (f", repository {len(state.repository)}" if state.repository is not None else ""))
    return _finish(state, command)


def _finish(state: _Run, command: str) -> dict:
    started = time.monotonic()
    c = state.config
    p_final = np.array([state.evaluate(i) for i in range(c.tasks)])
    results = {**state.arrays, "p_final": p_final}
    save_npz(state.run_dir / "results.npz", results)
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
        "command": command,
    }
    save_json(state.run_dir / "summary.json", summary)
    return summary


def machine_info() -> dict:
    """Where a run ran: CPU model and count, platform, Python and NumPy versions."""
    return {"cpu": _cpu_model(), "cpus": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__}


def _cpu_model() -> str:
    cpuinfo = Path("/proc/cpuinfo")  # Linux; elsewhere platform.processor() is the best guess
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor()


def load_results(run_dir: Path) -> dict[str, np.ndarray]:
    """The arrays of a finished run."""
    return load_npz(Path(run_dir) / "results.npz")
