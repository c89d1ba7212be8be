"""Build the initial demonstration repository of an environment (SPEC.md section 3, "Initial demonstrations").

For each of K default tasks (drawn with ``DEFAULT_TASK_SEED``, never the evaluation tasks), a
fresh TD3 agent trains for a short budget; after every training episode a noiseless
evaluation rollout is run, and each one that improves on the best return so far on that task
is stored. Sub-optimal demonstrations are expected. Same seed, same repository, bit for bit.

    python -m dgcrl_ref build-demos navigation-v3 [--episodes 10] [--seed 0] [--out DIR]

The set goes to ``demos/ENV`` (or ``--out``), never into the package: the shipped sets are
replaced only with ``--overwrite-shipped`` (for maintainers).
"""
from __future__ import annotations

import shlex
import time
from importlib.resources import files
from pathlib import Path

import gymnasium as gym
import numpy as np

import dgcrl_ref  # noqa: F401  (registers the environments)
from dgcrl_ref import commandline
from dgcrl_ref.blas_threads import fixed_blas_threads
from dgcrl_ref.curriculum import evaluate_on_tasks, reset_learner, training_episode
from dgcrl_ref.errors import UsageError
from dgcrl_ref.io import unwritable_reason
from dgcrl_ref.learner import DEFAULT_NOISE_SCALE, NOISE_SCALES, action_bound, check_device, make_learner, noise_unit, with_noise_unit
from dgcrl_ref.presets import DEFAULT_TASK_SEED, EVALUATION_TASK_SEED, PRESETS, get_preset
from dgcrl_ref.progress import Progress
from dgcrl_ref.provenance import blas, numpy_simd, versions
from dgcrl_ref.replay import ReplayBuffer
from dgcrl_ref.repository import Repository
from dgcrl_ref.rollout import run_episode, zero_policy
from dgcrl_ref.td3 import network_memory


SHIPPED_SETS = ("default", "paper-level")
"""The initial sets the package ships per environment (SPEC.md section 3, "Initial
demonstrations"): ``default`` (10 training episodes per default task) and ``paper-level`` (the
budget whose ITR AP came closest to the paper's ITR row; results/README.md)."""


def shipped_demos_dir(env: str, name: str = "default") -> Path:
    """Where the package keeps its initial set ``name`` (:data:`SHIPPED_SETS`) for ``env``."""
    if name not in SHIPPED_SETS:
        raise ValueError(f"unknown shipped set {name!r}; choose from {', '.join(SHIPPED_SETS)}")
    root = Path(str(files("dgcrl_ref") / "data" / "initial_demos"))
    return root / env if name == "default" else root / name / env


PROG = "python -m dgcrl_ref build-demos"
QUALITY_TASKS = 50
"""Evaluation tasks a set's quality is measured on: the protocol's N (the paper's section 5)."""
DEFAULT_EPISODES = 10
"""Training episodes per default task: the paper's "short budget" is not given (our choice)."""


