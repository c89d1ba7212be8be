"""Aggregate scores over runs and tasks, with stratified bootstrap intervals (Agarwal et al. 2021).

Scores are arranged as in rliable: ``scores[n, m]`` is run n's score on task m, shape
(runs, tasks); interval estimates also accept (runs, tasks, ...) (e.g. evaluation points last).

Aggregate metrics (rliable 1.2.0, ``rliable/metrics.py``):

* IQM: mean of the sorted pooled scores after dropping floor(n/4) at each end
  (scipy.stats.trim_mean(x, 0.25, axis=None)).
* mean: mean over tasks of the per-task mean over runs.
* median: median over tasks of the per-task mean over runs (rliable's ``aggregate_median``;
  *not* the median of the pooled scores).
* optimality gap: gamma - mean(min(scores, gamma)), pooled.
* probability of improvement P(X > Y) of two score matrices with the same tasks (rliable's
  ``probability_of_improvement``): per task the Mann-Whitney U statistic of X against Y divided
  by R_x R_y, then the mean over tasks.

Stratified bootstrap (Agarwal et al. 2021, section 4): each replicate draws indices idx of the
scores' shape, uniformly from 0..runs-1 with replacement, and resamples
``scores[idx[n, m, ...], m, ...]``: runs are resampled independently within each task (and each
trailing index). Every metric is evaluated on the same replicates; the interval is the percentile
interval of the replicate values (np.percentile, linear interpolation, at 100 alpha and
100 (1 - alpha) with alpha = (1 - confidence) / 2, as arch's ``conf_int(method="percentile")``).

:func:`stratified_bootstrap_ci` draws with a NumPy ``Generator`` (``rng.integers``).
:func:`rliable_interval_estimates` reproduces rliable 1.2.0's
``get_interval_estimates(..., method="percentile")`` after the global legacy RNG was seeded
with ``seed``: rliable ignores its ``random_state`` and draws
``choice(runs, scores.shape, replace=True)`` from that global RNG once per replicate, in order; here a private
``np.random.RandomState(seed)`` gives the same stream without touching global state.

Pairs (the probability of improvement): each replicate resamples X and then Y, each stratified
as above and independently of the other (rliable's ``StratifiedIndependentBootstrap``, used by
``get_interval_estimates`` when a method's entry is a list of score matrices).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Union

import numpy as np

from dgcrl_ref.arrays import finite_array

MetricFn = Callable[[np.ndarray], Union[float, np.ndarray]]


@dataclass(frozen=True)
class Interval:
    """A point estimate and its bootstrap confidence interval (scalars or equal-shape arrays)."""

    point: Union[float, np.ndarray]
    lower: Union[float, np.ndarray]
    upper: Union[float, np.ndarray]


def iqm(scores, axis: int | None = None):
    """Interquartile mean: the 25% trimmed mean (Agarwal et al. 2021; rliable ``aggregate_iqm``).

    IQM = 1/(n - 2k) sum_{j=k}^{n-k-1} x_(j), with x_(j) the sorted scores and k = floor(n/4).
    ``axis=None`` pools every entry of the (runs, tasks) matrix (rliable); ``axis=0`` gives one
    IQM per column. The same partition as scipy.stats.trim_mean keeps results bit-identical.
    """
    arr = finite_array(scores, "scores", 2)
    values = arr.ravel() if axis is None else np.moveaxis(arr, axis, 0)
    n = values.shape[0]
    cut = n // 4
    kept = np.partition(values, (cut, n - cut - 1), axis=0)[cut : n - cut]
    return float(np.mean(kept)) if axis is None else np.mean(kept, axis=0)


def mean(scores) -> float:
    """Mean of the per-task means: 1/M sum_m (1/R sum_n x_{n,m})  (rliable ``aggregate_mean``)."""
    return float(np.mean(np.mean(finite_array(scores, "scores", 2), axis=0), axis=0))


def median(scores) -> float:
    """Median over tasks of the per-task means over runs (rliable ``aggregate_median``)."""
    return float(np.median(np.mean(finite_array(scores, "scores", 2), axis=0), axis=0))


def optimality_gap(scores, gamma: float = 1.0) -> float:
    """Optimality gap = gamma - mean(min(x, gamma)) over all entries (rliable, gamma = 1 default)."""
    return float(gamma - np.mean(np.minimum(finite_array(scores, "scores", 2), gamma)))


#: The four aggregate metrics of Agarwal et al. (2021), by name.
AGGREGATE_METRICS: dict[str, MetricFn] = {
    "iqm": iqm,
    "mean": mean,
    "median": median,
    "optimality_gap": optimality_gap,
}


def aggregate(scores) -> dict[str, float]:
    """IQM, mean, median and optimality gap (gamma = 1) of a (runs, tasks) score matrix."""
    return {name: fn(scores) for name, fn in AGGREGATE_METRICS.items()}


def _check_settings(metric_fns: Mapping[str, MetricFn], reps: int, confidence: float) -> None:
    if not isinstance(metric_fns, Mapping) or not metric_fns:
        raise ValueError("metric_fns must be a non-empty mapping name -> function(scores)")
    if isinstance(reps, bool) or not isinstance(reps, (int, np.integer)) or reps < 1:
        raise ValueError(f"reps must be a positive integer, got {reps!r}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie strictly between 0 and 1, got {confidence!r}")


def _percentile_interval(
    samples: tuple[np.ndarray, ...],
    metric_fns: Mapping[str, MetricFn],
    reps: int,
    confidence: float,
    draw_runs: Callable[[tuple[int, ...]], np.ndarray],
) -> dict[str, Interval]:
    """Stratified bootstrap of each array of ``samples``, independently and in order, with run
    indices ``draw_runs(shape)`` of that array's shape; ``fn(*resamples)``; percentile interval."""
    strata = [np.ogrid[tuple(slice(size) for size in arr.shape[1:])] for arr in samples]
    replicates = {name: [] for name in metric_fns}
    for _ in range(reps):
        resamples = [arr[(draw_runs(arr.shape), *grid)] for arr, grid in zip(samples, strata)]
        for name, fn in metric_fns.items():
            replicates[name].append(fn(*resamples))
    alpha = (1.0 - confidence) / 2.0
    percentiles = [100.0 * alpha, 100.0 * (1.0 - alpha)]
    result = {}
    for name, fn in metric_fns.items():
        lower, upper = np.percentile(np.asarray(replicates[name], dtype=np.float64), percentiles, axis=0)
        point = fn(*samples)
        result[name] = Interval(point, _like(point, lower), _like(point, upper))
    return result


