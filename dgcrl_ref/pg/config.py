"""The configuration of one run of a policy-gradient baseline (``--method pg-naive``, ``robust``,
``adaptive``, ``maml``, ``llirl``): the LLIRL code's settings (:mod:`dgcrl_ref.pg.protocol`) and
the checks made before any work starts."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from dgcrl_ref.config import RunError
from dgcrl_ref.envs.navigation import REWARD_TERMS
from dgcrl_ref.pg import adaptive, llirl, maml_method, naive, robust
from dgcrl_ref.pg.gaussian import HIDDEN
from dgcrl_ref.pg.lstm import EMBED_SIZE, HIDDEN_SIZE
from dgcrl_ref.pg.protocol import ITERATIONS, OnIteration
from dgcrl_ref.pg.sampler import BATCH_SIZE
from dgcrl_ref.pg.task_loop import TaskLoop
from dgcrl_ref.presets import EVALUATION_TASK_SEED, PRESETS, get_preset

LOOPS = {naive.METHOD: naive.PGNaive, robust.METHOD: robust.Robust, adaptive.METHOD: adaptive.Adaptive,
         maml_method.METHOD: maml_method.MAML, llirl.METHOD: llirl.LLIRL}
"""Each method's :class:`~dgcrl_ref.pg.task_loop.TaskLoop`."""
PG_METHODS = tuple(LOOPS)
FORMAT = "dgcrl_ref.pg/1"
"""``config_format`` of a policy-gradient run's config.json (the TD3 runs' is an integer)."""
DEFAULT_TASKS = 50
"""N, the paper's section 5 (as for every method)."""


@dataclass(frozen=True)
class PGConfig:
    """The resolved configuration of one policy-gradient run, saved as config.json."""

    env: str
    """CLI environment name, a key of :data:`dgcrl_ref.presets.PRESETS`."""
    method: str
    """One of :data:`PG_METHODS`."""
    seed: int
    """Seeds every random draw of the run (the six streams of :class:`~dgcrl_ref.pg.protocol.Streams`)."""
    tasks: int
    """N, tasks in the sequence (50 in the paper)."""
    iterations: int
    """Iterations per task, and of pre-/meta-training (LLIRL's ``num_iter``: 100 navigation, 200
    hopper, 500 half-cheetah and ant; :data:`~dgcrl_ref.pg.protocol.ITERATIONS`)."""
    task_seed: int
    """Seed of the task sequence (the same for every method and run seed)."""
    batch_size: int
    """Rollouts per iteration (16, LLIRL's ``--batch_size``)."""
    hidden: tuple[int, ...]
    """Policy widths: the Gaussian MLP's hidden layers (2 x 200, ``baselines.py``:51-54); for
    ``adaptive`` (embedding width, LSTM width), 200 and 200 (``normal_mlp.py``:54-55)."""
    reward: str = "authors"
    """Navigation's reward variant (SPEC.md section 2): "authors" (default, the environment every
    other method of the table runs), "llirl" (LLIRL's ``navigation.py``, the one the paper's
    baseline numbers came from; differs on v2 and v3) or "paper-text". MuJoCo: "authors" only."""
    dtype: str = "float64"
    """Arithmetic of the policy and its learner (:func:`default_dtype`): float64, or for
    ``adaptive`` float32 (its default, :data:`dgcrl_ref.pg.adaptive.DTYPE`) or float64. A config.json
    without the field (made before 2026-12-21, when every run was float64) reads as float64."""

    def to_json(self) -> dict:
        return {**dataclasses.asdict(self), "config_format": FORMAT}

    @classmethod
    def from_json(cls, data: dict) -> "PGConfig":
        if data.get("config_format") != FORMAT:
            raise ValueError(f"config_format {data.get('config_format')!r} is not {FORMAT!r}")
        fields = {f.name for f in dataclasses.fields(cls)}
        config = {key: value for key, value in data.items() if key in fields}
        return cls(**{**config, "hidden": tuple(config["hidden"])})

    def make_loop(self, on_iteration: OnIteration | None = None) -> TaskLoop:
        """The method's loop on the run's task sequence, seeded from :attr:`seed`."""
        tasks = get_preset(self.env).sample_tasks(self.tasks, self.task_seed)
        widths = ({"embed_size": self.hidden[0], "hidden_size": self.hidden[1], "dtype": self.dtype}
                  if self.method == adaptive.METHOD else {"hidden": self.hidden})
        env_kwargs = {"reward": self.reward} if self.env.startswith("navigation") else None
        return LOOPS[self.method](self.env, tasks, self.iterations, np.random.default_rng(self.seed),
                                  batch_size=self.batch_size, env_kwargs=env_kwargs,
                                  on_iteration=on_iteration, **widths)


