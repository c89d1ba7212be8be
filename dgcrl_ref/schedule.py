"""The curriculum's decisions as small pure functions (paper Algorithm 1; SPEC.md section 3).

Everything the curriculum decides from numbers alone lives here, so each rule can be read next
to the line of Algorithm 1 it implements and tested with Hypothesis in isolation.
"""
from __future__ import annotations

from typing import NamedTuple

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
NOISE_SCHEDULE_END = 0.01
"""Exploration-noise schedule of the released navigation code: 0.08 down to 0.01 over a task."""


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
    """Std of the Gaussian exploration noise (fraction of the action bound) in ``episode``.

    ``constant``: sigma (table A.1). ``schedule``: linear from 0.08 at the first episode to 0.01
    at the last (released navigation code).
    """
    if schedule == "constant":
        return sigma
    if schedule != "schedule":
        raise ValueError(f"unknown noise schedule {schedule!r}; choose from {NOISE_SCHEDULES}")
    progress = episode / (episodes - 1) if episodes > 1 else 1.0
    return NOISE_SCHEDULE_START + (NOISE_SCHEDULE_END - NOISE_SCHEDULE_START) * progress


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
    """The rollout becomes the guide (released-code reading only)."""


def decide(curriculum: str, r: float, threshold: float, h: int, beta_t: float, delta_h: int,
           rollout_length: int) -> Decision:
    """Line 11 and what follows, under either reading of Algorithm 1 (SPEC.md section 3).

    ``paper``: one test r > beta_t r_thr; if it passes, add the rollout, then h <- max(h - Delta_h,
    0); the guide and r_thr stay. ``released-code``: the rollback test r >= beta_t r_thr shrinks
    h; the strict test r > r_thr adds the rollout, which becomes the guide with r_thr <- r and
    h <- min(h, L), L the rollout's length.
    """
    if curriculum == "paper":
        passed = r > beta_t * threshold
        return Decision(passed, passed, rolled_back(h, delta_h) if passed else h, threshold, False)
    if curriculum != "released-code":
        raise ValueError(f"unknown curriculum {curriculum!r}; choose from ('released-code', 'paper')")
    rolled = passes_rollback_test(r, threshold, beta_t)
    h = rolled_back(h, delta_h) if rolled else h
    if beats_threshold(r, threshold):
        return Decision(rolled, True, horizon_for_new_guide(h, rollout_length), r, True)
    return Decision(rolled, False, h, threshold, False)
