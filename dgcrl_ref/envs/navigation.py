"""2D point navigation with puddles, the paper's v1/v2/v3 (SPEC.md section 1).

State s = position in R^2, action a = velocity, clipped per axis to [-0.1, 0.1]. One step:

    a~ = clip(a, -0.1, 0.1)                      (per axis)
    p  = s + a~                                  (proposed position)
    blocked = exists j: ||p - c_j|| <= r_j       (only the end point is tested)
    s' = s if blocked else p                     (a blocked agent stays put)
    d  = ||s' - g||_2
    terminated = |s'_x - g_x| < 0.01 and |s'_y - g_y| < 0.01   (a box, as in both released codes)
    r  = -d^q - k_ctrl ||a~||^2 - k_block [blocked]

with (q, k_ctrl, k_block) from ``REWARD_TERMS[reward][version]`` (the table in
:class:`NavigationEnv`'s Rewards). "authors" (the default) is github.com/XueYang0130/DGCRL
``train/environments/navigation_.py``; "llirl" is github.com/HeyuanMingong/llirl
``myrllib/envs/navigation.py`` (its v2 computes a puddle term that is 0 in both branches; its v3
has both the 0.1 penalty and the control cost); "paper-text" follows the paper's wording
(squared distance). Truncation at H = 100 comes from the registration's TimeLimit
(``dgcrl_ref.envs``). Task layout and geometry live in ``dgcrl_ref.envs.tasks``; ``start_state``,
``goal`` and ``puddles`` are re-exported here.
"""
from __future__ import annotations

from typing import NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from dgcrl_ref.envs import HORIZON
from dgcrl_ref.envs.tasks import (
    DEFAULT_TASKS,
    TASK_DIMS,
    TASK_HIGH,
    check_version,
    goal,
    puddles,
    start_state,
    validate_tasks,
)

__all__ = [
    "ACTION_BOUND",
    "GOAL_TOLERANCE",
    "OBSERVATION_BOUND",
    "REWARD_TERMS",
    "RewardTerms",
    "StepResult",
    "NavigationEnv",
    "goal",
    "navigation_reward",
    "navigation_step",
    "puddles",
    "reward_terms",
    "start_state",
]

ACTION_BOUND = 0.1
"""Per-axis velocity bound; actions are clipped to it (SPEC.md section 1; both codes)."""

GOAL_TOLERANCE = 0.01
"""Termination box half-width: |s'_x - g_x| < 0.01 and |s'_y - g_y| < 0.01 (both codes)."""

OBSERVATION_BOUND = TASK_HIGH + HORIZON * ACTION_BOUND
"""10.5: no coordinate gets farther from 0 within H = 100 steps (|start| <= 0.5, <= 0.1 per step)."""


class RewardTerms(NamedTuple):
    """r = -d**distance_power - control_cost * ||a~||^2 - blocked_penalty * [blocked]."""

    distance_power: int
    control_cost: float
    blocked_penalty: float


_AUTHORS = {1: RewardTerms(1, 0.01, 0.0), 2: RewardTerms(1, 0.01, 0.1), 3: RewardTerms(1, 0.0, 0.1)}
REWARD_TERMS = {
    "authors": _AUTHORS,  # DGCRL navigation_.py (default)
    "llirl": {1: RewardTerms(1, 0.01, 0.0), 2: RewardTerms(1, 0.01, 0.0), 3: RewardTerms(1, 0.01, 0.1)},
    "paper-text": {v: terms._replace(distance_power=2) for v, terms in _AUTHORS.items()},
}


class StepResult(NamedTuple):
    """One batched step: arrays of shape (n, 2), (n,), (n,) bool, (n,) bool, (n,)."""

    next_states: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    blocked: np.ndarray
    distances: np.ndarray


def reward_terms(version, reward: str) -> RewardTerms:
    """The coefficients of reward variant ``reward`` for ``version``; ValueError if unknown."""
    if reward not in REWARD_TERMS:
        raise ValueError(f"reward variant must be one of {sorted(REWARD_TERMS)}, got {reward!r}")
    return REWARD_TERMS[reward][check_version(version)]


