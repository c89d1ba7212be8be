"""The learner interface the curriculum talks to, and the TD3 settings every backend shares.

The curriculum loop only ever sees a :class:`Learner`; which backend sits behind it (the NumPy
core, PyTorch, a third party's) is chosen by name through :func:`make_learner`.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

BACKEND_GROUP = "dgcrl_ref.backends"


class Batch(NamedTuple):
    """A minibatch of transitions, float64, one row per transition."""

    obs: np.ndarray
    """s, shape (B, obs_dim)."""
    action: np.ndarray
    """a, shape (B, act_dim), in environment units (already scaled by the action bound)."""
    reward: np.ndarray
    """r, shape (B,)."""
    next_obs: np.ndarray
    """s', shape (B, obs_dim)."""
    terminated: np.ndarray
    """1.0 where s' is terminal (not for time-limit truncation), else 0.0; shape (B,)."""


DTYPES = ("float32", "float64")
"""Floating point types of the network arithmetic."""


@dataclass(frozen=True)
class TD3Config:
    """TD3 hyperparameters (Fujimoto et al. 2018; values per environment in SPEC.md section 2, Hyperparameters)."""

    hidden: tuple[int, ...] = (400, 300)
    """Hidden layer widths of actor and both critics (paper table A.1)."""
    layer_norm: bool = True
    """LayerNorm after each hidden Linear, before ReLU (authors' code; off = plain TD3)."""
    actor_lr: float = 3e-4
    """Adam learning rate of the actor (table A.1)."""
    critic_lr: float = 3e-4
    """Adam learning rate of the twin critics (table A.1)."""
    gamma: float = 0.99
    """Discount factor (0.99 navigation, 0.95 MuJoCo; table A.1)."""
    tau: float = 0.005
    """Polyak rate of the target networks (table A.1)."""
    policy_noise: float = 0.2
    """sigma_p: std of target policy smoothing noise, as a fraction of the action bound (the learner's
    reading; a run's config holds table A.1's value, :func:`with_noise_unit` converts)."""
    noise_clip: float = 0.5
    """c: smoothing noise is clipped to [-c, c], as a fraction of the action bound."""
    policy_delay: int = 2
    """Actor and target updates happen once every this many critic updates (table A.1)."""
    dtype: str = "float32"
    """Floating point type of all network arithmetic: "float32" or "float64"."""

    def __post_init__(self) -> None:
        if self.dtype not in DTYPES:
            raise ValueError(f"dtype must be one of {DTYPES}, got {self.dtype!r}")
        if not self.hidden or any(int(h) <= 0 for h in self.hidden):
            raise ValueError(f"hidden widths must be positive, got {self.hidden!r}")
        if self.policy_delay < 1:
            raise ValueError(f"policy_delay must be >= 1, got {self.policy_delay}")


