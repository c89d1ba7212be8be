"""LLIRL's environment clustering: environment models, their data, and one EM step per task.

LLIRL (github.com/HeyuanMingong/llirl, commit e813feb; ``env_clustering.py`` and
``myrllib/mixture/``, line numbers of that commit) gives every task a cluster id before any
policy is trained. Each cluster k has an environment model f_k, an MLP (2 x 200, ReLU, linear
output; xavier-uniform weights, zero biases) that maps a window of H = 4 consecutive steps of a
uniform-random policy,

    x_t = (s_t, ..., s_{t+H-1}, a_t, ..., a_{t+H-1})     (all states, then all actions)

to the window's rewards y_t = (r_t, ..., r_{t+H-1}) (target "reward": navigation v1 and MuJoCo),
next states (s'_t, ..., s'_{t+H-1}) ("state": v2) or both, rewards first ("both": v3)
(env_model.py:37-77; only windows inside one episode).

The sequence of tasks (env_clustering.py:150-276):

0. Task 0 opens cluster 0: f_0 is fitted to its data (10 epochs of Adam, lr 1e-3, minibatches
   of 32, MSE). A "universal" model f_U is fitted the same way to one batch from each of the
   first 20 tasks; every new cluster starts as a copy of it.
1. For each later task, with K clusters holding n_1..n_K tasks (:mod:`dgcrl_ref.pg.crp`):
   p_k = likelihood of the task's data under f_k, k = 1..K, and p_new under a copy of f_U;
   P = CRP prior; the chosen candidate is argmax of q = softmax(softmax(p) * softmax(P)).
   The choice updates the CRP counts; a new candidate that is chosen becomes cluster K+1.
2. One EM step (env_clustering.py:244-269): E-step, the posterior q' over the models with the
   softmax factors 100 (the prior P as before the update); M-step, every model k is trained one
   epoch on the task's data with a fresh Adam of learning rate 1e-3 * q'_k.
3. The task's id is the argmax of the models' likelihoods after the M-step
   (env_clustering.py:272-274), not the choice of step 1; the CRP counts keep the choice.

Ids are 0-based here (LLIRL's task_info.npy stores them 1-based). Every random draw (the models'
initial weights, the epochs' shuffles, the data through ``collect``) comes from the
``numpy.random.Generator`` passed in. Float64 by default (LLIRL computes in float32).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, NamedTuple, Sequence

import numpy as np

from dgcrl_ref.adam import Adam
from dgcrl_ref.mlp import MLP
from dgcrl_ref.pg import crp
from dgcrl_ref.pg.gaussian import init_params

H = 4
"""Steps per window (env_clustering.py:56, ``--H 4``)."""
HIDDEN = (200, 200)
"""Hidden layers of an environment model (env_clustering.py:52-55, ``--env_num_layers 2``,
``--env_hidden_size 200``)."""
LR = 1e-3
"""Adam's learning rate, fitting and M-step (env_train.py:55, 77)."""
BATCH_SIZE = 32
"""Minibatch size, fitting and M-step (env_train.py:54, 77)."""
FIT_EPOCHS = 10
"""Epochs of the first model and of the universal one (env_train.py:54, ``env_nominal_train``)."""
UPDATE_EPOCHS = 1
"""Epochs of one M-step per model (env_train.py:77, ``env_update``)."""
EM_STEPS = 1
"""EM steps per task (env_clustering.py:99, ``EM_STEPS``)."""
UNIVERSAL_TASKS = 20
"""Tasks whose data train the universal model, one batch each (env_clustering.py:189-191)."""
BATCHES = {"navigation": 1, "half_cheetah": 1, "hopper": 3, "ant": 3}
"""Batches of 16 uniform-random episodes per clustered task (``--et_length`` of the
``*_llirl.sh`` scripts; env_clustering.py:157-161). The universal model takes one per task."""
TARGETS = ("reward", "state", "both")
"""What a model predicts: LLIRL's ``env_type`` 'reward', 'state-transition', 'both'
(env_clustering.py:110-135: v1 and MuJoCo 'reward', v2 'state-transition', v3 'both')."""


