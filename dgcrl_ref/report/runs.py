"""Run discovery and loading: every folder holding ``config.json`` and ``results.npz`` (a
finished run) or a checkpoint (an unfinished run, :mod:`~dgcrl_ref.report.unfinished`) is a run.

``config.json``: env and method (non-empty strings), seed (an integer) and the settings that
make a variant (:mod:`~dgcrl_ref.report.variants`); ``results.npz``: ``learning_curves`` (N, E),
``p_end_of_task`` (N,), ``p_final`` (N,), finite numbers. Every problem raises
:class:`ReportError` with a message naming the file.
"""
from __future__ import annotations

import dataclasses

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dgcrl_ref.checkpoint import LATEST
from dgcrl_ref.io import load_json, load_npz
from dgcrl_ref.report import unfinished
from dgcrl_ref.report.files import ReportError, arrays_of, finite, read
from dgcrl_ref.report.variants import (PLAIN_CURRICULUM, REFERENCE, Variant, label, shared_context, variant_of,
                                       variant_text)

__all__ = ["REFERENCE", "ReportError", "Run", "find_run_dirs", "groups", "load_run", "load_runs"]


@dataclass(frozen=True)
class Run:
    """One run: its identity, the finished tasks' arrays and p_i(T) (None: unfinished)."""

    path: Path
    env: str
    method: str
    seed: int
    #: (k, E): the learning curves of the k finished tasks (k = N when finished).
    curves: np.ndarray
    #: (k,): p_i(i Delta) of the finished tasks.
    p_end_of_task: np.ndarray
    #: (N,): p_i(T) after the last task; None for an unfinished run.
    p_final: np.ndarray | None
    #: N, the tasks the run was started for.
    tasks: int
    variant: Variant = ()
    #: Context settings shared by every run of the env that uses them (not part of the label).
    context: Variant = ()

    @property
    def finished(self) -> bool:
        return self.p_final is not None

    @property
    def tasks_done(self) -> int:
        return self.curves.shape[0]

    @property
    def group(self) -> tuple[str, str, Variant]:
        return self.env, self.method, self.variant

    @property
    def key(self) -> tuple[str, str, Variant, int]:
        return self.env, self.method, self.variant, self.seed

    @property
    def label(self) -> str:
        return label(self.method, self.variant)

    def setting(self, key: str) -> str | None:
        """The label text of ``key`` in the run's variant or its env's shared context (None:
        the default, or a setting the method does not use)."""
        return dict(self.variant + self.context).get(key)


def _check_root(root: Path) -> None:
    if not root.exists():
        raise ReportError(f"{root}: no such directory")
    if not root.is_dir():
        raise ReportError(f"{root}: is a file, not a directory (give a run directory or a folder "
                          "holding run directories)")


DAMAGED = ".damaged-"
"""A sweep sets a run with a damaged checkpoint aside as ``<run>.damaged-<n>`` (kept for a look,
never a result): discovery does not enter such folders."""


def _is_run(folder: Path, files: list[str]) -> bool:
    return "config.json" in files and (
        "results.npz" in files or (folder / "checkpoint" / LATEST).is_file())


def find_run_dirs(paths) -> list[Path]:
    """Every folder at or below ``paths`` holding config.json and results.npz or
    checkpoint/latest.json, sorted."""
    found = set()
    for raw in paths:
        root = Path(raw)
        _check_root(root)
        for folder, subfolders, files in os.walk(root):
            subfolders[:] = [name for name in subfolders if DAMAGED not in name]
            if _is_run(Path(folder), files):
                found.add(Path(folder).resolve())
    if not found:
        where = ", ".join(map(str, paths))
        raise ReportError(f"no run directories (config.json with results.npz or a checkpoint) "
                          f"under {where}")
    return sorted(found)


def _config(path: Path) -> dict:
    """config.json's env, method (non-empty strings) and seed (an integer)."""
    config = read(path, load_json)
    if not isinstance(config, dict):
        raise ReportError(f"{path}: expected a JSON object, got {type(config).__name__}")
    missing = [k for k in ("env", "method", "seed") if k not in config]
    if missing:
        raise ReportError(f"{path}: missing {', '.join(missing)}")
    for key in ("env", "method"):
        if not isinstance(config[key], str) or not config[key]:
            raise ReportError(f"{path}: {key} must be a non-empty string, got {config[key]!r}")
    if not isinstance(config["seed"], int) or isinstance(config["seed"], bool):
        raise ReportError(f"{path}: seed must be an integer, got {config['seed']!r}")
    return config


