"""The configuration of one run: the paper's settings per environment and method (table A.1),
the options each method takes, and every check that can be made before any work starts."""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import dgcrl_ref.envs  # noqa: F401  (registers the environments)
from dgcrl_ref.commandline import too_large
from dgcrl_ref.curriculum import CurriculumConfig
from dgcrl_ref.envs import HORIZON
from dgcrl_ref.errors import UsageError
from dgcrl_ref.initial_demos import SHIPPED_SETS, shipped_demos_dir
from dgcrl_ref.learner import DEFAULT_NOISE_SCALE, TD3Config, action_bound, check_device, noise_unit
from dgcrl_ref.presets import EVALUATION_TASK_SEED, get_preset
from dgcrl_ref.repository import Repository
from dgcrl_ref.td3 import network_memory
from dgcrl_ref.trace import FIELDS

METHODS = ("dgcrl", "naive", "reference", "itr", "etr")
"""dgcrl (the paper), naive (one TD3 through all tasks), reference (TD3 from scratch per task),
itr / etr (execute the best demonstration of the initial / DGCRL-grown repository)."""
LEARNING_METHODS = ("dgcrl", "naive", "reference")
REPOSITORY_METHODS = ("dgcrl", "itr", "etr")

_LEARNER_KEYS = {"backend", "device", "dtype", "hidden", "layer_norm", "batch_size", "buffer_size",
                 "noise_schedule", "exploration_noise", "noise_scale"}
_GUIDE_KEYS = {"reset", "beta_schedule", "delta_h", "curriculum", "navigation_gate", "gated_noise"}
OPTIONS_BY_METHOD = {
    "dgcrl": _LEARNER_KEYS | _GUIDE_KEYS | {"demos", "demo_fraction"},
    "naive": _LEARNER_KEYS,
    "reference": _LEARNER_KEYS,
    "itr": {"demos", "demo_fraction"},
    "etr": {"demos"},
}
"""The method-specific settings each method uses; giving one it ignores is refused."""
_WHAT_IT_DOES = {
    "naive": "trains one TD3 agent through all tasks, with no demonstrations and no resets",
    "reference": "trains TD3 from scratch on every task, with no demonstrations",
    "itr": "executes the best initial demonstration, with no learner",
    "etr": "executes a DGCRL-grown repository in full, with no learner",
}
FLAGS = {"beta_schedule": "--beta", "noise_schedule": "--noise", "demo_fraction": "--demos (a fraction)",
         "navigation_gate": "--no-navigation-gate",
         "demos": "--demos", "batch_size": "batch_size", "buffer_size": "buffer_size",
         "delta_h": "delta_h", "exploration_noise": "exploration_noise", "layer_norm": "layer_norm"}
"""How the error messages name a setting (the CLI flag where there is one)."""

DEFAULTS = {"tasks": 50, "reset": "both", "beta_schedule": "paper", "noise_schedule": "constant",
            "demos": None, "demo_fraction": 1.0, "backend": "numpy", "device": "cpu",
            "curriculum": "released-code", "noise_scale": DEFAULT_NOISE_SCALE, "navigation_gate": True,
            "gated_noise": "carried"}
"""Every setting's default that does not depend on the environment (those come from
:mod:`dgcrl_ref.presets`, table A.1): N = 50 tasks (the paper's section 5), reset both (its
section 4), beta and noise as SPEC.md section 3 states, the NumPy backend on the CPU."""

class RunError(UsageError):
    """A bad configuration or run directory, found before any work starts (exit code 2)."""


def flag(key: str) -> str:
    return FLAGS.get(key, "--" + key.replace("_", "-"))


