"""Table cells: a point estimate with its stratified-bootstrap interval, or a reason for n/a.

An interval needs at least two seeds in every resampled matrix: from one seed every bootstrap
replicate equals the data, and ``[x, x]`` would claim a precision that was never measured, so the
cell keeps the point and says ``n/a: 1 seed`` for the interval. Each cell draws from a fresh
``numpy.random.default_rng(seed)``, so a cell does not depend on the other cells of the report.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dgcrl_ref import stats
from dgcrl_ref.report.scores import score_matrices
from dgcrl_ref.report.settings import CONFIDENCE, Settings
from dgcrl_ref.report.variants import Variant, label

METRICS = ("ap", "ft", "forgetting")
#: AP and FT: higher is better; forgetting: lower is better (paper, section 5).
HIGHER_IS_BETTER = {"ap": True, "ft": True, "forgetting": False}
NO_REFERENCE = "n/a (no reference run)"
IS_REFERENCE = "n/a (reference)"
#: Shown instead of an interval computed from a single seed.
SINGLE_SEED = "n/a: 1 seed"


@dataclass(frozen=True)
class Cell:
    """A point estimate (None: n/a), its interval bounds (None: no interval) and a note."""

    point: float | None
    bounds: tuple[float, float] | None = None
    note: str = ""


@dataclass(frozen=True)
class Row:
    """One table row: an (env, method, variant) group, its number of seeds, one cell per metric
    and what its unfinished runs miss (one entry per run, :func:`~dgcrl_ref.report.unfinished.missing_text`)."""

    env: str
    method: str
    seeds: int
    cells: dict[str, Cell] = field(default_factory=dict)
    variant: Variant = ()
    unfinished: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        return label(self.method, self.variant)


def _join(*notes: str) -> str:
    return " ".join(note for note in notes if note)


def _estimate(matrices: list[np.ndarray], point_fn, interval_fn, note: str) -> Cell:
    """The point, and the interval when every matrix has two or more runs (rows)."""
    if min(m.shape[0] for m in matrices) < 2:
        return Cell(float(point_fn(*matrices)), None, note)
    interval = interval_fn(*matrices)
    return Cell(float(interval.point), (float(interval.lower), float(interval.upper)), note)


def iqm_cell(sample: list[np.ndarray], settings: Settings, name: str, note: str = "",
             planned: int | None = None) -> Cell:
    """IQM of one group's score matrix with its 95% stratified-bootstrap interval; ``name`` and
    ``planned`` as :func:`~dgcrl_ref.report.scores.score_matrices`' ``label`` and ``planned``."""
    scores = score_matrices([sample], settings.unit, name, planned)
    if scores.matrices is None:
        return Cell(None, None, scores.note)

    def interval(matrix):
        rng = np.random.default_rng(settings.seed)
        return stats.stratified_bootstrap_ci(
            matrix, {"iqm": stats.iqm}, settings.reps, CONFIDENCE, rng=rng)["iqm"]

    return _estimate(scores.matrices, stats.iqm, interval, _join(note, scores.note))


def improvement_cell(x: list[np.ndarray], y: list[np.ndarray], settings: Settings, *,
                     higher_is_better: bool, name: str, note: str = "",
                     planned: int | None = None) -> Cell:
    """P(X > Y) (P(X < Y) when lower is better) with its 95% stratified-bootstrap interval."""
    scores = score_matrices([x, y], settings.unit, name, planned)
    if scores.matrices is None:
        return Cell(None, None, scores.note)
    sign = 1.0 if higher_is_better else -1.0  # P(X < Y) = P(-X > -Y)
    matrices = [sign * m for m in scores.matrices]

    def interval(mx, my):
        rng = np.random.default_rng(settings.seed)
        return stats.probability_of_improvement_ci(mx, my, settings.reps, CONFIDENCE, rng=rng)

    return _estimate(matrices, stats.probability_of_improvement, interval, _join(note, scores.note))