def _results(npz: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    names = ("learning_curves", "p_end_of_task", "p_final")
    curves, end, final = arrays_of(npz, read(npz, load_npz), names)
    curves = finite(npz, "learning_curves", curves, 2)
    end, final = finite(npz, "p_end_of_task", end, 1), finite(npz, "p_final", final, 1)
    if not curves.shape[0] == end.shape[0] == final.shape[0]:
        raise ReportError(f"{npz}: task counts differ: {curves.shape}, {end.shape}, {final.shape}")
    return curves, end, final


def load_run(path: Path, plain_curriculum: str = PLAIN_CURRICULUM) -> Run:
    """Read and check one run directory; any problem raises ReportError naming the file.
    Runs of ``plain_curriculum`` are plain (:func:`variants.variant_of`)."""
    path = Path(path)
    config = _config(path / "config.json")
    variant = variant_of(path / "config.json", config, plain_curriculum)
    if (path / "results.npz").is_file() or (path / "results.npz").is_symlink():
        curves, end, final = _results(path / "results.npz")
        tasks = curves.shape[0]
    else:
        (curves, end), final = unfinished.checkpoint_arrays(path, config), None
        tasks = unfinished.planned_tasks(path / "config.json", config)
    return Run(path, config["env"], config["method"], config["seed"], curves, end, final, tasks,
               variant)


def _without_shared_context(runs: list[Run]) -> list[Run]:
    by_env: dict[str, list] = {}
    for run in runs:
        by_env.setdefault(run.env, []).append((run.method, run.variant))
    shared = shared_context(by_env)
    return [dataclasses.replace(run, variant=tuple(kv for kv in run.variant if kv not in shared.get(run.env, ())),
                                context=shared.get(run.env, ())) for run in runs]


def _duplicate(run: Run, other: Path) -> ReportError:
    if run.method == REFERENCE:
        return ReportError(
            f"two reference runs of env={run.env} seed={run.seed}{'' if not run.variant else ' ' + run.label}: "
            f"{other}, {run.path} (forward transfer takes one reference per env, seed, noise scale, tasks "
            "and episodes; references have no other variants)")
    return ReportError(f"two runs of env={run.env} method={run.label} seed={run.seed}: "
                       f"{other}, {run.path}")


def of_seeds(runs: list[Run], seeds: tuple[int, ...], paths) -> list[Run]:
    """The runs of ``seeds`` (all runs when it is empty); ReportError when none is left."""
    if not seeds:
        return runs
    kept = [run for run in runs if run.seed in seeds]
    if not kept:
        found = ", ".join(map(str, sorted({run.seed for run in runs})))
        raise ReportError(f"--seeds {' '.join(map(str, seeds))}: no run under "
                          f"{', '.join(map(str, paths))} has these seeds (its seeds: {found})")
    return kept


def load_runs(paths, seeds: tuple[int, ...] = (), plain_curriculum: str = PLAIN_CURRICULUM) -> list[Run]:
    """Load every run under ``paths`` (only those of ``seeds``, when given); two runs of one
    (env, method, variant, seed) are an error.

    Context settings that every run of an env shares (:func:`variants.shared_context`) leave
    the runs' variants and go to their ``context``, so the env's plain runs are those of the
    comparison (e.g. all started from ``--demos paper-level``)."""
    runs = of_seeds([load_run(path, plain_curriculum) for path in find_run_dirs(paths)], seeds, paths)
    runs = _without_shared_context(runs)
    seen: dict[tuple, Path] = {}
    for run in runs:
        if run.key in seen:
            raise _duplicate(run, seen[run.key])
        seen[run.key] = run.path
    return runs


def context_texts(runs: list[Run]) -> dict[str, str]:
    """env -> the context settings its runs share, as label text (``demos=paper-level``), for
    the caption line under a table (:func:`dgcrl_ref.report.captions.context_lines`)."""
    return {run.env: variant_text(run.context) for run in runs if run.context}


def groups(runs: list[Run]) -> dict[tuple[str, str, Variant], list[Run]]:
    """(env, method, variant) -> its runs by seed; envs sorted, methods sorted with the
    reference last, each method's plain runs before its variants."""
    order = sorted({(r.env, r.method == REFERENCE, r.method, r.variant) for r in runs})
    return {
        (env, method, variant): sorted(
            (r for r in runs if r.group == (env, method, variant)), key=lambda r: r.seed)
        for env, _, method, variant in order
    }