@dataclass(frozen=True)
class RunConfig:
    """The resolved configuration of one run, saved as config.json."""

    env: str
    """CLI environment name, a key of :data:`dgcrl_ref.presets.PRESETS`."""
    method: str
    """One of :data:`METHODS`."""
    seed: int
    """Seeds every random draw of the run (learner, minibatches, demonstration subsample)."""
    tasks: int
    """N, tasks in the sequence (50 in the paper)."""
    episodes: int
    """E, episodes per task (table A.1)."""
    task_seed: int
    """Seed of the task sequence (the same for every method and run seed)."""
    reset: str
    """Learner reset at each task: both / actor / critic / none (SPEC.md section 3)."""
    beta_schedule: str
    """Rollback factor beta_t: "paper" (1.3 / 0.7 to 1 at 75%), "fixed" (1.2) or "one" (1)."""
    noise_schedule: str
    """Exploration noise: "constant" (table A.1) or "schedule" (0.08 to 0.01)."""
    exploration_noise: float
    """sigma of the exploration noise (table A.1), read as ``noise_scale`` says."""
    delta_h: int
    """Delta_h, the rollback step of the guide horizon (table A.1)."""
    batch_size: int
    """TD3 minibatch size (released code: 128 navigation, 16 MuJoCo)."""
    buffer_size: int
    """Replay capacity in transitions (released code: 1e6 navigation, 4e5 MuJoCo)."""
    demos: str | None
    """Initial repository: a directory (etr: the DGCRL run's), or the name of a set shipped for
    ``env`` (``"paper-level"``); None: the default shipped set."""
    demo_fraction: float
    """Fraction of the initial repository kept (sensitivity study: 0.2, 0.6, 1.0)."""
    backend: str
    """Learner backend, an entry point of the ``dgcrl_ref.backends`` group (numpy, torch)."""
    device: str
    """Device of the backend (cpu; cuda for torch)."""
    td3: TD3Config
    """The learner's hyperparameters (table A.1)."""
    curriculum: str = "released-code"
    """The reading of Algorithm 1: "released-code", "per-episode" or "paper" (SPEC.md section 3).
    Last, with a default, so that configurations saved before it existed still load (as
    ``per-episode``: :func:`stored_curriculum`)."""
    noise_scale: str = DEFAULT_NOISE_SCALE
    """How the noise values (``exploration_noise``, the schedule, ``td3.policy_noise`` and
    ``td3.noise_clip``) are read: "absolute", action units as the released code adds them (the
    default since 2026-12-21: table A.1 gives no unit, so the code's reading is the paper's), or
    "bound", fractions of the action bound (:data:`dgcrl_ref.learner.NOISE_SCALES`; SPEC.md,
    deviations). Configurations saved before it existed ran "bound" (:data:`LEGACY_NOISE_SCALE`)."""
    navigation_gate: bool = True
    """The released code's navigation gate (DG_train.py, navigation block: a task whose r_thr is not
    above -25 trains plain TD3, unguided; :data:`dgcrl_ref.released_loop.NAVIGATION_GATE`). False
    (``--no-navigation-gate``) guides every task: a diagnostic of what the gate costs, for the
    released code's loop on navigation only. Configurations saved before it existed ran the gate."""
    gated_noise: str = "carried"
    """How a gated navigation task after a guided one explores: "carried", with the noise the
    released code's agent carries out of the guided task (0.01, its schedule's last value), or
    "initial" (``--gated-noise initial``), with table A.1's 0.05 as the reference does: a
    diagnostic of what the carried noise costs (:data:`dgcrl_ref.curriculum.GATED_NOISES`), for the
    released code's loop on navigation with its gate. Configurations saved before it existed ran
    "carried"."""

    def to_json(self, run_dir: Path | None = None) -> dict:
        """The fields as JSON; with ``run_dir``, a ``demos`` directory is written relative to
        it when both lie in one tree (:func:`portable_path`), so that a run directory moved or
        committed together with the run it replays still names it."""
        data = dataclasses.asdict(self)
        if run_dir is not None and _is_directory_setting(data["demos"]):
            data["demos"] = portable_path(data["demos"], run_dir)
        return {**data, "config_format": CONFIG_FORMAT}

    @classmethod
    def from_json(cls, data: dict, run_dir: Path | None = None) -> "RunConfig":
        """The configuration ``config.json`` holds; a relative ``demos`` is resolved against
        ``run_dir``. Keys that record rather than configure (:data:`RECORD_KEYS`) are ignored."""
        data = {**{key: value for key, value in data.items() if key not in RECORD_KEYS},
                "curriculum": stored_curriculum(data), "noise_scale": stored_noise_scale(data)}
        data["td3"] = TD3Config(**{**data["td3"], "hidden": tuple(data["td3"]["hidden"])})
        demos = data.get("demos")
        if run_dir is not None and _is_directory_setting(demos) and not Path(demos).is_absolute():
            data["demos"] = str((Path(run_dir) / demos).resolve())
        return cls(**data)


