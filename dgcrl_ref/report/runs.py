"""Run discovery and loading: every folder holding ``config.json`` and ``results.npz`` is a run.

``config.json``: env and method (non-empty strings) and seed (an integer); ``results.npz``:
``learning_curves`` (N, E), ``p_end_of_task`` (N,), ``p_final`` (N,), finite numbers. Every
problem raises :class:`ReportError` with a message naming the file.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dgcrl_ref.arrays import finite_array
from dgcrl_ref.errors import UsageError
from dgcrl_ref.io import load_json, load_npz

REFERENCE = "reference"


class ReportError(UsageError):
    """Bad input for the report: no runs, unreadable or inconsistent files (exit code 2)."""


@dataclass(frozen=True)
class Run:
    """One finished run: its identity and the arrays of ``results.npz``."""

    path: Path
    env: str
    method: str
    seed: int
    curves: np.ndarray
    p_end_of_task: np.ndarray
    p_final: np.ndarray


def _check_root(root: Path) -> None:
    if not root.exists():
        raise ReportError(f"{root}: no such directory")
    if not root.is_dir():
        raise ReportError(f"{root}: is a file, not a directory (give a run directory or a folder "
                          "holding run directories)")


def find_run_dirs(paths) -> list[Path]:
    """Every folder at or below ``paths`` holding both config.json and results.npz, sorted."""
    found = set()
    for raw in paths:
        root = Path(raw)
        _check_root(root)
        for folder, _, files in os.walk(root):
            if "config.json" in files and "results.npz" in files:
                found.add(Path(folder).resolve())
    if not found:
        where = ", ".join(map(str, paths))
        raise ReportError(f"no run directories (config.json + results.npz) under {where}")
    return sorted(found)


def _finite(path: Path, name: str, value: np.ndarray, ndim: int) -> np.ndarray:
    try:
        return finite_array(value, name, ndim)
    except ValueError as err:
        raise ReportError(f"{path}: {err}") from err


def _read(path: Path, load):
    """``load(path)``; an unreadable or malformed file raises ReportError naming it and saying
    why (dgcrl_ref.io's messages name the file and never pass on NumPy's pickle hints)."""
    try:
        return load(path)
    except OSError as err:
        raise ReportError(f"{path}: cannot be read ({err.strerror or err})") from err
    except ValueError as err:
        raise ReportError(str(err)) from err


def _config(path: Path) -> dict:
    """config.json's env, method (non-empty strings) and seed (an integer)."""
    config = _read(path, load_json)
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


def _results(path: Path) -> dict[str, np.ndarray]:
    arrays = _read(path, load_npz)
    missing = [k for k in ("learning_curves", "p_end_of_task", "p_final") if k not in arrays]
    if missing:
        raise ReportError(f"{path}: missing {', '.join(missing)}")
    return arrays


def load_run(path: Path) -> Run:
    """Read and check one run directory; any problem raises ReportError naming the file."""
    config = _config(path / "config.json")
    npz = path / "results.npz"
    arrays = _results(npz)
    curves = _finite(npz, "learning_curves", arrays["learning_curves"], 2)
    end = _finite(npz, "p_end_of_task", arrays["p_end_of_task"], 1)
    final = _finite(npz, "p_final", arrays["p_final"], 1)
    if not curves.shape[0] == end.shape[0] == final.shape[0]:
        raise ReportError(f"{npz}: task counts differ: {curves.shape}, {end.shape}, {final.shape}")
    return Run(path, config["env"], config["method"], config["seed"], curves, end, final)


def load_runs(paths) -> list[Run]:
    """Load every run under ``paths``; two runs of one (env, method, seed) are an error."""
    runs = [load_run(path) for path in find_run_dirs(paths)]
    seen: dict[tuple, Path] = {}
    for run in runs:
        key = (run.env, run.method, run.seed)
        if key in seen:
            raise ReportError(
                f"two runs of env={run.env} method={run.method} seed={run.seed}: "
                f"{seen[key]}, {run.path}"
            )
        seen[key] = run.path
    return runs


def groups(runs: list[Run]) -> dict[tuple[str, str], list[Run]]:
    """(env, method) -> its runs by seed; envs sorted, methods sorted with the reference last."""
    order = sorted({(r.env, r.method == REFERENCE, r.method) for r in runs})
    return {
        (env, method): sorted(
            (r for r in runs if (r.env, r.method) == (env, method)), key=lambda r: r.seed
        )
        for env, _, method in order
    }
