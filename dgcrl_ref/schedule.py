"""The curriculum's decisions as small pure functions (paper Algorithm 1; SPEC.md section 3).

Everything the curriculum decides from numbers alone lives here, so each rule can be read next
to the line of Algorithm 1 it implements and tested with Hypothesis in isolation.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

BETA_SCHEDULES = ("paper", "fixed", "one")
NOISE_SCHEDULES = ("constant", "schedule")

BETA_START_NEGATIVE = 1.3
"""beta_0 when r_thr < 0 (released MuJoCo code): the rollback test r >= beta r_thr is softer."""
BETA_START_POSITIVE = 0.7
"""beta_0 when r_thr > 0 (released MuJoCo code)."""
BETA_RAMP_FRACTION = 0.75
"""beta reaches 1 at 75% of the task's episodes (released MuJoCo code)."""
BETA_FIXED = 1.2
"""The released navigation code's constant beta (option ``beta_schedule="fixed"``)."""
BETA_ONE = 1.0
"""No softening (option ``beta_schedule="one"``): with ``--curriculum paper``, line 11 exactly as
Algorithm 1 prints it, r > r_thr (the printed algorithm has no beta; beta comes from the text)."""
NOISE_SCHEDULE_START = 0.08
NOISE_SCHEDULE_DROP = 0.07
"""Exploration-noise schedule of the released navigation code (DGTD3.py ``js_train_navi``, lines
473 and 542): 0.08 for the first episode, 0.08 - 0.07 e / 100 after episode e (1-based)."""


def beta(episode: int, episodes: int, threshold: float, schedule: str = "paper") -> float:
    """beta_t, the factor that softens the rollback test early in a task.

    ``paper``: beta_t = beta_0 + (1 - beta_0) min(t / (0.75 E), 1) with beta_0 = 1.3 if
    r_thr < 0, 0.7 if r_thr > 0 (and 1 if r_thr = 0), t the 0-based episode index, E the
    task's episodes. ``fixed``: beta_t = 1.2. ``one``: beta_t = 1.
    """
    if schedule == "fixed":
        return BETA_FIXED
    if schedule == "one":
        return BETA_ONE
    if schedule != "paper":
        raise ValueError(f"unknown beta schedule {schedule!r}; choose from {BETA_SCHEDULES}")
    if threshold < 0:
        beta_0 = BETA_START_NEGATIVE
    elif threshold > 0:
        beta_0 = BETA_START_POSITIVE
    else:
        beta_0 = 1.0
    progress = min(episode / (BETA_RAMP_FRACTION * episodes), 1.0)
    return beta_0 + (1.0 - beta_0) * progress


def passes_rollback_test(r: float, threshold: float, beta_t: float) -> bool:
    """Algorithm 1: the mixed policy did well enough to hand TD3 more steps: r >= beta_t r_thr."""
    return r >= beta_t * threshold


def rolled_back(h: int, delta_h: int) -> int:
    """Roll the guide horizon back: h <- max(h - Delta_h, 0)."""
    return max(h - delta_h, 0)


def beats_threshold(r: float, threshold: float) -> bool:
    """Self-evolution test: a rollout joins the repository and becomes the guide iff r > r_thr."""
    return r > threshold


def horizon_for_new_guide(h: int, guide_length: int) -> int:
    """A new, possibly shorter guide never lengthens the horizon: h <- min(h, L)."""
    return min(h, guide_length)


def exploration_noise(episode: int, episodes: int, sigma: float, schedule: str = "constant") -> float:
    """Std of the Gaussian exploration noise in ``episode``, in the run's noise scale (a fraction of
    the action bound, or action units: :attr:`CurriculumConfig.noise_unit` turns it into a fraction).

    ``constant``: sigma (table A.1). ``schedule``: 0.08 - 0.07 k / E for the 0-based episode k,
    from 0.08 down to 0.08 - 0.07 (E - 1) / E (the released navigation code, E = 100 there).
    """
    if schedule == "constant":
        return sigma
    if schedule != "schedule":
        raise ValueError(f"unknown noise schedule {schedule!r}; choose from {NOISE_SCHEDULES}")
    return NOISE_SCHEDULE_START - NOISE_SCHEDULE_DROP * episode / episodes


