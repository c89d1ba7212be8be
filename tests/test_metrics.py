"""Metrics of the paper's section 5: hand-computed cases, validation and properties."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dgcrl_ref import metrics

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


def curve_arrays(min_tasks=1, max_tasks=5, min_episodes=1, max_episodes=8):
    shapes = st.tuples(st.integers(min_tasks, max_tasks), st.integers(min_episodes, max_episodes))
    return shapes.flatmap(lambda shape: arrays(np.float64, shape, elements=finite))


# ----------------------------------------------------------------- AP and forgetting


def test_average_performance_is_the_mean_of_final_returns():
    assert metrics.average_performance([-10.0, -20.0, 0.0, 6.0]) == pytest.approx(-6.0)


def test_end_of_task_readings():
    curves = np.array([[0.0, 1.0, 4.0], [2.0, 3.0, -1.0]])
    evaluated = np.array([5.0, 6.0])
    np.testing.assert_array_equal(metrics.end_of_task_performance(evaluated, curves), evaluated)
    np.testing.assert_array_equal(
        metrics.end_of_task_performance(evaluated, curves, "last-episode"), [4.0, -1.0])
    with pytest.raises(ValueError, match="reading"):
        metrics.end_of_task_performance(evaluated, curves, "first-episode")
    with pytest.raises(ValueError, match="same shape"):
        metrics.end_of_task_performance(evaluated[:1], curves, "last-episode")


def test_final_performance_readings():
    curves = np.array([[1.0, 4.0], [3.0, -1.0]])
    evaluated = np.array([5.0, 6.0])
    np.testing.assert_array_equal(metrics.final_performance(evaluated, curves), evaluated)
    np.testing.assert_array_equal(metrics.final_performance(evaluated, curves, "first-episode"), [1.0, 3.0])
    with pytest.raises(ValueError, match="reading"):
        metrics.final_performance(evaluated, curves, "last-episode")
    with pytest.raises(ValueError, match="same shape"):
        metrics.final_performance(evaluated[:1], curves, "first-episode")


def test_forgetting_hand_computed_and_negative():
    end, final = [-5.0, -8.0, -2.0], [-7.0, -4.0, -2.0]
    np.testing.assert_allclose(metrics.forgetting_per_task(end, final), [2.0, -4.0, 0.0])
    assert metrics.forgetting(end, final) == pytest.approx(-2.0 / 3.0)


@given(
    st.integers(1, 6).flatmap(lambda n: st.tuples(
        arrays(np.float64, n, elements=finite), arrays(np.float64, n, elements=finite))),
    finite,
)
def test_constant_shift_moves_ap_by_the_constant_and_leaves_forgetting(pair, shift):
    end, final = pair
    assert metrics.average_performance(final + shift) == pytest.approx(
        metrics.average_performance(final) + shift, abs=1e-9)
    assert metrics.forgetting(end + shift, final + shift) == pytest.approx(
        metrics.forgetting(end, final), abs=1e-9)


# ----------------------------------------------------------------- areas


def test_constant_curve_has_area_c_plus_C():
    curves = np.array([[3.0] * 7, [-2.5] * 7])
    np.testing.assert_allclose(metrics.area_under_curve(curves), [3.0, -2.5])
    np.testing.assert_allclose(metrics.area_under_curve(curves, C=4.0), [7.0, 1.5])


def test_step_and_ramp_areas_follow_the_trapezoid_rule():
    # E = 5 points span 4 episodes. Step 0,0,1,1,1: trapezoids 0 + 0.5 + 1 + 1 = 2.5 -> 2.5/4.
    # Ramp 0..4: integral 8 -> 2 (its mean value). Negative step: -(2.5/4).
    curves = np.array([[0, 0, 1, 1, 1], [0, 1, 2, 3, 4], [0, 0, -1, -1, -1]], dtype=float)
    np.testing.assert_allclose(metrics.area_under_curve(curves), [0.625, 2.0, -0.625])


def test_single_episode_window_area_is_the_value():
    np.testing.assert_allclose(metrics.area_under_curve([[4.0], [-1.0]], C=1.0), [5.0, 0.0])


def test_auc_offset_is_the_smallest_non_negative_shift():
    assert metrics.auc_offset(np.array([[1.0, 2.0]])) == 0.0
    assert metrics.auc_offset(np.array([[-3.0, -1.0]]), np.array([[-5.0, -5.0, -5.0]])) == 5.0


# ----------------------------------------------------------------- forward transfer


def test_forward_transfer_hand_computed():
    # Areas (constant curves): candidate [3, -1], reference [1, -2]; C = 2 -> [5, 1], [3, 0];
    # max over all = 5. FT_1 = (5-3)/(5-3) = 1, FT_2 = (1-0)/(5-0) = 0.2.
    cand = np.array([[3.0] * 4, [-1.0] * 4])
    ref = np.array([[1.0] * 4, [-2.0] * 4])
    np.testing.assert_allclose(metrics.forward_transfer_per_task(cand, ref), [1.0, 0.2])
    assert metrics.forward_transfer(cand, ref) == pytest.approx(0.6)


def test_forward_transfer_negative_when_worse_than_reference():
    # Areas: candidate [0, 2], reference [1, 4] (max 4). FT_1 = (0-1)/(4-1) = -1/3.
    # Task 2: the reference is the maximum and the candidate is below it -> -inf.
    cand = np.array([[0.0, 0.0], [2.0, 2.0]])
    ref = np.array([[1.0, 1.0], [4.0, 4.0]])
    np.testing.assert_allclose(metrics.forward_transfer_per_task(cand, ref), [-1.0 / 3.0, -np.inf])


def test_zero_over_zero_is_undefined():
    # Areas: candidate [2, 5], reference [1, 5]; max 5. Task 2: (5 - 5) / (5 - 5) = 0/0.
    cand = np.array([[2.0, 2.0], [5.0, 5.0]])
    ref = np.array([[1.0, 1.0], [5.0, 5.0]])
    np.testing.assert_allclose(metrics.forward_transfer_per_task(cand, ref), [0.25, np.nan])
    # The run's FT is the mean over the defined tasks: task 1 alone.
    assert metrics.forward_transfer(cand, ref) == pytest.approx(0.25)


def test_forward_transfer_of_no_defined_task_is_nan():
    curves = np.array([[3.0, 3.0]])
    assert np.isnan(metrics.forward_transfer(curves, curves))


def test_minus_infinity_is_kept_in_the_run_mean():
    cand, ref = np.array([[0.0, 0.0], [2.0, 2.0]]), np.array([[1.0, 1.0], [4.0, 4.0]])
    assert metrics.forward_transfer(cand, ref) == -np.inf


def test_compared_curves_raise_the_ceiling():
    # Alone: areas candidate 2, reference 1, ceiling 2 -> FT 1. A compared curve of area 5
    # raises the ceiling: (2 - 1) / (5 - 1) = 0.25.
    cand, ref, other = np.full((1, 3), 2.0), np.full((1, 3), 1.0), np.full((1, 3), 5.0)
    assert metrics.forward_transfer(cand, ref) == pytest.approx(1.0)
    assert metrics.forward_transfer(cand, ref, compared=[other]) == pytest.approx(0.25)


def test_forward_transfer_does_not_depend_on_C():
    rng = np.random.default_rng(3)
    cand, ref = rng.normal(size=(4, 6)), rng.normal(size=(4, 6))
    default = metrics.forward_transfer_per_task(cand, ref)
    np.testing.assert_allclose(metrics.forward_transfer_per_task(cand, ref, C=100.0), default)


def test_peak_return_ceiling_hand_computed():
    # Areas: candidate 2 (ramp 0 -> 4), reference 1 (ramp 0 -> 2). Largest area 2 -> FT = 1;
    # peak return 4 -> FT = (2 - 1) / (4 - 1).
    cand, ref = np.array([[0.0, 4.0]]), np.array([[0.0, 2.0]])
    np.testing.assert_allclose(metrics.forward_transfer_per_task(cand, ref), [1.0])
    np.testing.assert_allclose(metrics.forward_transfer_per_task(cand, ref, ceiling="peak-return"), [1 / 3])


def authors_forward_transfer_per_task(y, y_ref):
    """The released code's FT_i (data_process.py), restated: offset at the lowest point, areas
    summed over unit steps and divided by E, ceiling = area of the constant curve at the peak."""
    low, peak, episodes = min(y.min(), y_ref.min()), max(y.max(), y_ref.max()), y.shape[1]

    def area(row):
        return np.sum(np.abs((row[1:] + row[:-1]) / 2 - low)) / episodes

    ceiling = area(np.full(episodes, peak))
    return np.array([(area(a) - area(b)) / (ceiling - area(b)) for a, b in zip(y, y_ref)])


def test_peak_return_ceiling_matches_the_authors_formula():
    rng = np.random.default_rng(5)
    y, y_ref = rng.normal(-20, 5, size=(6, 30)), rng.normal(-22, 5, size=(6, 30))
    np.testing.assert_allclose(metrics.forward_transfer_per_task(y, y_ref, ceiling="peak-return"),
                               authors_forward_transfer_per_task(y, y_ref), rtol=1e-12)


def test_unknown_ceiling_is_refused():
    with pytest.raises(ValueError, match="ceiling"):
        metrics.forward_transfer_per_task([[1.0]], [[1.0]], ceiling="max")


def test_explicit_C_leaving_a_negative_area_is_refused():
    cand = np.array([[-3.0, -3.0]])
    with pytest.raises(ValueError, match="negative area"):
        metrics.forward_transfer_per_task(cand, cand + 1.0, C=1.0)


@given(curve_arrays())
def test_forward_transfer_of_a_curve_against_itself(curves):
    # Numerator 0 everywhere: FT_i = 0, except 0/0 (undefined) where the area is the largest.
    ft = metrics.forward_transfer_per_task(curves, curves)
    areas = metrics.area_under_curve(curves, metrics.auc_offset(curves))  # as FT computes them
    np.testing.assert_array_equal(np.isnan(ft), areas >= areas.max())
    np.testing.assert_array_equal(ft[~np.isnan(ft)], 0.0)


# ----------------------------------------------------------------- curves and validation


def test_average_return_curve_averages_over_tasks():
    curves = np.array([[1.0, 2.0, 3.0], [3.0, 4.0, -3.0]])
    np.testing.assert_allclose(metrics.average_return_curve(curves), [2.0, 3.0, 0.0])


@pytest.mark.parametrize("call", [
    lambda: metrics.forgetting([1.0, 2.0], [1.0]),
    lambda: metrics.forward_transfer(np.zeros((2, 3)), np.zeros((2, 4))),
])
def test_mismatched_shapes_are_refused(call):
    with pytest.raises(ValueError, match="same shape"):
        call()


@pytest.mark.parametrize("call, message", [
    (lambda: metrics.average_performance([]), "empty"),
    (lambda: metrics.area_under_curve(np.zeros((0, 3))), "empty"),
    (lambda: metrics.average_performance([1.0, np.nan]), "NaN"),
    (lambda: metrics.forgetting([1.0, np.inf], [1.0, 2.0]), "NaN or inf"),
    (lambda: metrics.forward_transfer([[1.0, np.nan]], [[1.0, 1.0]]), "NaN"),
    (lambda: metrics.area_under_curve([1.0, 2.0]), "2-D"),
    (lambda: metrics.area_under_curve([[1.0]], C=np.inf), "finite"),
    (lambda: metrics.auc_offset(), "at least one"),
])
def test_bad_input_is_refused(call, message):
    with pytest.raises(ValueError, match=message):
        call()
