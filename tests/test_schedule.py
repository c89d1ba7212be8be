"""The curriculum's pure decision rules (dgcrl_ref.schedule)."""
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dgcrl_ref import schedule

episodes = st.integers(1, 1000)
thresholds = st.floats(-1e4, 1e4, allow_nan=False)


@given(episodes, thresholds)
def test_beta_starts_by_the_threshold_sign(E, r_thr):
    b0 = schedule.beta(0, E, r_thr)
    expected = 1.3 if r_thr < 0 else 0.7 if r_thr > 0 else 1.0
    assert b0 == pytest.approx(expected)


@given(episodes, thresholds, st.data())
def test_beta_reaches_one_at_75_percent_and_stays(E, r_thr, data):
    e = data.draw(st.integers(math.ceil(0.75 * E), 2 * E))
    assert schedule.beta(e, E, r_thr) == pytest.approx(1.0)


@given(st.integers(4, 1000), thresholds, st.data())
def test_beta_moves_monotonically_towards_one(E, r_thr, data):
    e = data.draw(st.integers(0, E - 2))
    b_now, b_next = schedule.beta(e, E, r_thr), schedule.beta(e + 1, E, r_thr)
    assert abs(b_next - 1.0) <= abs(b_now - 1.0) + 1e-12


def test_beta_fixed_and_unknown():
    assert schedule.beta(0, 100, -5.0, "fixed") == 1.2
    assert schedule.beta(99, 100, 5.0, "fixed") == 1.2
    with pytest.raises(ValueError, match="unknown beta schedule"):
        schedule.beta(0, 100, 1.0, "linear")


def test_beta_halfway_value():
    # t = 0.375 E is halfway up the ramp: 1.3 + (1 - 1.3) / 2 = 1.15.
    assert schedule.beta(30, 80, -1.0) == pytest.approx(1.15)


@given(st.integers(0, 100), st.integers(0, 100))
def test_rollback_never_goes_below_zero_or_up(h, delta_h):
    new_h = schedule.rolled_back(h, delta_h)
    assert 0 <= new_h <= h
    assert new_h == max(h - delta_h, 0)


@given(st.integers(0, 100), st.integers(1, 100))
def test_new_guide_never_lengthens_the_horizon(h, length):
    assert schedule.horizon_for_new_guide(h, length) <= h
    assert schedule.horizon_for_new_guide(h, length) <= length


@given(thresholds, thresholds, st.floats(0.5, 1.5))
def test_tests_are_the_paper_inequalities(r, r_thr, beta_t):
    assert schedule.passes_rollback_test(r, r_thr, beta_t) == (r >= beta_t * r_thr)
    assert schedule.beats_threshold(r, r_thr) == (r > r_thr)


def test_negative_threshold_is_softened_by_beta():
    # r_thr = -10, beta 1.3: a return of -12 already passes the rollback test.
    assert schedule.passes_rollback_test(-12.0, -10.0, 1.3)
    assert not schedule.passes_rollback_test(-14.0, -10.0, 1.3)


@given(st.integers(2, 500), st.data())
def test_noise_schedule_is_the_released_navigation_code(E, data):
    """0.08 in the first episode, then 0.08 - 0.07 e / E after episode e (DGTD3.py lines 473, 542)."""
    assert schedule.exploration_noise(0, E, 0.05, "schedule") == 0.08
    e = data.draw(st.integers(0, E - 1))
    assert schedule.exploration_noise(e, E, 0.05, "schedule") == pytest.approx(0.08 - 0.07 * e / E)
    assert schedule.exploration_noise(e, E, 0.05, "constant") == 0.05
    assert schedule.noise_after_task(E, 0.05, "schedule") == pytest.approx(0.01)
    assert schedule.noise_after_task(E, 0.05, "constant") == 0.05


def test_round4_is_numpy_half_to_even_at_four_decimals():
    assert schedule.round4(-1.23456) == -1.2346
    assert schedule.round4(0.00005) == 0.0  # half to even (the binary value is just below)
    assert schedule.round4(-8.00004) == -8.0


def test_unknown_noise_schedule():
    with pytest.raises(ValueError, match="unknown noise schedule"):
        schedule.exploration_noise(0, 10, 0.05, "cosine")


def test_beta_one_is_no_softening():
    assert schedule.beta(0, 100, -5.0, "one") == 1.0 == schedule.beta(99, 100, 5.0, "one")


def test_the_paper_test_is_strict_at_the_softened_threshold():
    # r_thr = -8, beta_t = 1.25: beta_t r_thr = -10 exactly; r = -10 does not pass r > -10.
    at = schedule.decide("paper", -10.0, -8.0, h=6, beta_t=1.25, delta_h=2, rollout_length=10)
    assert (at.rolled_back, at.added, at.h) == (False, False, 6)
    above = schedule.decide("paper", -9.99, -8.0, h=6, beta_t=1.25, delta_h=2, rollout_length=10)
    assert (above.rolled_back, above.added, above.h) == (True, True, 4)


def test_per_episode_rollback_test_passes_at_equality():
    # beta_t r_thr = -10 exactly: r = -10 rolls back (r >= beta_t r_thr) but is not added.
    d = schedule.decide("per-episode", -10.0, -8.0, h=6, beta_t=1.25, delta_h=2, rollout_length=10)
    assert (d.rolled_back, d.added, d.h, d.threshold) == (True, False, 4, -8.0)


def test_a_shorter_new_guide_cuts_the_horizon_to_its_length():
    # h = 9, Delta_h = 3: the rollback gives 6; the added rollout is 4 steps long, so h = 4.
    d = schedule.decide("per-episode", -5.0, -8.0, h=9, beta_t=1.0, delta_h=3, rollout_length=4)
    assert (d.rolled_back, d.added, d.new_guide, d.h, d.threshold) == (True, True, True, 4, -5.0)


#: One test of the released code's loop, worked by hand (Delta_h = 2, horizon 10, guide of 8,
#: h = 6, r_thr = -10, beta 1.2): (branch, R, rollout length) -> (passed, joins, h, r_thr).
RELEASED_TESTS = [
    ("navigation", -12.5, 5, (False, False, 6, -10.0)),   # -12.5 >= -12? no
    ("navigation", -11.0, 5, (True, False, 4, -10.0)),    # rolled back; -11 >= -10? no
    ("navigation", -9.0, 10, (True, False, 4, -10.0)),    # beats r_thr but ran to the horizon
    ("navigation", -9.0, 5, (True, True, 5, -9.0)),       # shorter than the guide: h = 5
    ("navigation", -9.0, 9, (True, True, 4, -9.0)),       # longer than the guide: rolled-back h
    ("navigation", -10.00004, 9, (True, True, 4, -10.00004)),  # rounds to -10.0: >= passes
    ("locomotion", -9.0, 10, (True, True, 10, -10.0)),    # h = 4 > 0: r_thr waits
]


@pytest.mark.parametrize("branch,R,length,expected", RELEASED_TESTS)
def test_the_released_codes_test_as_worked_by_hand(branch, R, length, expected):
    outcome = schedule.released_test(branch, R, -10.0, 6, 1.2, 2, length, 8, 10)
    assert tuple(outcome) == expected


def test_the_released_locomotion_threshold_moves_once_h_reaches_zero():
    outcome = schedule.released_test("locomotion", -9.0, -10.0, 2, 1.2, 2, 10, 8, 10)
    assert tuple(outcome) == (True, True, 10, -9.0)
    with pytest.raises(ValueError, match="branch"):
        schedule.released_test("mujoco", -9.0, -10.0, 2, 1.2, 2, 10, 8, 10)