def default_hidden(method: str) -> tuple[int, ...]:
    """``--hidden`` when none is given: Adaptive's (embedding, LSTM) widths, else the Gaussian
    MLP's hidden layers (LLIRL ``normal_mlp.py``:54-55, ``baselines.py``:51-54)."""
    return (EMBED_SIZE, HIDDEN_SIZE) if method == adaptive.METHOD else HIDDEN


def default_dtype(method: str) -> str:
    """The arithmetic a run of ``method`` gets when none is given: float32 for Adaptive
    (:data:`dgcrl_ref.pg.adaptive.DTYPE`), float64 for the Gaussian MLP methods."""
    return adaptive.DTYPE if method == adaptive.METHOD else "float64"


def is_pg_config(data: dict) -> bool:
    """Whether a config.json's contents are a policy-gradient run's."""
    return data.get("config_format") == FORMAT


def resolve_pg_config(env: str, method: str, seed: int = 6, tasks: int | None = None,
                      iterations: int | None = None, hidden: tuple[int, ...] | None = None,
                      reward: str | None = None, dtype: str | None = None) -> PGConfig:
    """The paper's protocol for ``method`` on ``env``, with the given settings, or RunError."""
    if env not in PRESETS:
        raise RunError(f"unknown environment {env!r}; choose one of {', '.join(PRESETS)}")
    if method not in LOOPS:
        raise RunError(f"unknown policy-gradient method {method!r}; choose one of {', '.join(PG_METHODS)}")
    config = PGConfig(env=env, method=method, seed=int(seed),
                      tasks=DEFAULT_TASKS if tasks is None else int(tasks),
                      iterations=ITERATIONS[env] if iterations is None else int(iterations),
                      task_seed=EVALUATION_TASK_SEED, batch_size=BATCH_SIZE,
                      hidden=tuple(default_hidden(method) if hidden is None else hidden),
                      reward="authors" if reward is None else reward,
                      dtype=default_dtype(method) if dtype is None else dtype)
    validate(config)
    return config


def validate(config: PGConfig) -> None:
    """Every check of a configuration that can be made before work; RunError for the first that
    fails (:func:`resolve_pg_config` runs it; so does a rerun of a stored config.json)."""
    if config.env not in PRESETS or config.method not in LOOPS:
        raise RunError(f"unknown environment or method: {config.env!r}, {config.method!r}")
    for name in ("tasks", "iterations", "batch_size"):
        value = getattr(config, name)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise RunError(f"{name} must be a positive integer, got {value!r}")
    if not isinstance(config.seed, int) or isinstance(config.seed, bool) or config.seed < 0:
        raise RunError(f"seed must be a non-negative integer, got {config.seed!r}")
    if not config.hidden or min(config.hidden) < 1:
        raise RunError(f"--hidden takes positive widths, got {config.hidden}")
    if config.method == adaptive.METHOD and len(config.hidden) != 2:
        raise RunError(f"adaptive takes --hidden EMBED LSTM (two widths), got {config.hidden}")
    if config.dtype not in ("float32", "float64"):
        raise RunError(f"dtype must be float32 or float64, got {config.dtype!r}")
    if config.dtype != "float64" and config.method != adaptive.METHOD:
        raise RunError(f"{config.method} runs in float64 only (its Gaussian MLP learners are checked "
                       f"in float64); got dtype {config.dtype}")
    if config.reward not in REWARD_TERMS:
        raise RunError(f"--reward must be one of {', '.join(REWARD_TERMS)}, got {config.reward!r}")
    if config.reward != "authors" and not config.env.startswith("navigation"):
        raise RunError(f"--reward {config.reward} is a navigation reward; {config.env} has one reward")
