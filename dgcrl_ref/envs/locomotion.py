"""MuJoCo target-velocity locomotion tasks on the Gymnasium v5 bodies (SPEC.md section 1).

A task is a target forward velocity v_g (a length-1 array). Each step earns r = alive_bonus -
error_weight |v_x - v_g| (``BODIES``: SPEC.md section 1, from the paper and the authors' code),
with v_x = ``info["x_velocity"]``, Gymnasium v5's x displacement over one control step divided
by ``dt``. Each class's docstring has Gymnasium's sections. The authors' code ran MuJoCo 1.50
bodies (Ant 111, HalfCheetah 20 observations): its policies and demonstrations do not carry over.

MuJoCo is optional: this module imports without it (task sampling works), and making an
environment then raises an ImportError that says to ``pip install -c lock.txt -e '.[mujoco]'``.
"""
from __future__ import annotations

import contextlib
import warnings
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.error import DependencyNotInstalled

try:
    import mujoco
    from gymnasium.envs.mujoco.ant_v5 import AntEnv
    from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv
    from gymnasium.envs.mujoco.hopper_v5 import HopperEnv
except (ImportError, DependencyNotInstalled) as _err:  # Gymnasium raises the latter
    _MUJOCO_IMPORT_ERROR: Exception | None = _err
    AntEnv = HalfCheetahEnv = HopperEnv = gym.Env  # placeholders: making an env raises
else:
    _MUJOCO_IMPORT_ERROR = None

INSTALL_HINT = "MuJoCo is not installed: run pip install -c lock.txt -e '.[mujoco]'"

SETTOTALMASS_WARNING = r"compiler attribute 'settotalmass' is deprecated"
"""Start of the message MuJoCo (4.0.1 here) prints when it compiles Gymnasium's half_cheetah.xml,
whose ``<compiler settotalmass="14">`` is deprecated. Harmless (the model compiles with the total
mass still scaled to 14) and printed on every make, so it is the one message we drop."""


class MujocoWarning(UserWarning):
    """A warning from MuJoCo's C library, re-issued through Python's ``warnings`` module."""


@dataclass(frozen=True)
class VelocityBody:
    """Reward r = alive_bonus - error_weight |v_x - v_g| and target range v_g ~ U[low, high]."""

    alive_bonus: float
    error_weight: float
    low: float
    high: float

    def reward(self, x_velocity, target: float):
        """r = alive_bonus - error_weight |v_x - v_g|, for one v_x (a float) or elementwise for
        an array of them: the same IEEE operations in the same order, so the same bits."""
        return self.alive_bonus - self.error_weight * abs(x_velocity - target)


BODIES: dict[str, VelocityBody] = {
    "hopper": VelocityBody(alive_bonus=1.0, error_weight=4.0, low=0.0, high=1.0),
    "half-cheetah": VelocityBody(alive_bonus=0.0, error_weight=1.0, low=0.0, high=2.0),
    "ant": VelocityBody(alive_bonus=1.0, error_weight=3.0, low=0.0, high=0.5),
}
"""Reward coefficients and target ranges (SPEC.md section 1)."""

_COST_KEYS = {"reward_ctrl": "ctrl_cost", "reward_contact": "contact_cost"}
"""Gymnasium v5 info keys of (negated) costs -> our positive cost keys."""


def sample_velocity_tasks(body: str, n: int, seed) -> np.ndarray:
    """Draw n target velocities v_g ~ U[low, high] of ``body``, shape (n, 1).

    ``seed`` goes to ``np.random.default_rng``; the same seed gives the same tasks.
    """
    spec = _body(body)
    if int(n) != n or n < 0:
        raise ValueError(f"n must be a non-negative integer, got {n!r}")
    rng = np.random.default_rng(seed)
    return rng.uniform(spec.low, spec.high, size=(int(n), 1))


def _body(name: str) -> VelocityBody:
    if name not in BODIES:
        raise ValueError(f"unknown body {name!r}; expected one of {sorted(BODIES)}")
    return BODIES[name]


def _require_mujoco() -> None:
    if _MUJOCO_IMPORT_ERROR is not None:
        raise ImportError(f"{INSTALL_HINT} ({_MUJOCO_IMPORT_ERROR})") from _MUJOCO_IMPORT_ERROR


