"""Aggregate metrics and stratified bootstrap: rliable 1.2.0 golden values and properties."""
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dgcrl_ref import stats

#: Intervals computed by rliable 1.2.0 (arch 7.2.0, numpy 2.4.6); see the file's ``_note``.
GOLDEN = Path(__file__).resolve().parent / "fixtures" / "rliable_golden.json"
FOUR = {"iqm": stats.iqm, "mean": stats.mean, "median": stats.median, "optimality_gap": stats.optimality_gap}

score_matrices = st.tuples(st.integers(1, 6), st.integers(1, 5)).flatmap(
    lambda shape: arrays(np.float64, shape, elements=st.floats(-1e3, 1e3, allow_nan=False))
)


def golden_cases():
    return [pytest.param(case, id=case["name"]) for case in json.loads(GOLDEN.read_text())["cases"]]


def iqm_per_last_axis(x):
    return np.array([stats.iqm(x[..., j]) for j in range(x.shape[-1])])


def case_metrics(case):
    if case["metrics"] == ["iqm per last-axis index"]:
        return {"iqm per last-axis index": iqm_per_last_axis}
    assert case["metrics"] == ["iqm", "mean", "median", "optimality_gap(gamma=1)"]
    return FOUR


def flat(result, key):
    return np.concatenate([np.atleast_1d(getattr(interval, key)) for interval in result.values()])