RECORD_KEYS = ("demos_sha256", "config_format")
"""config.json keys beside the fields: ``demos_sha256``, the starting repository's
:meth:`~dgcrl_ref.repository.Repository.content_sha256` (checked on resume and rerun), and
``config_format`` (:data:`CONFIG_FORMAT`)."""


def _is_directory_setting(demos: str | None) -> bool:
    return demos is not None and demos not in SHIPPED_SETS


def portable_path(path: str | Path, run_dir: str | Path) -> str:
    """``path`` relative to ``run_dir`` when the two share a directory below the filesystem's
    root (one tree: a sweep, a results folder), else ``path`` absolute."""
    target, base = Path(path).resolve(), Path(run_dir).resolve()
    if len(Path(os.path.commonpath([target, base])).parts) > 1:
        return os.path.relpath(target, base)
    return str(target)


def resolve_config(env: str, method: str = "dgcrl", seed: int = 6, **overrides) -> RunConfig:
    """The paper's settings for ``env`` and ``method`` (table A.1), with ``overrides`` applied.

    ``overrides`` may name any RunConfig field, and ``hidden``/``dtype``/``layer_norm`` for the
    learner; None values are ignored. Raises RunError for anything that cannot run.
    """
    try:
        preset = get_preset(env)
    except ValueError as err:
        raise RunError(str(err)) from err
    if method not in METHODS:
        raise RunError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
    overrides = {k: v for k, v in overrides.items() if v is not None}
    _refuse_ignored(method, overrides)
    td3_fields = {k: overrides.pop(k) for k in ("hidden", "dtype", "layer_norm") if k in overrides}
    if "hidden" in td3_fields:  # any sequence (a JSON list too) names the same networks
        td3_fields["hidden"] = tuple(td3_fields["hidden"])
    values = dict(
        env=env, method=method, seed=seed, task_seed=EVALUATION_TASK_SEED, episodes=preset.episodes,
        exploration_noise=preset.exploration_noise, delta_h=preset.delta_h,
        batch_size=preset.batch_size, buffer_size=preset.buffer_size,
        **{**DEFAULTS, "reset": {"naive": "none"}.get(method, DEFAULTS["reset"])},
    )
    values.update(schedule_defaults(env, method, overrides.get("curriculum", DEFAULTS["curriculum"])))
    unknown = overrides.keys() - values.keys()
    if unknown:
        raise RunError(f"unknown settings {sorted(unknown)}")
    values.update(overrides)
    try:
        values["td3"] = dataclasses.replace(preset.td3, **td3_fields)
    except (TypeError, ValueError) as err:
        raise RunError(str(err)) from err
    config = RunConfig(**values)
    validate(config)
    return config


def options_for(method: str, **options) -> dict:
    """``options`` less the method-specific settings that ``method`` ignores: for code that
    gives one set of options to every method (resolve_config refuses ignored ones)."""
    method_specific = set().union(*OPTIONS_BY_METHOD.values())
    return {k: v for k, v in options.items()
            if k not in method_specific or k in OPTIONS_BY_METHOD[method]}


def _refuse_ignored(method: str, overrides: dict) -> None:
    method_specific = set().union(*OPTIONS_BY_METHOD.values())
    ignored = [k for k in overrides if k in method_specific and k not in OPTIONS_BY_METHOD[method]]
    if ignored:
        raise RunError(f"{', '.join(sorted({flag(k) for k in ignored}))} does not apply to "
                       f"--method {method}, which {_WHAT_IT_DOES[method]}")