def _like(point, bound: np.ndarray):
    """``bound`` as a float when the point estimate is a scalar, else as an array."""
    return float(bound) if np.ndim(point) == 0 else bound


def _generator_draws(rng: np.random.Generator) -> Callable[[tuple[int, ...]], np.ndarray]:
    """Run indices ``rng.integers(0, runs, size=shape)`` for an array of ``shape``."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return lambda shape: rng.integers(0, shape[0], size=shape)


def _rliable_draws(seed: int) -> Callable[[tuple[int, ...]], np.ndarray]:
    """rliable's stream: ``choice(runs, shape, replace=True)`` from a private RandomState(seed)."""
    state = np.random.RandomState(seed)
    return lambda shape: state.choice(shape[0], shape, replace=True)


def stratified_bootstrap_ci(
    scores,
    metric_fns: Mapping[str, MetricFn],
    reps: int = 2000,
    confidence: float = 0.95,
    *,
    rng: np.random.Generator,
) -> dict[str, Interval]:
    """Point estimates and percentile stratified-bootstrap intervals, one :class:`Interval` per metric.

    ``scores``: (runs, tasks, ...) finite array. Each of ``reps`` replicates draws
    ``idx = rng.integers(0, runs, size=scores.shape)`` and resamples
    ``scores[idx[n, m], m]`` (runs with replacement, independently within each task); all metrics
    share the replicates. Bounds: np.percentile (linear) at 100 alpha and 100 (1 - alpha),
    alpha = (1 - confidence) / 2. Defaults: 2000 reps, 95% (Agarwal et al. 2021 report 95% CIs).
    """
    arr = finite_array(scores, "scores", 2, at_least=True)
    _check_settings(metric_fns, reps, confidence)
    return _percentile_interval((arr,), metric_fns, reps, confidence, _generator_draws(rng))