def _norm(vectors: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis, sqrt(sum x_i^2), identical for one row or many."""
    return np.sqrt((vectors * vectors).sum(axis=-1))


def navigation_reward(terms: RewardTerms, distances, clipped_actions, blocked) -> np.ndarray:
    """r = -d^q - k_ctrl ||a~||^2 - k_block [blocked], elementwise over the batch."""
    control = (clipped_actions * clipped_actions).sum(axis=-1)
    return (
        -distances**terms.distance_power
        - terms.control_cost * control
        - terms.blocked_penalty * blocked
    )


def _batch(name: str, values) -> np.ndarray:
    """``values`` as an (n, 2) float64 array, or ValueError."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2), got {array.shape}")
    return array


def navigation_step(version, reward: str, task, states, actions) -> StepResult:
    """Advance n agents of one task by one step (equations in the module docstring).

    Pure and vectorised: ``states`` and ``actions`` are (n, 2); nothing is modified. ``task`` is
    the flat task vector (its legality is checked when it is set, see ``validate_tasks``). NaN
    actions are refused; infinite ones clip to the bound like any other.
    """
    version = check_version(version)
    terms = reward_terms(version, reward)
    task = np.asarray(task, dtype=np.float64)
    if task.shape != (TASK_DIMS[version],):
        raise ValueError(
            f"a Navigation-v{version} task has {TASK_DIMS[version]} numbers, got shape {task.shape}"
        )
    states, actions = _batch("states", states), _batch("actions", actions)
    if states.shape != actions.shape:
        raise ValueError(f"states {states.shape} and actions {actions.shape} differ in shape")
    if np.isnan(actions).any():
        raise ValueError("actions contain NaN")
    clipped = np.clip(actions, -ACTION_BOUND, ACTION_BOUND)
    proposed = states + clipped
    centres, radii = puddles(version, task)
    blocked = (_norm(proposed[:, None, :] - centres[None, :, :]) <= radii).any(axis=1)
    next_states = np.where(blocked[:, None], states, proposed)
    offset = next_states - goal(version, task)
    distances = _norm(offset)
    terminated = (np.abs(offset) < GOAL_TOLERANCE).all(axis=1)
    rewards = navigation_reward(terms, distances, clipped, blocked)
    return StepResult(next_states, rewards, terminated, blocked, distances)


