"""Small stand-ins for an environment and a learner, so the curriculum can be tested alone."""
import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from dgcrl_ref.learner import TD3Config


def distance(states, goal):
    """||s - g|| with one formula for a single state and a batch (bit-identical rows)."""
    delta = states - goal
    return np.sqrt(delta[..., 0] ** 2 + delta[..., 1] ** 2)


class PointEnv(gym.Env):
    """s' = s + clip(a, -1, 1) in R^2; reward -||s' - g||; terminates within 0.05 of g."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float64)

    def __init__(self):
        self.goal = np.array([0.5, -0.25])
        self.episodes: list[list[np.ndarray]] = []  # actions of every episode, for inspection

    def set_task(self, task):
        self.goal = np.asarray(task, dtype=np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.s = np.zeros(2)
        self.episodes.append([])
        return self.s.copy(), {}

    def step(self, action):
        self.episodes[-1].append(np.array(action))
        self.s = self.s + np.clip(action, -1, 1)
        d = distance(self.s, self.goal)
        return self.s.copy(), -float(d), bool(d < 0.05), False, {}


class BatchedPointEnv(PointEnv):
    """The same dynamics, with the batched interface the repository uses for fast replay."""

    def initial_states(self, n):
        return np.zeros((n, 2))

    def step_batch(self, states, actions):
        next_states = states + np.clip(actions, -1, 1)
        d = distance(next_states, self.goal)
        return next_states, -d, d < 0.05, {}


def make_point_env(horizon=15, batched=False):
    return TimeLimit(BatchedPointEnv() if batched else PointEnv(), max_episode_steps=horizon)


class LinearLearner:
    """a = tanh(W s + b) * bound; every update nudges W, b at random (a stand-in for TD3)."""

    def __init__(self, obs_dim, act_dim, max_action, config=None, rng=None):
        self.obs_dim, self.act_dim, self.max_action = obs_dim, act_dim, max_action
        self.config = config or TD3Config(hidden=(4,))
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.updates = 0
        self.reset()

    def act(self, obs, noise_std=0.0):
        a = np.tanh(np.asarray(obs) @ self.W.T + self.b) * self.max_action
        if noise_std > 0:
            a = np.clip(a + self.rng.normal(0, noise_std * self.max_action, a.shape),
                        -self.max_action, self.max_action)
        return a

    def update(self, batch, smoothing_noise=None):
        self.updates += 1
        self.W += 0.05 * self.rng.standard_normal(self.W.shape)
        self.b += 0.05 * self.rng.standard_normal(self.b.shape)
        return {}

    def reset(self, actor=True, critic=True):
        if actor:
            self.W = self.rng.standard_normal((self.act_dim, self.obs_dim))
            self.b = self.rng.standard_normal(self.act_dim)

    def get_params(self):
        return {"W": self.W.copy(), "b": self.b.copy()}

    def set_params(self, params):
        self.W, self.b = params["W"].copy(), params["b"].copy()

    def state_dict(self):
        return {**self.get_params(), "updates": np.array(self.updates)}

    def load_state_dict(self, state):
        self.set_params(state)
        self.updates = int(state["updates"])