@fixed_blas_threads
def build_initial_repository(env_name: str, episodes: int = DEFAULT_EPISODES, seed: int = 0,
                             tasks: int | None = None, backend: str = "numpy",
                             progress: Progress | None = None,
                             bound: float | None = None,
                             noise_scale: str = DEFAULT_NOISE_SCALE) -> Repository:
    """The initial repository: improving noiseless rollouts of short TD3 runs on default tasks.

    ``bound``: the demonstrator's action bound, its actor head ``bound * tanh``, at most the env's
    own bound (the default). ``noise_scale``: how the preset's noise values are read, as
    fractions of that bound or as action units (:data:`dgcrl_ref.learner.NOISE_SCALES`).
    """
    preset = get_preset(env_name)
    K = tasks or preset.initial_demo_tasks
    env = gym.make(preset.env_id)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    max_action = demonstrator_bound(env, bound)
    unit = noise_unit(noise_scale, max_action)
    sigma = unit * preset.exploration_noise
    learner_seq, batch_seq = np.random.SeedSequence(seed).spawn(2)
    learner = make_learner(backend, obs_dim, act_dim, max_action,
                           with_noise_unit(preset.td3, unit), np.random.default_rng(learner_seq))
    buffer = ReplayBuffer(obs_dim, act_dim, preset.buffer_size)
    batch_rng = np.random.default_rng(batch_seq)
    repository = Repository(act_dim, env.spec.max_episode_steps)
    repository.provenance = {"builder": "dgcrl_ref.initial_demos.build_initial_repository",
                             "env": env_name, "episodes": episodes, "tasks": K, "seed": seed,
                             "default_task_seed": DEFAULT_TASK_SEED, "backend": backend,
                             **({} if bound is None else {"action_bound": max_action}),
                             "noise_scale": noise_scale,
                             "versions": versions(), "blas": blas(), "numpy_simd": numpy_simd()}
    progress = progress or Progress(K * episodes, enabled=False)
    for k, task in enumerate(preset.sample_tasks(K, DEFAULT_TASK_SEED)):
        env.unwrapped.set_task(task)
        reset_learner(learner, buffer, "both")
        best = -np.inf
        for e in range(episodes):
            training_episode(env, learner, buffer, batch_rng, preset.batch_size, sigma)
            evaluation = run_episode(env, learner.act)
            if evaluation.ret > best:
                best = evaluation.ret
                repository.add(evaluation.actions, "initial", k, e, best)
            progress.episode(seed, k, K, e, episodes, 0, evaluation.ret)
    return repository


def set_noise_scale(provenance: dict) -> str:
    """The noise scale a set was built with: its provenance's ``noise_scale``, or ``bound`` for
    a set that names none (built before 2026-12-21)."""
    return provenance.get("noise_scale", "bound")


def demonstrator_bound(env: gym.Env, bound: float | None) -> float:
    """The demonstrator's max_action: ``bound``, or the env's own bound when None; ValueError
    for a bound the env's actions cannot reach (above its own) or not positive."""
    own = action_bound(env.action_space)
    if bound is None:
        return own
    if not 0 < bound <= own:
        raise ValueError(f"--action-bound must lie in (0, {own:g}], the env's own bound; got {bound:g}")
    return float(bound)


def estimated_memory(env_name: str, env: gym.Env, tasks: int, episodes: int) -> dict[str, int]:
    """Bytes a build of ``tasks`` x ``episodes`` holds at most, by part: the learner, the replay
    buffer (cleared at every default task: one task's transitions) and the repository if every
    evaluation improves on the last (tasks x episodes sequences of H actions in float64, and as
    much again padded into one array to replay them), so that a budget too large is refused first."""
    preset = get_preset(env_name)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    horizon = env.spec.max_episode_steps
    rows = min(preset.buffer_size, episodes * horizon)
    return {"networks": network_memory(obs_dim, act_dim, preset.td3, preset.batch_size),
            "replay buffer": rows * (2 * obs_dim + act_dim + 2) * 8,
            "repository": tasks * episodes * horizon * act_dim * 8 * 2}


def measure_quality(env_name: str, repository: Repository) -> dict:
    """The set's quality as the paper measures it: ITR's AP, the mean over the evaluation tasks
    (50, :data:`EVALUATION_TASK_SEED`) of the best demonstration's return, zero actions once a
    sequence ends (SPEC.md section 3, ITR) -- exactly what ``--method itr`` reports."""
    preset = get_preset(env_name)
    env = gym.make(preset.env_id)
    tasks = preset.sample_tasks(QUALITY_TASKS, EVALUATION_TASK_SEED)
    returns = evaluate_on_tasks(env, zero_policy(repository.act_dim), repository, tasks)
    return {"itr_ap": float(np.mean(returns)), "demonstrations": len(repository),
            "evaluation_tasks": QUALITY_TASKS, "task_seed": EVALUATION_TASK_SEED}