def rliable_interval_estimates(
    scores,
    metric_fns: Mapping[str, MetricFn],
    *,
    seed: int,
    reps: int = 50000,
    confidence: float = 0.95,
) -> dict[str, Interval]:
    """rliable 1.2.0 parity: its ``get_interval_estimates(..., method="percentile")`` after seeding
    NumPy's global legacy RNG with ``seed``.

    Same algorithm as :func:`stratified_bootstrap_ci`, but the run indices of each replicate are
    ``RandomState(seed).choice(runs, scores.shape, replace=True)``, drawn in replicate order from
    one private RandomState: the stream rliable takes from the seeded global legacy RNG (it
    ignores its ``random_state``; arch draws nothing else). The metrics must be evaluated together
    (rliable with one ``func`` returning all of them) for the streams to line up. rliable's
    default is reps = 50000.
    """
    arr = finite_array(scores, "scores", 2, at_least=True)
    _check_settings(metric_fns, reps, confidence)
    return _percentile_interval((arr,), metric_fns, reps, confidence, _rliable_draws(seed))


# --------------------------------------------------------------------------- improvement


def _pair(scores_x, scores_y) -> tuple[np.ndarray, np.ndarray]:
    """Two (runs, tasks) matrices with the same tasks (their run counts may differ)."""
    x, y = finite_array(scores_x, "scores_x", 2), finite_array(scores_y, "scores_y", 2)
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"scores_x and scores_y must have the same tasks (columns), "
                         f"got shapes {x.shape} and {y.shape}")
    return x, y


def _improvement(x: np.ndarray, y: np.ndarray) -> float:
    """Mean over tasks of (#{x > y} + #{x = y} / 2) / (R_x R_y), all run pairs of each task."""
    above = np.sum(x[:, None, :] > y[None, :, :], axis=(0, 1))
    ties = np.sum(x[:, None, :] == y[None, :, :], axis=(0, 1))
    return float(np.mean((above + 0.5 * ties) / (x.shape[0] * y.shape[0])))


def probability_of_improvement(scores_x, scores_y) -> float:
    """P(X > Y) = 1/M sum_m 1/(R_x R_y) sum_{n,k} S(x_{n,m}, y_{k,m})  (Agarwal et al. 2021).

    S(a, b) = 1 if a > b, 1/2 if a = b, 0 otherwise: per task m, the Mann-Whitney U statistic of
    X's runs against Y's divided by R_x R_y, i.e. P(X_m > Y_m) + P(X_m = Y_m) / 2 for one run of
    each drawn at random; then the mean over the M tasks (rliable 1.2.0
    ``metrics.probability_of_improvement``). ``scores_x``: (R_x, M), ``scores_y``: (R_y, M).
    """
    return _improvement(*_pair(scores_x, scores_y))


def probability_of_improvement_ci(
    scores_x, scores_y, reps: int = 2000, confidence: float = 0.95, *, rng: np.random.Generator
) -> Interval:
    """:func:`probability_of_improvement` with a percentile stratified-bootstrap interval.

    Each replicate resamples X's runs within each task (``rng.integers``), then Y's, independently
    (rliable's ``StratifiedIndependentBootstrap``); bounds as :func:`stratified_bootstrap_ci`.
    """
    fns = {"p": _improvement}
    _check_settings(fns, reps, confidence)
    return _percentile_interval(_pair(scores_x, scores_y), fns, reps, confidence, _generator_draws(rng))["p"]


def rliable_probability_of_improvement(
    scores_x, scores_y, *, seed: int, reps: int = 50000, confidence: float = 0.95
) -> Interval:
    """rliable 1.2.0 parity for a pair: its ``get_interval_estimates({k: [X, Y]},
    probability_of_improvement, reps=reps)`` after seeding NumPy's global legacy RNG with
    ``seed``, reproduced from a private RandomState (the global RNG is untouched).

    Per replicate rliable draws ``choice(R_x, X.shape)`` and then ``choice(R_y, Y.shape)``.
    """
    fns = {"p": _improvement}
    _check_settings(fns, reps, confidence)
    return _percentile_interval(_pair(scores_x, scores_y), fns, reps, confidence, _rliable_draws(seed))["p"]
