"""The paper's "LLIRL" baseline: LLIRL's ``env_clustering.py`` then ``policy_training.py``.

1. Environment clustering (:func:`cluster`): every task gets a cluster id from the
   Dirichlet-process mixture of environment models with the CRP prior, one EM step per task
   (:func:`dgcrl_ref.pg.env_models.cluster_tasks`). Its data come from a uniform-random policy,
   actions U[low, high] of the action space (``env_clustering.py``:146-147): per task ``et_length``
   batches of 16 episodes, 1 on navigation and half-cheetah, 3 on hopper and ant (:157-161;
   ``--et_length`` of ``navi_v*_llirl.sh``:3, ``cheetah_llirl.sh``:3, ``hopper_llirl.sh``:3,
   ``ant_llirl.sh``:3). The models predict the rewards (v1, MuJoCo), the next states (v2) or
   both (v3) (:110-135).
2. Policy training (``policy_training.py``:112-166), one policy per cluster, ``num_iter``
   iterations per task with the domain's learner:

   - task 1: a fresh policy and learner (:117-123);
   - a task of a cluster that has no policy yet: a new policy that copies the weights of an
     existing cluster's policy chosen uniformly at random (``np.random.choice``, :143-148), and
     a new learner (fresh optimiser, :151);
   - a task of an existing cluster: that cluster's policy and learner continue (:159-161).

Metrics (:mod:`dgcrl_ref.pg.protocol`): p_i(i Delta) evaluates the policy of task i's cluster
right after task i; p_i(T) evaluates, on task i, the policy of task i's cluster at the end.

One deviation: the LLIRL code opens a policy only when a task's id is exactly one more than the
number of policies (:141); an id further ahead (possible when two models were opened and the
later one is used first) falls through to a no-op ``assert('...')`` and records the previous
task's curve again (:164-166). Here every id without a policy opens one, so no task is skipped.

Draws: ``streams.clustering`` the uniform-random data and the models (:func:`cluster`),
``streams.init`` the first policy's weights, ``streams.choice`` the policy a new cluster copies,
``streams.train`` the rollouts.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np

from dgcrl_ref.pg import env_models
from dgcrl_ref.pg.env_models import ClusteringConfig, Clustering, Episodes
from dgcrl_ref.pg.gaussian import HIDDEN
from dgcrl_ref.pg.protocol import OnIteration, PGResult, Policy, family, make_env, new_policy, set_task, twin
from dgcrl_ref.pg.sampler import BATCH_SIZE
from dgcrl_ref.pg.task_loop import TaskLoop
from dgcrl_ref.rollout import horizon, steps_in_batches

METHOD = "llirl"

TARGET = {"navigation-v1": "reward", "navigation-v2": "state", "navigation-v3": "both",
          "hopper": "reward", "half-cheetah": "reward", "ant": "reward"}
"""What the environment models predict (``env_clustering.py``:110-135 ``ENV_TYPE``)."""


def batches_per_task(env_name: str) -> int:
    """``et_length``: batches of uniform-random episodes per clustered task (:data:`env_models.BATCHES`)."""
    key = "navigation" if family(env_name) == "navigation" else env_name.replace("-", "_")
    return env_models.BATCHES[key]


def uniform_episodes(env: gym.Env, task, rng: np.random.Generator, n: int = BATCH_SIZE) -> Episodes:
    """n episodes of the uniform-random policy on ``task`` (LLIRL's ``UniformPolicy``,
    ``env_clustering.py``:146-147, sampled by the batch sampler, :160). All actions,
    U[low, high] of shape (H, n, act_dim), are drawn before the first step; navigation steps the
    n episodes as one batch, MuJoCo one after another."""
    set_task(env, task)
    H = horizon(env)
    space = env.action_space
    actions = rng.uniform(space.low, space.high, size=(H, n) + space.shape)
    steps = []  # per episode: lists of (s, a, r, s')
    if steps_in_batches(env):
        base = env.unwrapped
        states = np.asarray(base.initial_states(n), dtype=np.float64)
        running = np.ones(n, dtype=bool)
        steps = [[] for _ in range(n)]
        for t in range(H):
            rows = np.flatnonzero(running)
            nxt, r, terminated, _ = base.step_batch(states[rows], actions[t, rows])
            for j, b in enumerate(rows):
                steps[b].append((states[b].copy(), actions[t, b], r[j], nxt[j]))
            states[rows] = nxt
            running[rows[np.asarray(terminated, dtype=bool)]] = False
            if not running.any():
                break
    else:
        for b in range(n):
            s, _ = env.reset()
            episode = []
            for t in range(H):
                nxt, r, terminated, truncated, _ = env.step(actions[t, b])
                episode.append((np.asarray(s, dtype=np.float64), actions[t, b], r, nxt))
                s = nxt
                if terminated or truncated:
                    break
            steps.append(episode)
    columns = [[np.array([step[c] for step in episode], dtype=np.float64) for episode in steps]
               for c in range(4)]
    return Episodes(*columns)


def cluster(env_name: str, tasks: np.ndarray, rng: np.random.Generator, *,
            batch_size: int = BATCH_SIZE, model_hidden: tuple[int, ...] = env_models.HIDDEN,
            env_kwargs: dict | None = None) -> tuple[np.ndarray, Clustering]:
    """LLIRL's ``env_clustering.py`` on ``tasks``: the 0-based cluster id of every task and the
    clustering (its ``history`` holds each task's likelihoods, prior and posterior)."""
    env = make_env(env_name, env_kwargs)
    config = ClusteringConfig(target=TARGET[env_name], batches=batches_per_task(env_name),
                              hidden=tuple(model_hidden))
    return env_models.cluster_tasks(list(tasks), lambda task, g: uniform_episodes(env, task, g, batch_size),
                                    config, rng)


class LLIRL(TaskLoop):
    """LLIRL: cluster the tasks (unless ``cluster_ids`` are given), then train one policy per
    cluster (module docstring). Slot ``cluster<k>`` holds cluster k's policy and learner."""

    method = METHOD

    def __init__(self, env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
                 hidden: tuple[int, ...] = HIDDEN, model_hidden: tuple[int, ...] = env_models.HIDDEN,
                 cluster_ids: np.ndarray | None = None, **common):
        self.hidden, self.model_hidden = tuple(hidden), tuple(model_hidden)
        self.given_ids = None if cluster_ids is None else np.asarray(cluster_ids, dtype=np.int64)
        super().__init__(env_name, tasks, iterations, rng, **common)
        if self.given_ids is not None and self.given_ids.shape != (len(self.tasks),):
            raise ValueError(f"need one cluster id per task ({len(self.tasks)}), got shape {self.given_ids.shape}")

    def make_policy(self, rng: np.random.Generator) -> Policy:
        return new_policy(self.env, rng, self.hidden)

    def empty_extras(self) -> dict[str, np.ndarray]:
        n = len(self.tasks)
        extras = {"cluster_ids": np.full(n, -1, dtype=np.int64), "copied_from": np.full(n, -1, dtype=np.int64)}
        if self.given_ids is None:
            extras["crp_choice"] = np.full(n, -1, dtype=np.int64)
        return extras

    def prepare(self) -> None:
        if self.given_ids is not None:
            self.extras["cluster_ids"][:] = self.given_ids
            return
        ids, clustering = cluster(self.env_name, self.tasks, self.streams.clustering,
                                  batch_size=self.batch_size, model_hidden=self.model_hidden,
                                  env_kwargs=self.env_kwargs)
        self.extras["cluster_ids"][:] = ids
        self.extras["crp_choice"][:] = [0] + [a.chosen for a in clustering.history]

    def start_task(self, i: int) -> str:
        slot = f"cluster{self.extras['cluster_ids'][i]}"
        if slot not in self.policies:
            if not self.policies:  # the first task's policy (policy_training.py:117-118)
                policy = self.make_policy(self.streams.init)
            else:  # copy a random existing policy (:143-148)
                names = list(self.policies)
                source = names[self.streams.choice.integers(len(names))]
                policy = twin(self.policies[source])
                self.extras["copied_from"][i] = int(source.removeprefix("cluster"))
            self.add_slot(slot, policy)  # a new learner: :119, :151
        return slot  # an existing cluster's policy and learner go on (:159-161)

    def policy_for(self, i: int) -> Policy:
        return self.policies[f"cluster{self.extras['cluster_ids'][i]}"]


def run(env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
        hidden: tuple[int, ...] = HIDDEN, model_hidden: tuple[int, ...] = env_models.HIDDEN,
        cluster_ids: np.ndarray | None = None, batch_size: int = BATCH_SIZE,
        env_kwargs: dict | None = None, evaluate: bool = True,
        on_iteration: OnIteration | None = None) -> PGResult:
    """LLIRL, uninterrupted (:class:`LLIRL`)."""
    return LLIRL(env_name, tasks, iterations, rng, hidden=hidden, model_hidden=model_hidden,
                 cluster_ids=cluster_ids, batch_size=batch_size, env_kwargs=env_kwargs,
                 evaluate=evaluate, on_iteration=on_iteration).run()
