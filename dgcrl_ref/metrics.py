"""Continual-RL metrics of the DGCRL paper (Yang et al., section 5): AP, F, FT, Avg. Return.

Notation (paper): N tasks, each with a window of Delta = E episodes; p_i(t) is the return on
task i at time t. Arrays used here:

* ``curves``: shape (N, E), row i is task i's learning curve p_i over its own window (one
  evaluation per episode, step 4b of Algorithm 1).
* ``p_end_of_task``: shape (N,), p_i(i Delta), the evaluation right after task i's last episode.
* ``p_final``: shape (N,), p_i(T), the evaluation after the last task.

Integration rule (used by :func:`area_under_curve` and the forward transfer): the curve is
integrated with the trapezoid rule over the episode index, points at t = 0, 1, ..., E - 1, and
divided by the window length E - 1 (the span of the E points, in episodes). A constant curve c
therefore has area exactly c + C. For E = 1 the window is a single point and its area is defined
as that point's value plus C (the limit of the normalised integral).

All functions use NumPy only and reject empty, mismatched or non-finite input with ValueError
(:func:`dgcrl_ref.arrays.finite_array`). Outputs may be non-finite where the paper's ratio is:
FT_i is NaN when undefined (0/0) and -inf when its denominator alone is 0.
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.arrays import finite_array


def _same_shape(a: np.ndarray, b: np.ndarray, names: str) -> None:
    if a.shape != b.shape:
        raise ValueError(f"{names} must have the same shape, got {a.shape} and {b.shape}")


def average_performance(p_final) -> float:
    """Average Performance AP = P(T) = 1/N sum_i p_i(T)  (paper, section 5).

    ``p_final``: shape (N,), p_i(T) for every task after the whole sequence.
    """
    return float(np.mean(finite_array(p_final, "p_final", 1)))


#: Readings of p_i(i Delta) in the forgetting: the evaluation right after task i (the paper's
#: definition, section 5), or the last point of task i's learning curve (the authors' released
#: code, data_process.py).
FORGETTING_READINGS = ("evaluation", "last-episode")


def _evaluated_or_curve_point(evaluated, name: str, curves, column: int, readings: tuple[str, str],
                              reading: str) -> np.ndarray:
    """``evaluated`` (shape (N,)) under ``readings[0]``, the curves' ``column`` under ``readings[1]``."""
    values = finite_array(evaluated, name, 1)
    point = finite_array(curves, "curves", 2)[:, column]
    _same_shape(values, point, f"{name} and the curves' {'first' if column == 0 else 'last'} column")
    if reading not in readings:
        raise ValueError(f"reading must be one of {readings}, got {reading!r}")
    return values if reading == readings[0] else point


def end_of_task_performance(p_end_of_task, curves, reading: str = "evaluation") -> np.ndarray:
    """p_i(i Delta), shape (N,), under ``reading`` (:data:`FORGETTING_READINGS`).

    ``"evaluation"``: ``p_end_of_task[i]``, the agent (with its repository) evaluated right after
    task i. ``"last-episode"``: ``curves[i, -1]``, the last point of task i's learning curve.
    """
    return _evaluated_or_curve_point(p_end_of_task, "p_end_of_task", curves, -1, FORGETTING_READINGS, reading)


#: Readings of p_i(T) in AP and the forgetting: the evaluation after the last task (the paper's
#: definition, section 5), or the first point of task i's learning curve, the policy the method
#: brings to task i before training on it: the LLIRL code records learning curves only, and the
#: paper's Robust Policy, Adaptive and MAML rows follow this reading (SPEC.md, "Policy-gradient
#: learners of the paper's baselines").
FINAL_READINGS = ("evaluation", "first-episode")


def final_performance(p_final, curves, reading: str = "evaluation") -> np.ndarray:
    """p_i(T), shape (N,), under ``reading`` (:data:`FINAL_READINGS`).

    ``"evaluation"``: ``p_final[i]``, the agent held after the last task evaluated on task i.
    ``"first-episode"``: ``curves[i, 0]``, the first point of task i's learning curve.
    """
    return _evaluated_or_curve_point(p_final, "p_final", curves, 0, FINAL_READINGS, reading)


def forgetting_per_task(p_end_of_task, p_final) -> np.ndarray:
    """Per-task forgetting F_i = p_i(i Delta) - p_i(T), shape (N,); negative means improvement.

    ``p_end_of_task``: p_i(i Delta) under either reading (:func:`end_of_task_performance`).
    """
    end = finite_array(p_end_of_task, "p_end_of_task", 1)
    final = finite_array(p_final, "p_final", 1)
    _same_shape(end, final, "p_end_of_task and p_final")
    return end - final


def forgetting(p_end_of_task, p_final) -> float:
    """Forgetting F = 1/N sum_i [p_i(i Delta) - p_i(T)]  (paper, section 5); may be negative.

    Adding a constant to every return leaves F unchanged.
    """
    return float(np.mean(forgetting_per_task(p_end_of_task, p_final)))


def average_return_curve(curves) -> np.ndarray:
    """Avg. Return curve r_j = 1/N sum_i r_{i,j}, shape (E,): episode j's return averaged over tasks."""
    return np.mean(finite_array(curves, "curves", 2), axis=0)


def _normalised_trapezoid(curves: np.ndarray) -> np.ndarray:
    """(1/(E-1)) * trapezoid integral of each row over t = 0..E-1; a row's own value when E = 1."""
    episodes = curves.shape[1]
    if episodes == 1:
        return curves[:, 0].copy()
    integral = 0.5 * np.sum(curves[:, 1:] + curves[:, :-1], axis=1)
    return integral / (episodes - 1)