class NavigationEnv(gym.Env):
    """2D point navigation among puddles: the paper's Navigation-v1, -v2 and -v3 (SPEC.md section 1).

    ## Description

    A point walks towards a goal; puddles (discs) stop it. ``version`` picks the environment and
    what a task (``set_task``) changes: v1 the goal (no puddles), v2 the three puddles (the goal
    is fixed at (0.5, 0.5)), v3 the puddles and the goal; the layouts are in
    :mod:`dgcrl_ref.envs.tasks`. Registered as ``dgcrl_ref/NavigationV1-v0``, ``NavigationV2-v0``
    and ``NavigationV3-v0``.

    ## Action Space

    ``Box(-0.1, 0.1, (2,), float64)``: a velocity (dx, dy). Out-of-range actions are clipped per
    axis (``ACTION_BOUND``), not refused; NaN is refused.

    ## Observation Space

    ``Box(-10.5, 10.5, (2,), float64)``: the position (x, y). ``OBSERVATION_BOUND`` = 10.5 is what
    H = 100 steps can reach from any start; without the TimeLimit an agent can walk out of it.

    ## Rewards

    With a~ the clipped action, blocked = the proposed position s + a~ lies in a puddle, s' the
    position after the step (s if blocked, else s + a~) and d = ||s' - g||, every step earns

    ===========  ==================  ==========================  ===========================
    ``reward``   v1                  v2                          v3
    ===========  ==================  ==========================  ===========================
    authors      -d - 0.01||a~||^2   -d - 0.01||a~||^2 - 0.1[b]  -d - 0.1[b]
    llirl        -d - 0.01||a~||^2   -d - 0.01||a~||^2           -d - 0.01||a~||^2 - 0.1[b]
    paper-text   the authors' terms with d^2 in place of d
    ===========  ==================  ==========================  ===========================

    ([b] = 1 if blocked). ``info`` has "blocked" and "distance" (d).

    ## Starting State

    The version's fixed start, ``start_state(version)``: (0, 0) for v1 and v3, (-0.5, -0.5) for
    v2. ``reset`` draws nothing; ``initial_states(n)`` gives n copies for ``step_batch``.

    ## Episode End

    Termination when |s'_x - g_x| < 0.01 and |s'_y - g_y| < 0.01 (``GOAL_TOLERANCE``, a box, as
    in both released codes). Truncation after H = 100 steps, by the registration's TimeLimit.

    ## Arguments

    - ``version``: 1, 2 or 3 (each id passes its own).
    - ``reward``: the variant of the table above, ``"authors"`` (default), ``"llirl"`` or
      ``"paper-text"``, e.g. ``gym.make("dgcrl_ref/NavigationV3-v0", reward="llirl")``.
    - ``task``: the first task, a flat vector of the version's layout; default
      ``DEFAULT_TASKS[version]`` (the authors' code's defaults). ``set_task(task)`` or
      ``reset(options={"task": task})`` switch it.

    ## Version History

    - v0: these ids' first release. The same environments were registered as
      ``dgcrl_ref/Navigation-v1``, ``-v2`` and ``-v3``; those ids still work, deprecated.
    """

    metadata = {"render_modes": []}

    def __init__(self, version, reward: str = "authors", task=None):
        self.version = check_version(version)
        self.reward_variant = reward
        reward_terms(self.version, reward)  # refuse an unknown variant now, not at the first step
        self.observation_space = spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, (2,), np.float64)
        self.action_space = spaces.Box(-ACTION_BOUND, ACTION_BOUND, (2,), np.float64)
        self.set_task(DEFAULT_TASKS[self.version] if task is None else task)
        self._state = None

    @property
    def task(self) -> np.ndarray:
        """A copy of the current flat task vector."""
        return self._task.copy()

    def set_task(self, task) -> None:
        """Switch to ``task`` (validated: length, finite, start and goal outside every puddle)."""
        self._task = validate_tasks(self.version, [task])[0]

    def reset(self, *, seed=None, options=None):
        """Return (s_0, info); ``options={"task": task}`` first switches task. Deterministic."""
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        if "task" in options:
            self.set_task(options.pop("task"))
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; only 'task' is accepted")
        self._state = start_state(self.version)
        distance = float(_norm(self._state - goal(self.version, self._task)))
        return self._state.copy(), {"distance": distance}

    def step(self, action):
        """One step of ``navigation_step``; info has "blocked" and "distance" (d = ||s' - g||)."""
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        result = navigation_step(
            self.version, self.reward_variant, self._task, self._state[None], np.asarray(action)[None]
        )
        self._state = result.next_states[0]
        info = {"blocked": bool(result.blocked[0]), "distance": float(result.distances[0])}
        return self._state.copy(), float(result.rewards[0]), bool(result.terminated[0]), False, info

    def initial_states(self, n: int) -> np.ndarray:
        """(n, 2) copies of the start state, for ``step_batch``."""
        return np.tile(start_state(self.version), (n, 1))

    def step_batch(self, states, actions):
        """Step n independent agents of the current task; the env's own state is untouched.

        Returns (next_states (n, 2), rewards (n,), terminated (n,), info) with info = {"blocked": (n,),
        "distance": (n,)}, bit-identical to calling ``step`` on each row.
        """
        result = navigation_step(self.version, self.reward_variant, self._task, states, actions)
        info = {"blocked": result.blocked, "distance": result.distances}
        return result.next_states, result.rewards, result.terminated, info