def _parser() -> commandline.ArgumentParser:
    p = commandline.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("env", choices=list(PRESETS))
    p.add_argument("--episodes", type=commandline.positive_int, default=DEFAULT_EPISODES,
                   help=f"training episodes per default task (default {DEFAULT_EPISODES})")
    p.add_argument("--tasks", type=commandline.positive_int, help="K default tasks (default: the paper's K)")
    p.add_argument("--seed", type=commandline.seed, default=0, help="learner seed (default 0)")
    p.add_argument("--backend", default="numpy", help="learner backend (default numpy)")
    p.add_argument("--action-bound", type=commandline.positive_float, metavar="B",
                   help="the demonstrator's action bound: its actor head is B tanh (default: the "
                   "env's own bound; 0.1 is our reading of the released MuJoCo sets, SPEC.md section 3)")
    p.add_argument("--noise-scale", choices=NOISE_SCALES, default=DEFAULT_NOISE_SCALE,
                   help="how the preset's noise values are read: absolute (action units, the "
                        f"released code's) or bound (fractions of the action bound; sets made "
                        f"before 2026-12-21); default {DEFAULT_NOISE_SCALE}, as runs; SPEC.md, deviations")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--out", type=Path, help="output directory, new or empty (default demos/ENV)")
    where.add_argument("--overwrite-shipped", nargs="?", const="default", choices=SHIPPED_SETS,
                       metavar="SET", help="maintainers only: replace a set shipped inside the "
                       "package (default: 'default', which every run that names no --demos "
                       "starts from; or 'paper-level')")
    p.add_argument("--quiet", action="store_true")
    return p


def _output_dir(args) -> Path:
    """Where the set goes: never the package's own data unless --overwrite-shipped says so."""
    if args.overwrite_shipped:
        return shipped_demos_dir(args.env, args.overwrite_shipped)
    out = args.out or Path("demos") / args.env
    reason = unwritable_reason(out)
    if reason:
        raise UsageError(f"{reason}: choose another --out")
    if out.exists() and any(out.iterdir()):
        raise UsageError(f"{out} already holds files; choose another --out (sets are never overwritten)")
    return out


def recorded_command(argv: list[str], cwd: Path | None = None) -> str:
    """The build command as a set's provenance records it: as typed, except that an ``--out``
    outside the current directory (``cwd``), absolute or climbing out of it, is recorded by
    the folder's name alone. Where a set was written changes nothing in it, and a machine's own
    paths must not travel with a set (nor with the grown repositories that inherit its
    provenance); an ``--out`` inside the current directory is recorded relative to it."""
    words = list(argv)
    for i, word in enumerate(words):
        name, inline, value = word.partition("=")
        if len(name) > len("--o") and "--out".startswith(name):  # argparse takes --ou for --out
            if inline:
                words[i] = f"{name}={_portable_out(value, cwd)}"
            elif i + 1 < len(words):
                words[i + 1] = _portable_out(words[i + 1], cwd)
    return f"{PROG} {shlex.join(words)}"


def _portable_out(out: str, cwd: Path | None) -> str:
    base = (cwd or Path.cwd()).resolve()
    path = (base / out).resolve()  # an absolute out stays itself
    try:
        return path.relative_to(base).as_posix()
    except ValueError:
        return path.name


def _main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    out = _output_dir(args)
    try:
        env = gym.make(get_preset(args.env).env_id)
        check_device(args.backend, "cpu")
        demonstrator_bound(env, args.action_bound)
    except (ImportError, ValueError) as err:
        raise UsageError(str(err)) from err
    K = args.tasks or get_preset(args.env).initial_demo_tasks
    reason = commandline.too_large(estimated_memory(args.env, env, K, args.episodes))
    if reason:
        raise UsageError(f"{K} tasks x {args.episodes} episodes: this build {reason}; "
                         "lower --tasks or --episodes")
    progress = Progress(K * args.episodes, enabled=not args.quiet)
    started = time.monotonic()
    repo = build_initial_repository(args.env, args.episodes, args.seed, args.tasks, args.backend,
                                    progress, args.action_bound, args.noise_scale)
    repo.provenance.update(command=recorded_command(argv),
                           build_time_s=round(time.monotonic() - started, 1))
    repo.quality = measure_quality(args.env, repo)
    repo.save(out)
    progress.message(f"{len(repo)} demonstrations from {K} default tasks in "
                     f"{repo.provenance['build_time_s']:.0f} s, ITR AP {repo.quality['itr_ap']:.3f} -> {out}")
    return 0


def main(argv: list[str]) -> int:
    """``python -m dgcrl_ref build-demos``; exit codes as every command (:mod:`dgcrl_ref.errors`)."""
    return commandline.run_command(PROG, lambda: _main(argv))