def area_under_curve(curves, C: float = 0.0) -> np.ndarray:
    """AUC_i = (1/Delta) integral over task i's window of (p_i(t) + C) dt, shape (N,).

    Trapezoid rule over the episode index t = 0..E-1, normalised by the window length E - 1, so a
    constant curve c has area c + C (E = 1: the single value plus C). ``C`` is any finite constant;
    this function does not require the areas to be non-negative.
    """
    arr = finite_array(curves, "curves", 2)
    if not np.isfinite(C):
        raise ValueError(f"C must be finite, got {C}")
    return _normalised_trapezoid(arr) + C


def auc_offset(*curve_sets) -> float:
    """The smallest C >= 0 making every area non-negative: C = max(0, -min raw area).

    ``curve_sets``: one or more (N, E) arrays (any N, E each); the minimum runs over every row
    of every set, with raw areas computed by :func:`area_under_curve` with C = 0.
    """
    if not curve_sets:
        raise ValueError("auc_offset needs at least one curve array")
    lowest = min(float(np.min(area_under_curve(c))) for c in curve_sets)
    return max(0.0, -lowest)


#: How max(A, AUC^b) is read (paper, section 5): the largest area of any curve passed in, or the
#: area of a constant curve at the largest single return of any of them (the authors' released
#: code, data_process.py). Which curves are passed in is the caller's choice (``compared=``).
CEILINGS = ("largest-area", "peak-return")


def _ceiling(curve_sets: list[np.ndarray], offset: float, ceiling: str) -> float:
    """max(A, AUC^b) over every curve of ``curve_sets`` under the chosen reading (:data:`CEILINGS`)."""
    if ceiling == "largest-area":
        return max(float(area_under_curve(c, offset).max()) for c in curve_sets)
    if ceiling == "peak-return":
        return max(float(c.max()) for c in curve_sets) + offset
    raise ValueError(f"ceiling must be one of {CEILINGS}, got {ceiling!r}")


def _ratio(numerator: np.ndarray, denominator: np.ndarray) -> np.ndarray:
    """numerator / denominator where the denominator is positive; NaN for 0/0, -inf for x/0, x < 0.

    The ceiling bounds every area, so a denominator <= 0 (0 up to rounding) comes with a
    numerator <= 0: the reference of that task is at the ceiling.
    """
    result = np.full_like(numerator, np.nan)
    positive = denominator > 0
    result[positive] = numerator[positive] / denominator[positive]
    result[~positive & (numerator < 0)] = -np.inf
    return result


def forward_transfer_per_task(
    curves, reference_curves, C: float | None = None, ceiling: str = "largest-area",
    compared=(),
) -> np.ndarray:
    """FT_i = (AUC_i - AUC_i^b) / (max(A, AUC^b) - AUC_i^b), shape (N,)  (paper, section 5).

    AUC_i and AUC_i^b are :func:`area_under_curve` of the candidate and reference (TD3 from
    scratch) curves of task i. max(A, AUC^b), with ``ceiling="largest-area"`` (default): the
    largest area among ALL candidate and reference curves passed in (every task); with
    ``ceiling="peak-return"`` (the authors' code): the area of a constant curve at the largest
    single return of any of those curves, i.e. max_{i,t} p(t) + C. C defaults to
    :func:`auc_offset` of both arrays (the smallest C >= 0 making all areas non-negative); an
    explicit C that leaves a negative area is refused. ``compared``: the curves of the other
    methods in the same comparison (same tasks and seed); the ceiling is then taken over them too,
    so every method's FT is measured against one common max(A, AUC^b).

    C cancels in both the numerator and the denominator, so FT_i does not depend on it; C only
    keeps the areas non-negative as the paper defines them.

    Zero denominator (task i's reference reaches the ceiling): FT_i is undefined (NaN) when the
    numerator is 0 as well (0/0: the candidate reaches the ceiling too), and -inf otherwise (the
    numerator is then negative, the ratio's limit is -inf). With "largest-area" this happens on
    the task whose reference has the largest area whenever no other area exceeds it.
    """
    cand = finite_array(curves, "curves", 2)
    ref = finite_array(reference_curves, "reference_curves", 2)
    _same_shape(cand, ref, "curves and reference_curves")
    offset = auc_offset(cand, ref) if C is None else float(C)
    areas, ref_areas = area_under_curve(cand, offset), area_under_curve(ref, offset)
    if min(areas.min(), ref_areas.min()) < 0:
        smallest = auc_offset(cand, ref)
        raise ValueError(f"C={offset} leaves a negative area; use C >= {smallest} (or C=None)")
    others = [finite_array(c, "compared curves", 2) for c in compared]
    best = _ceiling([cand, ref, *others], offset, ceiling)
    return _ratio(areas - ref_areas, best - ref_areas)


def mean_over_defined(values) -> float:
    """Mean of the entries that are not NaN (undefined FT_i); NaN when none is defined.

    -inf entries are defined and make the mean -inf.
    """
    arr = np.asarray(values, dtype=np.float64)
    defined = arr[~np.isnan(arr)]
    return float(np.mean(defined)) if defined.size else float("nan")


def forward_transfer(
    curves, reference_curves, C: float | None = None, ceiling: str = "largest-area", compared=()
) -> float:
    """Forward transfer FT = mean of FT_i over the tasks where it is defined (not 0/0).

    See :func:`forward_transfer_per_task`; NaN when no task's FT_i is defined.
    """
    per_task = forward_transfer_per_task(curves, reference_curves, C, ceiling, compared)
    return mean_over_defined(per_task)