@pytest.mark.parametrize("case", golden_cases())
def test_rliable_golden_case(case):
    scores = np.array(case["scores"])
    result = stats.rliable_interval_estimates(
        scores, case_metrics(case), seed=case["global_seed"], reps=case["reps"])
    np.testing.assert_allclose(flat(result, "point"), case["point"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(flat(result, "lower"), case["ci_lower"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(flat(result, "upper"), case["ci_upper"], rtol=0, atol=1e-12)


def test_parity_mode_leaves_the_global_rng_alone():
    before = np.random.get_state()[1].copy()
    stats.rliable_interval_estimates(np.arange(12.0).reshape(4, 3), FOUR, seed=1, reps=20)
    np.testing.assert_array_equal(np.random.get_state()[1], before)


def test_live_comparison_with_rliable():
    library = pytest.importorskip("rliable.library", reason="rliable not installed")
    metrics = pytest.importorskip("rliable.metrics")
    scores = np.random.default_rng(7).normal(size=(6, 4))

    def func(x):
        return np.array([metrics.aggregate_iqm(x), metrics.aggregate_median(x)])

    np.random.seed(11)  # rliable draws from the global RNG; this test exists to compare with it
    _, intervals = library.get_interval_estimates({"x": scores}, func, reps=300)
    ours = stats.rliable_interval_estimates(
        scores, {"iqm": stats.iqm, "median": stats.median}, seed=11, reps=300)
    np.testing.assert_allclose(intervals["x"][0], [ours["iqm"].lower, ours["median"].lower], atol=1e-12)
    np.testing.assert_allclose(intervals["x"][1], [ours["iqm"].upper, ours["median"].upper], atol=1e-12)


# ----------------------------------------------------------------- hand-computed aggregates


def test_iqm_drops_a_quarter_at_each_end():
    # 8 pooled scores: drop 2 lowest and 2 highest -> mean(3, 4, 5, 6) = 4.5.
    assert stats.iqm([[100.0, 3.0, 6.0, -50.0], [4.0, 5.0, 99.0, -7.0]]) == 4.5


def test_aggregate_of_a_small_matrix():
    scores = np.array([[0.0, 2.0, 0.5], [1.0, 4.0, 1.5]])  # task means 0.5, 3.0, 1.0
    out = stats.aggregate(scores)
    assert out["mean"] == pytest.approx(1.5)
    assert out["median"] == pytest.approx(1.0)
    assert out["optimality_gap"] == pytest.approx(1.0 - (0 + 1 + 0.5 + 1 + 1 + 1) / 6)
    assert out["iqm"] == pytest.approx(np.mean([0.5, 1.0, 1.5, 2.0]))


def test_iqm_per_column():
    np.testing.assert_allclose(stats.iqm(np.arange(12.0).reshape(4, 3), axis=0), [4.5, 5.5, 6.5])


# ----------------------------------------------------------------- properties


@given(score_matrices, st.randoms(use_true_random=False))
def test_iqm_is_permutation_invariant(scores, random):
    order = list(range(scores.size))
    random.shuffle(order)
    shuffled = scores.ravel()[order].reshape(scores.shape)
    assert stats.iqm(shuffled) == pytest.approx(stats.iqm(scores), rel=1e-12, abs=1e-9)


@given(score_matrices)
def test_iqm_lies_between_the_quartiles(scores):
    low, high = np.percentile(scores, [25, 75])
    assert low - 1e-9 <= stats.iqm(scores) <= high + 1e-9


@given(st.floats(-1e6, 1e6, allow_nan=False), st.integers(1, 5), st.integers(1, 5))
def test_iqm_of_constant_scores_is_the_constant(value, runs, tasks):
    assert stats.iqm(np.full((runs, tasks), value)) == pytest.approx(value, rel=1e-12)


@given(score_matrices, st.integers(0, 2**32 - 1))
def test_bootstrap_bounds_are_ordered_and_inside_the_data(scores, seed):
    fns = {"iqm": stats.iqm, "mean": stats.mean, "median": stats.median}
    result = stats.stratified_bootstrap_ci(scores, fns, reps=50, rng=np.random.default_rng(seed))
    tol = 1e-9 * (1 + np.abs(scores).max())
    for interval in result.values():
        assert scores.min() - tol <= interval.lower <= interval.upper <= scores.max() + tol


def test_same_generator_seed_gives_the_same_interval():
    scores = np.random.default_rng(0).normal(size=(5, 4))
    a = stats.stratified_bootstrap_ci(scores, FOUR, reps=200, rng=np.random.default_rng(42))
    b = stats.stratified_bootstrap_ci(scores, FOUR, reps=200, rng=np.random.default_rng(42))
    assert a == b


def test_resampling_stays_within_each_task():
    # Task 1 is all 0, task 2 all 10: any within-task resample keeps the mean at exactly 5.
    scores = np.array([[0.0, 10.0]] * 4)
    result = stats.stratified_bootstrap_ci(scores, {"mean": stats.mean}, reps=100, rng=np.random.default_rng(1))
    assert (result["mean"].lower, result["mean"].upper) == (5.0, 5.0)


# ----------------------------------------------------------------- validation


@pytest.mark.parametrize("scores, message", [
    (np.zeros(4), "2-D"),
    (np.zeros((0, 3)), "empty"),
    (np.array([[1.0, np.nan]]), "NaN"),
    (np.array([[1.0, np.inf]]), "NaN or inf"),
])
def test_bad_scores_are_refused(scores, message):
    with pytest.raises(ValueError, match=message):
        stats.iqm(scores)
    with pytest.raises(ValueError, match=message):
        stats.stratified_bootstrap_ci(scores, FOUR, reps=5, rng=np.random.default_rng(0))


@pytest.mark.parametrize("kwargs, message", [
    ({"reps": 0}, "reps"),
    ({"confidence": 1.0}, "confidence"),
    ({"metric_fns": {}}, "metric_fns"),
])
def test_bad_settings_are_refused(kwargs, message):
    args = {"scores": np.ones((3, 2)), "metric_fns": FOUR, "rng": np.random.default_rng(0), **kwargs}
    with pytest.raises(ValueError, match=message):
        stats.stratified_bootstrap_ci(**args)


def test_a_generator_is_required():
    with pytest.raises(TypeError, match="Generator"):
        stats.stratified_bootstrap_ci(np.ones((3, 2)), FOUR, rng=np.random.RandomState(0))


# ----------------------------------------------------------------- probability of improvement


def test_probability_of_improvement_counted_by_hand():
    # Task 1: X runs {1, 3}, Y runs {2, 0, 3}. Pairs won by X: (1, 0), (3, 2), (3, 0); tied:
    # (3, 3) -> (3 + 0.5) / 6. Task 2: X {5, 5}, Y {5, 6, 4}: each X run ties 5, loses to 6,
    # beats 4 -> (2 + 2 * 0.5) / 6. Mean over tasks: (3.5 + 3) / 12 = 13/24.
    x = np.array([[1.0, 5.0], [3.0, 5.0]])
    y = np.array([[2.0, 5.0], [0.0, 6.0], [3.0, 4.0]])
    assert stats.probability_of_improvement(x, y) == pytest.approx(13 / 24, abs=1e-15)
    assert stats.probability_of_improvement(y, x) == pytest.approx(11 / 24, abs=1e-15)


def test_probability_of_improvement_extremes():
    low = np.array([[0.0, 1.0], [0.5, 1.5]])
    assert stats.probability_of_improvement(low + 10.0, low) == 1.0
    assert stats.probability_of_improvement(low, low + 10.0) == 0.0
    assert stats.probability_of_improvement(low, low) == 0.5


@given(score_matrices, st.integers(1, 6), st.integers(0, 2**32 - 1))
def test_improvement_of_x_and_of_y_add_up_to_one(x, runs_y, seed):
    y = np.random.default_rng(seed).integers(-3, 3, size=(runs_y, x.shape[1])).astype(float)
    total = stats.probability_of_improvement(x, y) + stats.probability_of_improvement(y, x)
    assert total == pytest.approx(1.0, abs=1e-12)


def test_probability_of_improvement_interval_is_reproducible_and_in_range():
    rng = np.random.default_rng(4)
    x, y = rng.normal(size=(5, 3)), rng.normal(size=(4, 3)) + 0.5
    a = stats.probability_of_improvement_ci(x, y, reps=300, rng=np.random.default_rng(9))
    b = stats.probability_of_improvement_ci(x, y, reps=300, rng=np.random.default_rng(9))
    assert a == b
    assert a.point == stats.probability_of_improvement(x, y)
    assert 0.0 <= a.lower <= a.upper <= 1.0 and a.lower < a.upper


def test_probability_of_improvement_refuses_different_tasks():
    with pytest.raises(ValueError, match="same tasks"):
        stats.probability_of_improvement(np.ones((2, 3)), np.ones((2, 4)))
    with pytest.raises(TypeError, match="Generator"):
        stats.probability_of_improvement_ci(np.ones((2, 3)), np.ones((2, 3)), rng=None)


def test_probability_of_improvement_against_rliable():
    library = pytest.importorskip("rliable.library", reason="rliable not installed")
    metrics = pytest.importorskip("rliable.metrics")
    rng = np.random.default_rng(12)
    x = rng.normal(size=(5, 4))
    y = np.round(rng.normal(size=(3, 4)) + 0.2, 1)
    x[0, 1] = y[2, 1]  # a tie across the methods
    assert stats.probability_of_improvement(x, y) == pytest.approx(
        metrics.probability_of_improvement(x, y), rel=0, abs=1e-12)

    np.random.seed(5)  # rliable draws from the global RNG; this test exists to compare with it
    point, intervals = library.get_interval_estimates(
        {"x>y": [x, y]}, metrics.probability_of_improvement, reps=300)
    ours = stats.rliable_probability_of_improvement(x, y, seed=5, reps=300)
    assert ours.point == pytest.approx(point["x>y"], rel=0, abs=1e-12)
    np.testing.assert_allclose([ours.lower, ours.upper], np.ravel(intervals["x>y"]), rtol=0, atol=1e-12)


def test_pair_parity_mode_leaves_the_global_rng_alone():
    before = np.random.get_state()[1].copy()
    stats.rliable_probability_of_improvement(np.ones((3, 2)), np.zeros((2, 2)), seed=1, reps=10)
    np.testing.assert_array_equal(np.random.get_state()[1], before)