@contextlib.contextmanager
def _without_settotalmass_warning():
    """Re-issue MuJoCo's C warnings of the block as ``MujocoWarning``, minus settotalmass.

    MuJoCo's default handler prints its warnings to stderr (and appends them to MUJOCO_LOG.TXT
    in the working directory), beyond Python's ``warnings`` filters. For
    the duration of the block we install a MuJoCo warning handler that collects them, then
    re-issue each as a ``MujocoWarning`` under a filter that ignores only messages matching
    ``SETTOTALMASS_WARNING``. A handler the user installed is left alone (the handler is
    process-global, so models should not be compiled from other threads meanwhile).
    """
    if mujoco.get_mju_user_warning() is not None:
        yield
        return
    messages: list[str] = []
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(None)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=SETTOTALMASS_WARNING, category=MujocoWarning)
            for message in messages:
                warnings.warn(message, MujocoWarning, stacklevel=3)  # the `with` line


class _TargetVelocityEnv:
    """Mixin over a Gymnasium v5 MuJoCo body: target-velocity reward, task API, no reset noise
    (arguments: the Arguments section of each class)."""

    BODY: str
    REWARD_INFO = "x_velocity"
    """The info entry that, with the task, makes the reward (:meth:`task_rewards`). Nothing
    else of a step depends on the task: the dynamics, the observation (v_g is not observed)
    and termination ignore it, so a replay recorded once serves every task
    (:mod:`dgcrl_ref.task_free`)."""

    def __init__(self, task=None, reset_noise_scale: float = 0.0, **kwargs: Any) -> None:
        _require_mujoco()
        self._spec = _body(self.BODY)
        self._task = np.array([(self._spec.low + self._spec.high) / 2.0])
        with _without_settotalmass_warning():
            super().__init__(reset_noise_scale=reset_noise_scale, **kwargs)
        if task is not None:
            self.set_task(task)

    @property
    def task(self) -> np.ndarray:
        """The current target velocity v_g, a copy of shape (1,)."""
        return self._task.copy()

    def set_task(self, task) -> None:
        """Set v_g (takes effect at the next step).

        Refuses anything but a finite length-1 array (ValueError). A target outside the
        sampling range (SPEC.md section 1) is accepted with a UserWarning: it is a valid
        task (e.g. to probe extrapolation), but more often a mistake.
        """
        value = np.asarray(task, dtype=np.float64)
        if value.shape != (1,) or not np.isfinite(value).all():
            raise ValueError(f"a task is a finite length-1 array (v_g,), got {task!r}")
        low, high = self._spec.low, self._spec.high
        if not low <= value[0] <= high:
            warnings.warn(
                f"target velocity {value[0]} lies outside the {self.BODY} range [{low}, {high}]",
                UserWarning,
                stacklevel=2,
            )
        self._task = value.copy()

    def task_rewards(self, x_velocities: np.ndarray, task) -> np.ndarray:
        """The rewards :meth:`step` gives on task ``task`` (v_g,) for the recorded
        ``info["x_velocity"]`` of each step, to the bit."""
        return self._spec.reward(np.asarray(x_velocities, dtype=np.float64), float(task[0]))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Gymnasium reset; ``options={"task": v_g}`` sets the task first."""
        if options is not None and "task" in options:
            self.set_task(options["task"])
        observation, info = super().reset(seed=seed, options=options)
        return observation, {**info, "target_velocity": float(self._task[0])}

    def step(self, action):
        """Gymnasium's step and termination, with the reward replaced by the velocity reward."""
        observation, _, terminated, truncated, info = super().step(action)
        target = float(self._task[0])
        x_velocity = float(info["x_velocity"])
        costs = {cost: -info[key] for key, cost in _COST_KEYS.items() if key in info}
        info = {
            **info,
            **costs,
            "target_velocity": target,
            "velocity_error": abs(x_velocity - target),
        }
        reward = self._spec.reward(x_velocity, target)
        return observation, reward, terminated, truncated, info