class Episodes(NamedTuple):
    """One batch of episodes: ``states[e]`` has shape (T_e, obs_dim), ``actions[e]`` (T_e,
    act_dim), ``rewards[e]`` (T_e,), ``next_states[e]`` (T_e, obs_dim). Arrays of shape
    (E, T, ...) qualify when every episode has T steps; lists hold episodes of any lengths."""

    states: Sequence[np.ndarray]
    actions: Sequence[np.ndarray]
    rewards: Sequence[np.ndarray]
    next_states: Sequence[np.ndarray]


Data = tuple[np.ndarray, np.ndarray]
"""A task's windows (x, y), shapes (N, H (obs_dim + act_dim)) and (N, out_dim)."""


def sliding(a: np.ndarray, h: int) -> np.ndarray:
    """Rows t = 0..T-h of the windows (a_t, ..., a_{t+h-1}), each flattened: (T-h+1, h * d)."""
    a = np.asarray(a, dtype=np.float64)
    a = a.reshape(len(a), -1)
    n = len(a) - h + 1
    if n <= 0:
        return np.zeros((0, h * a.shape[1]))
    return np.concatenate([a[t : t + n] for t in range(h)], axis=1)


def windows(episodes: Episodes, h: int = H, target: str = "reward") -> Data:
    """The windows (x, y) of every episode (env_model.py:37-77).

    x_t = (s_t..s_{t+h-1}, a_t..a_{t+h-1}); y_t = (r_t..r_{t+h-1}) for "reward",
    (s'_t..s'_{t+h-1}) for "state", both concatenated (rewards first) for "both". A window
    never crosses an episode's end (env_model.py:47); an episode shorter than h gives none.
    """
    if target not in TARGETS:
        raise ValueError(f"target must be one of {TARGETS}, got {target!r}")
    xs, ys = [], []
    for s, a, r, s2 in zip(*episodes):
        r_windows, s2_windows = sliding(r, h), sliding(s2, h)
        xs.append(np.concatenate([sliding(s, h), sliding(a, h)], axis=1))
        ys.append({"reward": r_windows, "state": s2_windows,
                   "both": np.concatenate([r_windows, s2_windows], axis=1)}[target])
    x, y = np.concatenate(xs), np.concatenate(ys)
    if len(x) == 0:
        raise ValueError(f"no window of {h} steps: every episode is shorter")
    return x, y


def stack(data: Sequence[Data]) -> Data:
    """The windows of several batches (or tasks) as one data set."""
    return np.concatenate([x for x, _ in data]), np.concatenate([y for _, y in data])