@runtime_checkable
class Learner(Protocol):
    """What the curriculum needs from a TD3 learner. Every random draw comes from ``rng``."""

    obs_dim: int
    act_dim: int
    max_action: float
    config: TD3Config
    rng: np.random.Generator

    def act(self, obs: np.ndarray, noise_std: float = 0.0) -> np.ndarray:
        """pi(s) for one observation (obs_dim,) or a batch (n, obs_dim), as float64.

        With ``noise_std > 0`` adds N(0, (noise_std * max_action)^2) per action dimension and
        clips to [-max_action, max_action].
        """

    def update(self, batch: Batch, smoothing_noise: np.ndarray | None = None) -> dict[str, float]:
        """One TD3 update (critic step, and actor + targets every ``policy_delay`` calls).

        ``smoothing_noise``: standard normal draws of shape (B, act_dim) for target policy
        smoothing; drawn from ``rng`` when None. Returns floats: ``critic_loss``, ``q1_mean``
        (batch mean of Q1(s, a) before the step) and, on delayed steps, ``actor_loss``.
        """

    def reset(self, actor: bool = True, critic: bool = True) -> None:
        """Re-initialise the actor and/or the critics, with their targets and Adam state."""

    def get_params(self) -> dict[str, np.ndarray]:
        """Online and target parameters as float64 arrays in PyTorch layout (see SPEC.md)."""

    def set_params(self, params: dict[str, np.ndarray]) -> None:
        """Load parameters exported by :meth:`get_params` (of any backend)."""

    def state_dict(self) -> dict[str, np.ndarray]:
        """Full state for checkpoints: parameters, Adam moments and step counts (arrays only)."""

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` exactly."""


def action_bound(space) -> float:
    """max_action of a Box action space: TD3's tanh head needs one symmetric bound for every axis."""
    high, low = np.asarray(space.high), np.asarray(space.low)
    if not (np.all(high == high.flat[0]) and np.all(low == -high)):
        raise ValueError(f"TD3 here needs a symmetric action box with one bound, got {space}")
    return float(high.flat[0])


def clip_in_place(x: np.ndarray, bound: float) -> None:
    """In place x <- clip(x, -bound, bound), the same values as np.clip (NaN kept): two ufunc
    calls cost less than np.clip's Python wrapper on the small arrays of TD3."""
    np.maximum(x, -bound, out=x)
    np.minimum(x, bound, out=x)


def add_exploration_noise(action: np.ndarray, noise_std: float, max_action: float,
                          rng: np.random.Generator) -> None:
    """In place, :meth:`Learner.act`'s exploration: + N(0, (noise_std max_action)^2) per
    dimension, then clipped to [-max_action, max_action]."""
    action += rng.normal(0.0, noise_std * max_action, size=action.shape)
    clip_in_place(action, max_action)


NOISE_SCALES = ("bound", "absolute")
"""How a run reads its noise values (exploration sigma, TD3's sigma_p and c). ``bound``: as
fractions of the action bound, as Fujimoto et al.'s TD3 scales them (ours until 2026-12-21).
``absolute``: in action units, as the released code adds them (DGTD3.py ``choose_action``:
N(0, 0.05), or the schedule 0.08 - 0.07 e / 100, added to the ``0.1 tanh`` navigation head;
``learn``: N(0, 0.02) clamped to 0.02). The two agree where the bound is 1 (MuJoCo)."""
DEFAULT_NOISE_SCALE = "absolute"
"""The scale of runs and builds that name none, since 2026-12-21: table A.1 gives its noise values
without a unit, and the released code, which made the paper's numbers, adds them as action units.
Runs and sets made before then ran ``bound`` and record no scale."""


def noise_unit(noise_scale: str, max_action: float) -> float:
    """The factor that turns a noise value read as ``noise_scale`` into a fraction of the bound:
    1 for ``bound``, 1 / max_action for ``absolute``."""
    if noise_scale not in NOISE_SCALES:
        raise ValueError(f"unknown noise scale {noise_scale!r}; choose from {', '.join(NOISE_SCALES)}")
    return 1.0 if noise_scale == "bound" else 1.0 / max_action


def with_noise_unit(td3: TD3Config, unit: float) -> TD3Config:
    """``td3`` with sigma_p and c multiplied by ``unit`` (:func:`noise_unit`): the learner always
    reads them as fractions of its bound; unit 1 returns ``td3`` itself."""
    if unit == 1.0:
        return td3
    return dataclasses.replace(td3, policy_noise=td3.policy_noise * unit, noise_clip=td3.noise_clip * unit)


def available_backends() -> list[str]:
    """Names registered in the ``dgcrl_ref.backends`` entry-point group."""
    return sorted({ep.name for ep in entry_points(group=BACKEND_GROUP)})


def backend_class(backend: str):
    """The learner class registered as ``backend`` (ValueError, with the install hint, if none)."""
    found = [ep for ep in entry_points(group=BACKEND_GROUP) if ep.name == backend]
    if not found:
        raise ValueError(
            f"unknown backend {backend!r}; installed: {', '.join(available_backends()) or 'none'}"
        )
    try:
        return found[0].load()
    except ImportError as err:
        extra = " (install it with: pip install -c lock.txt -e '.[torch]')" if backend == "torch" else ""
        raise ValueError(f"backend {backend!r} is registered but cannot be imported: {err}{extra}") from err


def check_device(backend: str, device: str) -> None:
    """Refuse (ValueError) a device that ``backend`` lacks or that this machine does not have.

    A backend class may define ``check_device(device)``; one without it computes on the CPU only.
    """
    cls = backend_class(backend)
    if hasattr(cls, "check_device"):
        cls.check_device(device)
    elif device != "cpu":
        raise ValueError(f"the {backend} backend computes on the CPU only, not on {device!r} "
                         "(the torch backend runs on GPUs: --backend torch)")


def make_learner(
    backend: str,
    obs_dim: int,
    act_dim: int,
    max_action: float,
    config: TD3Config,
    rng: np.random.Generator,
    device: str = "cpu",
) -> Learner:
    """Create a learner of the named backend; ``device`` goes to backends that have devices."""
    check_device(backend, device)
    cls = backend_class(backend)
    options = {} if device == "cpu" else {"device": device}
    return cls(obs_dim, act_dim, max_action, config, rng, **options)