def noise_after_task(episodes: int, sigma: float, schedule: str = "constant") -> float:
    """The noise the released code's agent carries out of a task: its schedule's value after the
    last episode (``schedule``: 0.08 - 0.07 = 0.01), or sigma for ``constant``."""
    return exploration_noise(episodes, episodes, sigma, schedule)


def round4(x: float) -> float:
    """x rounded to 4 decimals, half to even, as the released code's tests compare returns
    (``np.round_(R, 4)``, DGTD3.py lines 425 and 511)."""
    return float(np.round(x, 4))


class Decision(NamedTuple):
    """What line 11 decides after one episode, and the state it leaves for the next."""

    rolled_back: bool
    """h shrank: h <- max(h - Delta_h, 0) (line 13)."""
    added: bool
    """The evaluation rollout joins the repository (line 12)."""
    h: int
    """The guide horizon of the next episode."""
    threshold: float
    """r_thr of the next episode."""
    new_guide: bool
    """The rollout becomes the guide (per-episode reading only)."""


def decide(curriculum: str, r: float, threshold: float, h: int, beta_t: float, delta_h: int,
           rollout_length: int) -> Decision:
    """Line 11 and what follows, once per episode (SPEC.md section 3; the released code's loop,
    which tests every 100 steps, is :mod:`dgcrl_ref.released_loop`).

    ``paper``: one test r > beta_t r_thr; if it passes, add the rollout, then h <- max(h - Delta_h,
    0); the guide and r_thr stay. ``per-episode``: the rollback test r >= beta_t r_thr shrinks
    h; the strict test r > r_thr adds the rollout, which becomes the guide with r_thr <- r and
    h <- min(h, L), L the rollout's length.
    """
    if curriculum == "paper":
        passed = r > beta_t * threshold
        return Decision(passed, passed, rolled_back(h, delta_h) if passed else h, threshold, False)
    if curriculum != "per-episode":
        raise ValueError(f"unknown curriculum {curriculum!r}; choose from ('per-episode', 'paper')")
    rolled = passes_rollback_test(r, threshold, beta_t)
    h = rolled_back(h, delta_h) if rolled else h
    if beats_threshold(r, threshold):
        return Decision(rolled, True, horizon_for_new_guide(h, rollout_length), r, True)
    return Decision(rolled, False, h, threshold, False)


class TestOutcome(NamedTuple):
    """What one test of the released code's loop decides (:func:`released_test`)."""

    passed: bool
    """The rollback test passed: h was rolled back."""
    joins: bool
    """The test rollout becomes the guide (it is added, or is the guide's own replay)."""
    h: int
    """h after the test."""
    threshold: float
    """r_thr after the test."""


def released_test(branch: str, R: float, threshold: float, h: int, beta_e: float, delta_h: int,
                  rollout_length: int, guide_length: int, horizon: int) -> TestOutcome:
    """One test of the released code (XueYang0130/DGCRL, ``DGTD3.py``), on the test rollout's
    return R and length.

    Rollback test ``round(R, 4) >= round(r_thr, 4) * beta_e`` (lines 425, 511): h <- max(h -
    Delta_h, 0) (lines 426, 512). Nested in it, the adding test ``round(R, 4) >= round(r_thr, 4)``
    (lines 427, 513). Then ``navigation`` (``js_train_navi``): only a rollout shorter than the
    horizon (it reached the goal, line 520) joins, with r_thr <- R and h <- its length if it is
    shorter than the old guide, else the rolled-back h (lines 516-519: h can grow).
    ``locomotion`` (``js_train``): r_thr <- R only if the rolled-back h is <= 0 (lines 428-430);
    the rollout joins with h <- its full length (line 437).
    """
    if not round4(R) >= round4(threshold) * beta_e:
        return TestOutcome(False, False, h, threshold)
    h = rolled_back(h, delta_h)
    if not round4(R) >= round4(threshold):
        return TestOutcome(True, False, h, threshold)
    if branch == "navigation":
        if rollout_length >= horizon:
            return TestOutcome(True, False, h, threshold)
        return TestOutcome(True, True, rollout_length if rollout_length < guide_length else h, R)
    if branch != "locomotion":
        raise ValueError(f"unknown branch {branch!r}; choose from ('navigation', 'locomotion')")
    return TestOutcome(True, True, rollout_length, R if h <= 0 else threshold)