class EnvModel:
    """f(x): an MLP (in_dim, *hidden, out_dim), ReLU, linear output (env_model.py:10-33)."""

    def __init__(self, in_dim: int, out_dim: int, rng: np.random.Generator | None,
                 hidden: tuple[int, ...] = HIDDEN, dtype=np.float64):
        self.sizes = (int(in_dim), *map(int, hidden), int(out_dim))
        self.net = MLP(self.sizes, layer_norm=False, max_action=None, dtype=dtype)
        if rng is not None:  # None: weights to be copied in (a new cluster, from the universal)
            # xavier-uniform weights, zero biases (env_model.py:23, policy.py:6-9)
            self.net.load(init_params(self.sizes, rng))

    def copy(self) -> "EnvModel":
        """A model with the same weights (LLIRL's ``load_state_dict``, env_clustering.py:218-220)."""
        twin = EnvModel(self.sizes[0], self.sizes[-1], None, self.sizes[1:-1], self.net.dtype)
        twin.net.params[...] = self.net.params
        return twin

    def predict(self, x: np.ndarray) -> np.ndarray:
        """f(x), (N, out_dim)."""
        return self.net.forward(np.asarray(x, dtype=self.net.dtype))

    def likelihood(self, data: Data, sigma: float = crp.SIGMA) -> float:
        """p of :func:`dgcrl_ref.pg.crp.likelihood` for this model on ``data``."""
        x, y = data
        return crp.likelihood(self.predict(x), y, sigma)

    def fit(self, data: Data, epochs: int, lr: float, batch_size: int,
            rng: np.random.Generator) -> np.ndarray:
        """Minimise MSE = mean_{n,j} (f(x_n)_j - y_nj)^2 with a fresh Adam (env_train.py:54-73, 76-96).

        Each epoch visits the data in a new random order (``rng.permutation``), in minibatches
        of ``batch_size`` (the last one smaller: torch's DataLoader keeps it). A new Adam each
        call, as LLIRL builds one in every ``env_nominal_train`` / ``env_update`` (env_train.py:60,
        81), so the M-step's lr = 1e-3 q_k scales every step. Returns the minibatch losses.
        """
        x, y = (np.asarray(v, dtype=self.net.dtype) for v in data)
        adam = Adam(self.net.params, self.net.grads, lr)
        losses = []
        for _ in range(epochs):
            order = rng.permutation(len(x))
            for start in range(0, len(x), batch_size):
                rows = order[start : start + batch_size]
                losses.append(self.mse_backward(x[rows], y[rows]))
                adam.step()
        return np.array(losses)

    def mse_backward(self, x: np.ndarray, y: np.ndarray) -> float:
        """MSE = mean_{n,j} (f(x_n)_j - y_nj)^2 (torch's ``nn.MSELoss``, env_train.py:56, 82);
        writes d MSE / d theta into ``net.grads`` and returns the MSE."""
        residual = self.net.forward(x) - y
        self.net.backward(2.0 * residual / residual.size)  # d MSE / d f
        return float(np.mean(residual**2))


@dataclass(frozen=True)
class ClusteringConfig:
    """The settings of LLIRL's clustering; defaults are LLIRL's (sources at each constant)."""

    target: str = "reward"
    h: int = H
    hidden: tuple[int, ...] = HIDDEN
    sigma: float = crp.SIGMA
    zeta: float = crp.ZETA
    tau_likelihood: float = crp.TAU_LIKELIHOOD
    tau_prior: float = crp.TAU_PRIOR
    tau_posterior: float = crp.TAU_POSTERIOR
    tau_e_step: float = crp.TAU_E_STEP
    em_steps: int = EM_STEPS
    batches: int = 1
    universal_tasks: int = UNIVERSAL_TASKS
    fit_epochs: int = FIT_EPOCHS
    update_epochs: int = UPDATE_EPOCHS
    lr: float = LR
    batch_size: int = BATCH_SIZE
    dtype: str = "float64"


@dataclass
class Assignment:
    """What :meth:`Clustering.assign` saw and decided for one task (LLIRL prints the same)."""

    prior: np.ndarray  # CRP prior before this task, K + 1 entries
    likelihoods: np.ndarray  # p of the K models and of the new candidate (last)
    posterior: np.ndarray  # q of the choice, K + 1 entries
    chosen: int  # argmax q; K opens cluster K (the CRP counts it)
    e_posterior: np.ndarray  # the M-step's weights q', one per model
    updated_likelihoods: np.ndarray  # p of every model after the M-step
    cluster: int  # argmax of the updated likelihoods: the task's id