def validate(config: RunConfig) -> None:
    """Every check of a configuration that can be made before work; RunError for the first
    that fails (resolve_config runs it; so does a rerun of a stored config.json)."""
    if not isinstance(config.seed, int) or isinstance(config.seed, bool) or config.seed < 0:
        raise RunError(f"a seed is a non-negative integer, got {config.seed!r}")
    for name in ("tasks", "episodes", "batch_size", "buffer_size"):
        if getattr(config, name) <= 0:
            raise RunError(f"{flag(name)} must be positive, got {getattr(config, name)}")
    if config.delta_h < 0 or not config.exploration_noise >= 0:
        raise RunError("delta_h and exploration_noise must be non-negative")
    if not 0 < config.demo_fraction <= 1:
        raise RunError(f"demonstration fraction must be in (0, 1], got {config.demo_fraction}")
    if config.method == "etr" and config.demos is None:
        raise RunError("etr executes a DGCRL-grown repository: pass --demos DGCRL_RUN_DIR")
    if config.demos is not None and config.demos not in SHIPPED_SETS and not Path(config.demos).exists():
        raise RunError(f"demonstration repository {config.demos} does not exist")
    if config.method in LEARNING_METHODS:
        try:
            check_device(config.backend, config.device)
        except ValueError as err:
            raise RunError(str(err)) from err
    try:
        curriculum_config(config)
    except ValueError as err:
        raise RunError(str(err)) from err
    gate_applies = config.curriculum == "released-code" and get_preset(config.env).family == "navigation"
    if not config.navigation_gate and not gate_applies:
        raise RunError("--no-navigation-gate applies to the released code's loop (--curriculum "
                       "released-code) on navigation, the only loop with a gate")
    if config.gated_noise != DEFAULTS["gated_noise"] and not (gate_applies and config.navigation_gate):
        raise RunError("--gated-noise applies to the released code's loop (--curriculum released-code) "
                       "on navigation with its gate, the only loop with gated tasks")
    env = make_env(config.env)
    _check_memory(config, env)
    if config.method in REPOSITORY_METHODS:
        load_initial_repository(config, env)


def curriculum_config(config: RunConfig) -> CurriculumConfig:
    """The curriculum's share of a run's configuration (validated by CurriculumConfig); ValueError
    for an env whose action box TD3 cannot drive or an unknown noise scale."""
    return CurriculumConfig(
        noise_unit=run_noise_unit(config),
        episodes=config.episodes, delta_h=config.delta_h, batch_size=config.batch_size,
        exploration_noise=config.exploration_noise, noise_schedule=config.noise_schedule,
        beta_schedule=config.beta_schedule, reset=config.reset,
        use_demonstrations=config.method == "dgcrl", curriculum=config.curriculum,
        branch=get_preset(config.env).family, navigation_gate=config.navigation_gate,
        gated_noise=config.gated_noise)


def schedule_defaults(env: str, method: str, curriculum: str) -> dict[str, str]:
    """The beta and noise schedules a run gets unless it names them: the released code's own
    under ``--curriculum released-code`` on navigation (beta 1.2 and the noise 0.08 - 0.07 k / E,
    DGTD3.py ``js_train_navi`` lines 473, 507, 542), else the paper's beta and table A.1's
    constant noise (the released MuJoCo code's ``js_train`` uses these too)."""
    if method == "dgcrl" and curriculum == "released-code" and get_preset(env).family == "navigation":
        return {"beta_schedule": "fixed", "noise_schedule": "schedule"}
    return {"beta_schedule": DEFAULTS["beta_schedule"], "noise_schedule": DEFAULTS["noise_schedule"]}


LEGACY_CURRICULUM = "per-episode"
"""What a config.json without ``config_format`` (made before 2026-12-19) ran when it records
``released-code``, or no curriculum at all: the reading now called ``per-episode``."""
CONFIG_FORMAT = 2
"""``config_format`` of config.json: 2 since the released code's loop took the name
``released-code`` (none before)."""


LEGACY_NOISE_SCALE = "bound"
"""What a config.json without ``noise_scale`` (made before 2026-12-21) ran."""


def stored_noise_scale(data: dict) -> str:
    """The noise scale a config.json's run used (:data:`LEGACY_NOISE_SCALE` when it names none)."""
    return data.get("noise_scale") or LEGACY_NOISE_SCALE


def run_noise_unit(config: RunConfig) -> float:
    """:func:`dgcrl_ref.learner.noise_unit` of the run's scale and env; ValueError as it raises."""
    return noise_unit(config.noise_scale, action_bound(make_env(config.env).action_space))