class HopperVelEnv(_TargetVelocityEnv, HopperEnv):
    """Gymnasium's Hopper-v5 asked to move forward at a target velocity v_g (the paper's Hopper).

    ## Action Space

    Hopper-v5's ``Box(-1, 1, (3,), float32)``: the torques of the thigh, leg and foot joints.

    ## Observation Space

    Hopper-v5's 11 numbers (joint positions without x, then velocities); v_g is not observed.

    ## Rewards

    r = 1 - 4 |v_x - v_g|. No control cost: ``info`` reports it as ``ctrl_cost``, next to
    ``velocity_error`` = |v_x - v_g| and ``target_velocity`` = v_g.

    ## Starting State

    Gymnasium's ``init_qpos`` and ``init_qvel``, with no reset noise by default ("each episode
    starts from a fixed initial state", the paper's section 5): open-loop replays are exact.

    ## Episode End

    Termination when unhealthy, Hopper-v5's rule: z <= 0.7, |torso angle| >= 0.2, or an entry
    of state[2:] out of (-100, 100). Truncation after H = 100 steps, by the registration's TimeLimit.

    ## Arguments

    ``task``: the first v_g, default 0.5 (tasks are drawn from U[0, 1]); ``reset_noise_scale``
    (default 0); other keywords go to Hopper-v5 (``render_mode``, ``xml_file``, ...).

    ## Version History

    - v0: first release, ``dgcrl_ref/HopperVel-v0``.
    """

    BODY = "hopper"


class HalfCheetahVelEnv(_TargetVelocityEnv, HalfCheetahEnv):
    """Gymnasium's HalfCheetah-v5 asked to run forward at a target velocity v_g (the paper's HalfCheetah).

    ## Action Space

    HalfCheetah-v5's ``Box(-1, 1, (6,), float32)``: the torques of the six leg joints.

    ## Observation Space

    HalfCheetah-v5's 17 numbers (joint positions without x, then velocities); v_g is not observed.

    ## Rewards

    r = -|v_x - v_g|. No control cost: ``info`` reports it as ``ctrl_cost``, next to
    ``velocity_error`` = |v_x - v_g| and ``target_velocity`` = v_g.

    ## Starting State

    Gymnasium's ``init_qpos`` and ``init_qvel``, with no reset noise by default (the paper's
    fixed initial state). Making the body drops MuJoCo's deprecation message for the model's
    ``settotalmass`` (SPEC.md section 1), and only that one.

    ## Episode End

    No termination (HalfCheetah-v5 has none). Truncation after H = 100 steps, by the
    registration's TimeLimit.

    ## Arguments

    ``task``: the first v_g, default 1.0 (tasks are drawn from U[0, 2]); ``reset_noise_scale``
    (default 0); other keywords go to HalfCheetah-v5 (``render_mode``, ``xml_file``, ...).

    ## Version History

    - v0: first release, ``dgcrl_ref/HalfCheetahVel-v0``.
    """

    BODY = "half-cheetah"


class AntVelEnv(_TargetVelocityEnv, AntEnv):
    """Gymnasium's Ant-v5 asked to walk forward at a target velocity v_g (the paper's Ant).

    ## Action Space

    Ant-v5's ``Box(-1, 1, (8,), float32)``: the torques of the eight hip and ankle joints.

    ## Observation Space

    Ant-v5's 105 numbers: 27 of position and velocity (torso x, y left out) and the 78
    ``cfrc_ext`` contact forces, Gymnasium's default; v_g is not observed.

    ## Rewards

    r = 1 - 3 |v_x - v_g|, v_x of the torso. No control or contact cost: ``info`` reports them as
    ``ctrl_cost`` and ``contact_cost``, next to ``velocity_error`` and ``target_velocity``.

    ## Starting State

    Gymnasium's ``init_qpos`` and ``init_qvel``, with no reset noise by default (the paper's
    fixed initial state).

    ## Episode End

    Termination when unhealthy, Ant-v5's rule: a non-finite state or the torso's z outside
    [0.2, 1.0]. Truncation after H = 100 steps, by the registration's TimeLimit.

    ## Arguments

    ``task``: the first v_g, default 0.25 (tasks are drawn from U[0, 0.5]); ``reset_noise_scale``
    (default 0); other keywords go to Ant-v5 (``render_mode``, ``xml_file``, ...).

    ## Version History

    - v0: first release, ``dgcrl_ref/AntVel-v0``.
    """

    BODY = "ant"
