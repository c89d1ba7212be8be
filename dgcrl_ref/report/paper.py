"""The paper's published values (Yang et al., DGCRL) for ``--paper``: ``dgcrl_ref/data/paper_results.json``.

The file holds ``metadata`` (the tables it transcribes, the statistic, seeds, decimals) and
``experiments``: experiment (``main``, ``replay``, ``sensitivity``, ``ablation-reset``) -> env
(our names) -> method or variant, spelt as the report labels its rows (``dgcrl``,
``dgcrl [demos=0.2]``, ``dgcrl [reset=actor]``) -> metric (``ap``, ``ft``, ``forgetting``) ->
``{"value", "low", "high"}`` (the bounds absent where the paper prints no interval).

A row's published counterpart is looked up by its env and label, first in the experiment a
layout reproduces, then in the order of :data:`EXPERIMENTS`; each metric comes from the first
experiment that has it (the paper prints the same DGCRL numbers in all its tables).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from dgcrl_ref.io import load_json
from dgcrl_ref.report.files import ReportError, read

EXPERIMENTS = ("main", "replay", "sensitivity", "ablation-reset")
PAPER_NAMES = {"pg-naive": "naive", "robust": "robust-policy"}
"""Our policy-gradient methods whose names differ from the file's: the paper's Naive and Robust
Policy (our ``naive`` is a TD3 agent; its row shows the paper's Naive with a caveat)."""
_METRICS = ("ap", "ft", "forgetting")


def paper_file() -> Path:
    """Where the package keeps the published values."""
    return Path(str(files("dgcrl_ref") / "data" / "paper_results.json"))


@dataclass(frozen=True)
class Value:
    """One published number with its interval (None where the paper prints none)."""

    value: float
    low: float | None
    high: float | None
    experiment: str


@dataclass(frozen=True)
class Published:
    """The published values and the metadata of paper_results.json."""

    #: (experiment, env, label) -> metric -> Value.
    values: dict[tuple[str, str, str], dict[str, Value]]
    seeds: int
    decimals: int
    tables: dict[str, str]

    def of(self, env: str, label: str, prefer: str | None = None) -> dict[str, Value]:
        """metric -> Value of the row ``label`` of ``env`` (empty: no counterpart)."""
        found: dict[str, Value] = {}
        label = PAPER_NAMES.get(label, label)
        for experiment in ([prefer] if prefer else []) + list(EXPERIMENTS):
            for metric, value in self.values.get((experiment, env, label), {}).items():
                found.setdefault(metric, value)
        return found


def _object(path: Path, where: str, value) -> dict:
    if not isinstance(value, dict):
        raise ReportError(f"{path}: {where} must be a JSON object, got {type(value).__name__}")
    return value


def _number(path: Path, where: str, entry: dict, key: str) -> float | None:
    value = entry.get(key)
    if value is None and key != "value":
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ReportError(f"{path}: {where}.{key} must be a finite number, got {value!r}")
    return float(value)


def _value(path: Path, where: str, entry, experiment: str) -> Value:
    if set(_object(path, where, entry)) - {"value", "low", "high"}:
        raise ReportError(f"{path}: {where} holds keys other than value, low, high: {sorted(entry)}")
    value, low, high = (_number(path, where, entry, key) for key in ("value", "low", "high"))
    if (low is None) != (high is None) or (low is not None and not low <= value <= high):
        raise ReportError(f"{path}: {where} must have both bounds, low <= value <= high, or none")
    return Value(value, low, high, experiment)


def load_published(path: Path | None = None) -> Published:
    """Read and check paper_results.json (default: the package's); ReportError naming the file."""
    path = paper_file() if path is None else Path(path)
    data = read(path, load_json)
    try:
        meta, experiments = data["metadata"], data["experiments"]
        seeds, decimals, tables = meta["seeds"], meta["decimals"], meta["tables"]
    except (KeyError, TypeError) as err:
        raise ReportError(f"{path}: expected metadata (seeds, decimals, tables) and experiments") from err
    if set(_object(path, "experiments", experiments)) - set(EXPERIMENTS):
        raise ReportError(f"{path}: experiments must be among {', '.join(EXPERIMENTS)}")
    values = {}
    for experiment, envs in experiments.items():
        for env, rows in _object(path, experiment, envs).items():
            for label, metrics in _object(path, f"{experiment}.{env}", rows).items():
                where = f"{experiment}.{env}.{label}"
                if not _object(path, where, metrics) or set(metrics) - set(_METRICS):
                    raise ReportError(f"{path}: {where} must map some of {', '.join(_METRICS)} to values")
                values[(experiment, env, label)] = {
                    metric: _value(path, f"{where}.{metric}", entry, experiment)
                    for metric, entry in metrics.items()}
    return Published(values, int(seeds), int(decimals), dict(tables))
