"""Uniform experience replay: a ring buffer of the newest ``capacity`` transitions (float64)."""
from __future__ import annotations

import numpy as np

from dgcrl_ref.learner import Batch


class ReplayBuffer:
    """Stores (s, a, r, s', terminated); when full, the oldest transition is overwritten.

    Buffer sizes per environment: SPEC.md section 2, Hyperparameters (1e6 navigation, 4e5 MuJoCo, from the
    released code).
    """

    def __init__(self, obs_dim: int, act_dim: int, capacity: int):
        if int(capacity) <= 0:
            raise ValueError(f"capacity must be positive, got {capacity}")
        if int(obs_dim) <= 0 or int(act_dim) <= 0:
            raise ValueError(f"obs_dim and act_dim must be positive, got {obs_dim}, {act_dim}")
        self.obs_dim, self.act_dim, self.capacity = int(obs_dim), int(act_dim), int(capacity)
        self.obs = np.zeros((self.capacity, self.obs_dim))
        self.action = np.zeros((self.capacity, self.act_dim))
        self.reward = np.zeros(self.capacity)
        self.next_obs = np.zeros((self.capacity, self.obs_dim))
        self.terminated = np.zeros(self.capacity)
        self.pos = 0
        """Index the next transition is written to."""
        self.size = 0
        """Number of stored transitions, at most ``capacity``."""

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action, reward: float, next_obs, terminated: bool) -> None:
        """Store one transition, overwriting the oldest one when full."""
        self.obs[self.pos] = self._checked("obs", obs, self.obs_dim)
        self.action[self.pos] = self._checked("action", action, self.act_dim)
        self.reward[self.pos] = float(reward)
        self.next_obs[self.pos] = self._checked("next_obs", next_obs, self.obs_dim)
        self.terminated[self.pos] = float(bool(terminated))
        self.pos = (self.pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    @staticmethod
    def _checked(name: str, value, dim: int) -> np.ndarray:
        value = np.asarray(value, dtype=np.float64)
        if value.shape != (dim,):
            raise ValueError(f"{name} must have shape ({dim},), got {value.shape}")
        return value

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        """``batch_size`` transitions drawn uniformly with replacement from the stored ones."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = rng.integers(0, len(self), size=batch_size)
        return Batch(
            obs=self.obs[idx],
            action=self.action[idx],
            reward=self.reward[idx],
            next_obs=self.next_obs[idx],
            terminated=self.terminated[idx],
        )

    def clear(self) -> None:
        """Forget every transition (the storage is kept)."""
        self.pos = 0
        self.size = 0

    _FIELDS = ("obs", "action", "reward", "next_obs", "terminated")

    def state_dict(self) -> dict[str, np.ndarray]:
        """The filled rows of each field (storage order) and the write position."""
        state = {name: getattr(self, name)[: self.size].copy() for name in self._FIELDS}
        state["pos"] = np.array(self.pos, dtype=np.int64)
        state["capacity"] = np.array(self.capacity, dtype=np.int64)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict`; the capacity must match."""
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"capacity mismatch: buffer {self.capacity}, state {int(state['capacity'])}")
        size = len(state["reward"])
        pos = int(state["pos"])
        if size > self.capacity or not 0 <= pos < self.capacity or (size < self.capacity and pos != size):
            raise ValueError(f"inconsistent replay state: size {size}, pos {pos}, capacity {self.capacity}")
        for name in self._FIELDS:
            stored = getattr(self, name)
            value = np.asarray(state[name], dtype=np.float64)
            if value.shape != (size,) + stored.shape[1:]:
                raise ValueError(f"{name}: expected shape {(size,) + stored.shape[1:]}, got {value.shape}")
            stored[:size] = value
        self.size, self.pos = size, pos