def stored_curriculum(data: dict) -> str:
    """The reading a config.json's run made, under today's names (:data:`LEGACY_CURRICULUM`)."""
    curriculum = data.get("curriculum")
    if data.get("config_format") is None and curriculum in (None, "released-code"):
        return LEGACY_CURRICULUM
    return DEFAULTS["curriculum"] if curriculum is None else curriculum


def make_env(env: str) -> gym.Env:
    """The Gymnasium environment of a CLI name; a missing simulator is a RunError with the hint."""
    try:
        return gym.make(get_preset(env).env_id)
    except ImportError as err:
        raise RunError(str(err)) from err


# --------------------------------------------------------------------------- the initial repository


def repository_dir(path: str | Path) -> Path:
    """Accept a repository directory or a run directory that contains ``repository/``."""
    path = Path(path)
    return path / "repository" if (path / "repository").is_dir() else path


def load_initial_repository(config: RunConfig, env: gym.Env) -> Repository:
    """The run's starting repository (the shipped set, or ``config.demos``), checked against
    the environment; RunError naming the file for anything that does not fit."""
    if config.demos is None or config.demos in SHIPPED_SETS:
        path = shipped_demos_dir(config.env, config.demos or "default")
    else:
        path = repository_dir(config.demos)
    try:
        repo = Repository.load(path)
    except FileNotFoundError as err:
        hint = "" if config.demos else f"; build one with: python -m dgcrl_ref build-demos {config.env}"
        raise RunError(f"no demonstration repository at {path}: {err}{hint}") from err
    except ValueError as err:
        raise RunError(f"damaged demonstration repository: {err}") from err
    _check_fits(repo, path, env, config.env)
    return repo


ACTION_BOUND_TOLERANCE = 1e-6
"""Relative slack on the action bound: float32 policies round max_action * tanh past it."""


def _check_fits(repo: Repository, path: Path, env: gym.Env, name: str) -> None:
    horizon, space = env.spec.max_episode_steps, env.action_space
    if repo.act_dim != space.shape[0] or repo.horizon != horizon:
        raise RunError(f"{path}: demonstrations of {repo.act_dim} actions per step and horizon "
                       f"{repo.horizon}; {name} needs {space.shape[0]} and {horizon}")
    if not len(repo):
        raise RunError(f"{path}: the repository holds no demonstrations")
    actions, _ = repo.padded_actions()
    slack = ACTION_BOUND_TOLERANCE * np.abs(space.high).max()
    if (actions < space.low - slack).any() or (actions > space.high + slack).any():
        raise RunError(f"{path}: demonstrations leave {name}'s action box [{space.low.min()}, "
                       f"{space.high.max()}]: they were recorded for another environment")


# --------------------------------------------------------------------------- memory


RECORD_FIELDS = len(FIELDS) + 1
"""Upper bound on the per-episode arrays a run keeps, (tasks, episodes) each (SPEC.md section 3)."""


def estimated_memory(config: RunConfig, obs_dim: int, act_dim: int) -> dict[str, int]:
    """Bytes a run will hold at most, by part: learner, replay buffer, per-episode records and
    the repository if every episode added a demonstration (the worst case)."""
    parts = {"per-episode records": config.tasks * config.episodes * RECORD_FIELDS * 8}
    if config.method in LEARNING_METHODS:
        parts["networks"] = network_memory(obs_dim, act_dim, config.td3, config.batch_size)
        # rows are written only as transitions arrive (np.zeros maps untouched pages lazily)
        rows = min(config.buffer_size, config.tasks * config.episodes * HORIZON)
        parts["replay buffer"] = rows * (2 * obs_dim + act_dim + 2) * 8
    if config.method == "dgcrl":
        parts["grown repository"] = config.tasks * config.episodes * HORIZON * act_dim * 8 * 2
    return parts


def _check_memory(config: RunConfig, env) -> None:
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    reason = too_large(estimated_memory(config, obs_dim, act_dim))
    if reason:
        raise RunError(f"this run {reason}; lower --tasks, --episodes or --hidden")
