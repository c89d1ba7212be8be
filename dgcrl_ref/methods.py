"""Every method by name, TD3-based (:mod:`dgcrl_ref.runner`: dgcrl, naive, reference, itr, etr)
or policy-gradient (:mod:`dgcrl_ref.pg.runner`: pg-naive, robust, adaptive, maml, llirl): one
place that resolves a configuration, checks a run directory and runs it, for the command line
and the sweep."""
from __future__ import annotations

from pathlib import Path

from dgcrl_ref.config import METHODS, RunConfig, RunError, resolve_config
from dgcrl_ref.pg.config import PG_METHODS, PGConfig, resolve_pg_config
from dgcrl_ref.progress import Progress

ALL_METHODS = METHODS + PG_METHODS
PG_SETTINGS = ("tasks", "iterations", "hidden", "reward")
"""The settings a policy-gradient run takes (:func:`dgcrl_ref.pg.config.resolve_pg_config`)."""

Config = RunConfig | PGConfig


def resolve(env: str, method: str, seed: int, **settings) -> Config:
    """The configuration of one run: ``resolve_config`` for the TD3 methods; for the
    policy-gradient ones only :data:`PG_SETTINGS` (None ignored), anything else given refused
    (RunError)."""
    if method not in PG_METHODS:
        for name in ("iterations", "reward"):
            if settings.get(name) is not None:
                raise RunError(f"{name} is a setting of the policy-gradient methods, not of {method}")
        return resolve_config(env, method, seed, **{k: v for k, v in settings.items()
                                                    if k not in ("iterations", "reward")})
    other = sorted(k for k, v in settings.items() if v is not None and k not in PG_SETTINGS)
    if other:
        raise RunError(f"{method} is a policy-gradient method: it takes no {', '.join(other)}")
    hidden = settings.get("hidden")
    return resolve_pg_config(env, method, seed, tasks=settings.get("tasks"),
                             iterations=settings.get("iterations"),
                             hidden=None if hidden is None else tuple(hidden),
                             reward=settings.get("reward"))


def pg_settings(settings: dict) -> dict:
    """Of options given to every method of a sweep, those a policy-gradient run takes."""
    return {k: v for k, v in settings.items() if k in PG_SETTINGS}


def per_task(config: Config) -> int:
    """Episodes (TD3 methods) or iterations (policy-gradient methods) per task: the progress unit."""
    return config.iterations if isinstance(config, PGConfig) else config.episodes


def check_run_dir(config: Config, run_dir: Path, resume: bool) -> None:
    from dgcrl_ref import runner
    from dgcrl_ref.pg import runner as pg_runner

    (pg_runner if isinstance(config, PGConfig) else runner).check_run_dir(config, run_dir, resume)


def run(config: Config, run_dir: Path, resume: bool = False, progress: Progress | None = None,
        command: str = "", tensorboard: Path | None = None) -> dict:
    """Run (or continue) one run; returns its summary. ``tensorboard``: TD3 methods only."""
    from dgcrl_ref import runner
    from dgcrl_ref.pg import runner as pg_runner

    if isinstance(config, PGConfig):
        if tensorboard is not None:
            raise RunError(f"--tensorboard is for the TD3 methods, not {config.method}")
        return pg_runner.run(config, run_dir, resume=resume, progress=progress, command=command)
    return runner.run(config, run_dir, resume=resume, progress=progress, command=command,
                      tensorboard=tensorboard)
