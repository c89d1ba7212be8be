"""MuJoCo target-velocity locomotion tasks on the Gymnasium v5 bodies (SPEC.md section 1).

A task is a target forward velocity v_g, stored as a length-1 array. With
v_x = ``info["x_velocity"]`` as Gymnasium v5 reports it (x displacement of the body over one
control step divided by ``dt``), the reward of each step is

    hopper        r = 1 - 4 |v_x - v_g|        v_g ~ U[0, 1]
    half-cheetah  r =   - |v_x - v_g|          v_g ~ U[0, 2]
    ant           r = 1 - 3 |v_x - v_g|        v_g ~ U[0, 0.5]

(reward formulas and target ranges: SPEC.md section 1, taken from the paper and the
authors' released code). Gymnasium's control and contact costs are not part of the reward, as
in the released code; they are reported in ``info`` (``ctrl_cost``, and ``contact_cost`` for the
ant) next to ``velocity_error`` = |v_x - v_g| and ``target_velocity`` = v_g. Gymnasium's own
reward terms (``reward_forward``, ``reward_ctrl``, ...) stay in ``info`` untouched, unused.

Termination is Gymnasium's: Hopper and Ant terminate when unhealthy, HalfCheetah never. The
horizon H = 100 is the ``max_episode_steps`` of the registration (``dgcrl_ref/envs``); a class
made directly, without ``gymnasium.make``, has no time limit. Reset noise is 0 by default
("each episode starts from a fixed initial state", the paper's section 5), so the initial state
does not depend on the seed and an open-loop action sequence replays bit-identically.

Observation sizes are Gymnasium v5's: Hopper 11, HalfCheetah 17, Ant 105 (actions 3, 6, 8).
The authors' code ran MuJoCo 1.50 bodies with Ant 111 and HalfCheetah 20; policies and
demonstrations do not carry over between the two.

MuJoCo is optional: this module imports without it (task sampling works), and making an
environment then raises an ImportError that says to ``pip install 'dgcrl-ref[mujoco]'``.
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

INSTALL_HINT = "MuJoCo is not installed: run pip install 'dgcrl-ref[mujoco]'"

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

    def reward(self, x_velocity: float, target: float) -> float:
        """r = alive_bonus - error_weight |v_x - v_g|."""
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
    """Mixin over a Gymnasium v5 MuJoCo body: target-velocity reward, task API, no reset noise.

    Args:
        task: initial target velocity, a length-1 array; default the middle of the range.
        reset_noise_scale: Gymnasium's reset noise; 0 (default) gives a fixed initial state.
        **kwargs: passed to the Gymnasium v5 body (``render_mode``, ``xml_file``, ...).
    """

    BODY: str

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
    """Hopper-v5 (obs 11, act 3), r = 1 - 4 |v_x - v_g|, v_g ~ U[0, 1]; terminates when unhealthy."""

    BODY = "hopper"


class HalfCheetahVelEnv(_TargetVelocityEnv, HalfCheetahEnv):
    """HalfCheetah-v5 (obs 17, act 6), r = -|v_x - v_g|, v_g ~ U[0, 2]; never terminates."""

    BODY = "half-cheetah"


class AntVelEnv(_TargetVelocityEnv, AntEnv):
    """Ant-v5 (obs 105, act 8), r = 1 - 3 |v_x - v_g|, v_g ~ U[0, 0.5]; terminates when unhealthy."""

    BODY = "ant"