@dataclass
class Clustering:
    """The Dirichlet-process mixture of environment models, one task at a time.

    Built from task 0's data (cluster 0) and the universal model's data; :meth:`assign` then
    places each later task (module docstring, steps 1-3). :attr:`ids` holds every task's id
    (task 0's included), :attr:`counts` the CRP's n_k, :attr:`history` one :class:`Assignment`
    per assigned task.
    """

    config: ClusteringConfig
    models: list[EnvModel] = field(default_factory=list)
    universal: EnvModel | None = None
    counts: list[int] = field(default_factory=list)
    ids: list[int] = field(default_factory=list)
    history: list[Assignment] = field(default_factory=list)

    @classmethod
    def start(cls, first: Data, universal: Data, config: ClusteringConfig,
              rng: np.random.Generator) -> "Clustering":
        """Cluster 0 fitted to task 0's data, then the universal model to ``universal``
        (env_clustering.py:164-197: that order, each initialised just before its fit)."""
        clustering = cls(config)
        f_0 = clustering._fitted(first, rng)
        clustering.universal = clustering._fitted(universal, rng)
        clustering.models, clustering.counts, clustering.ids = [f_0], [1], [0]
        return clustering

    def _fitted(self, data: Data, rng: np.random.Generator) -> EnvModel:
        c = self.config
        model = EnvModel(data[0].shape[1], data[1].shape[1], rng, c.hidden, c.dtype)
        model.fit(data, c.fit_epochs, c.lr, c.batch_size, rng)
        return model

    def assign(self, data: Data, rng: np.random.Generator) -> int:
        """The cluster id of the next task, from its windows ``data``: choose, one EM step,
        final id (module docstring, steps 1-3). May open a cluster; returns the id."""
        c = self.config
        prior = crp.crp_prior(self.counts, c.zeta)
        candidate = self.universal.copy()
        p = np.array([m.likelihood(data, c.sigma) for m in self.models + [candidate]])
        q = crp.posterior(p, prior, c.tau_likelihood, c.tau_prior, c.tau_posterior)
        chosen = int(np.argmax(q))
        if chosen == len(self.models):
            self.models.append(candidate)
            self.counts.append(1)
        else:
            self.counts[chosen] += 1
        # The E-step's likelihoods are those just computed: no model has changed since.
        p_models, q_e = p[: len(self.models)], np.zeros(0)
        for _ in range(c.em_steps):
            _, q_e = crp.e_step(p_models, prior, c.tau_e_step, c.tau_prior)
            self._m_step(data, q_e, rng)
            p_models = np.array([m.likelihood(data, c.sigma) for m in self.models])
        sharpened, _ = crp.e_step(p_models, prior, c.tau_e_step, c.tau_prior)
        cluster = int(np.argmax(sharpened))
        self.ids.append(cluster)
        self.history.append(Assignment(prior, p, q, chosen, q_e, p_models, cluster))
        return cluster

    def _m_step(self, data: Data, weights: np.ndarray, rng: np.random.Generator) -> None:
        """Every model k, one pass of Adam at lr * q'_k (env_clustering.py:254-261)."""
        c = self.config
        for model, weight in zip(self.models, weights):
            model.fit(data, c.update_epochs, c.lr * weight, c.batch_size, rng)


Collect = Callable[[object, np.random.Generator], Episodes]
"""``collect(task, rng)``: one batch of uniform-random episodes on ``task``."""


def task_data(collect: Collect, task, batches: int, config: ClusteringConfig,
              rng: np.random.Generator) -> Data:
    """The windows of ``batches`` batches collected on ``task`` (env_clustering.py:157-165)."""
    return stack([windows(collect(task, rng), config.h, config.target) for _ in range(batches)])


def cluster_tasks(tasks: Sequence, collect: Collect, config: ClusteringConfig,
                  rng: np.random.Generator) -> tuple[np.ndarray, Clustering]:
    """LLIRL's env_clustering.py on ``tasks``: the id of every task (0-based) and the clustering.

    Draws: task 0's ``config.batches`` batches, one batch of each of the first
    ``config.universal_tasks`` tasks (task 0 again; all tasks when there are fewer), the two fits
    (f_0, then f_U), then each later task's batches just before it is assigned. (LLIRL fits f_0
    before it collects the universal data; the data and the fits are the same either way.)
    """
    first = task_data(collect, tasks[0], config.batches, config, rng)
    universal = stack([task_data(collect, task, 1, config, rng)
                       for task in tasks[: config.universal_tasks]])
    clustering = Clustering.start(first, universal, config, rng)
    for task in tasks[1:]:
        clustering.assign(task_data(collect, task, config.batches, config, rng), rng)
    return np.array(clustering.ids, dtype=np.int64), clustering
