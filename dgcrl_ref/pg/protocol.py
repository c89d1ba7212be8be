"""The task loop shared by the five policy-gradient baselines (Naive, Robust Policy, Adaptive, MAML,
LLIRL), as the LLIRL code runs them (github.com/HeyuanMingong/llirl, commit e813feb; ``baselines.py``
and ``policy_training.py``, line numbers of that commit).

The protocol, common to all five:

- an *iteration* is B = 16 stochastic rollouts of horizon H = 100 on the current task, then one
  update of the domain's learner (:func:`learner_for`): REINFORCE with SGD at lr 0.02 on
  navigation, PPO with the linear feature baseline, GAE and Adam at lr 1e-3 on MuJoCo;
- every task gets ``num_iter`` iterations (:data:`ITERATIONS`: 100 navigation, 200 hopper, 500
  half-cheetah and ant, the ``*.sh`` scripts), its learning curve is one point per iteration: the
  mean undiscounted return of that iteration's 16 rollouts, taken *before* its update
  (:func:`train_on_task`; ``baselines.py``:240-242, ``policy_training.py``:90-92).

What the paper's metrics need, which the LLIRL code does not record (it keeps learning curves
only). Our reading, the same for every method:

- p_i(i Delta), :attr:`PGResult.p_end_of_task`: right after task i's last update, the mean
  undiscounted return of 16 stochastic rollouts on task i of the policy the method then holds for
  task i;
- p_i(T), :attr:`PGResult.p_final`: after the last task, the same evaluation on task i of the
  policy the method holds at the end for task i: Naive its one policy; Robust, Adaptive and MAML
  the policy fine-tuned on the last task (every task is evaluated with that one final policy);
  LLIRL the policy of the cluster it assigned to task i.

Evaluation rollouts run on an environment of their own, with noise from an evaluation generator
of their own (:meth:`Streams.evaluation_rng`, one per task, the same for both evaluations of a
task, so an unchanged policy scores the same twice): evaluating never moves a training draw, and
``evaluate=False`` gives the same learning curves bit for bit.

Random streams (:class:`Streams`): every draw comes from one of six generators derived from the
run's one Generator (its ``SeedSequence``): policy initialisation, pre-/meta-training, training,
LLIRL's clustering, LLIRL's choice of a policy to copy, and evaluation.

Domain randomisation (Robust, Adaptive; MAML's meta-training tasks). LLIRL's ``sample_task`` draws
the tasks of the environment class without any puddle filtering (``myrllib/envs/navigation.py``:26-28
v1 U[-0.5, 0.5]^2, :61-63 v2 U[-0.5, 0.5]^6, :113-115 v3 U[-0.5, 0.5]^8; ``mujoco/hopper.py``:44-46
U[0, 1], ``ant.py``:49-51 U[0, 0.5], ``half_cheetah.py``:52-54 U[0, 2]; only entry 0 is the target
velocity). Our task sequences come from ``preset.sample_tasks(n, seed)``, which keeps only legal
navigation tasks (start and goal out of every puddle), and our navigation env's ``set_task``
refuses an illegal one. So :func:`sample_randomised_tasks` draws LLIRL's distribution itself, and
:func:`randomisation_env` is the same navigation dynamics (the pure ``navigation_step``) with
``set_task`` checking only the length and finiteness (``legal_only=True`` redraws illegal tasks
instead, our envs' distribution). A batched navigation step serves one task for all its rows, so
an iteration of 16 rollouts on 16 tasks is played as 16 single-episode batches, one per task, and
joined into one :class:`~dgcrl_ref.pg.sampler.Batch` (:func:`randomised_batch`); the MuJoCo
sampler plays episodes one by one anyway.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from dgcrl_ref.adam import Adam
from dgcrl_ref.envs import HORIZON  # importing dgcrl_ref.envs registers the environments
from dgcrl_ref.envs.locomotion import BODIES
from dgcrl_ref.envs.navigation import NavigationEnv
from dgcrl_ref.envs.tasks import TASK_DIMS, TASK_HIGH, TASK_LOW, validate_tasks
from dgcrl_ref.pg import ppo, reinforce
from dgcrl_ref.pg.baseline import LinearFeatureBaseline
from dgcrl_ref.pg.gaussian import HIDDEN, GaussianPolicy
from dgcrl_ref.pg.lstm import LSTMPolicy
from dgcrl_ref.pg.maml import advantages
from dgcrl_ref.pg.sampler import BATCH_SIZE, Batch, sample_batch
from dgcrl_ref.presets import get_preset

ITERATIONS = {
    "navigation-v1": 100, "navigation-v2": 100, "navigation-v3": 100,  # navi_v*_baselines.sh:3, navi_v*_llirl.sh:8
    "hopper": 200,  # hopper_baselines.sh:2, hopper_llirl.sh:8
    "half-cheetah": 500,  # cheetah_baselines.sh:2, cheetah_llirl.sh:8
    "ant": 500,  # ant_baselines.sh:2, ant_llirl.sh:7
}
"""``num_iter``: iterations per task, and of pre-/meta-training (``baselines.py`` uses the one number for both)."""
PRETRAIN = -1
"""The task index :data:`OnIteration` receives for a pre-training (Robust, Adaptive) or meta-training (MAML) iteration."""
EVALUATION_EPISODES = BATCH_SIZE
"""Rollouts per evaluation p_i: as many as a learning-curve point has (our reading, module docstring)."""

OnIteration = Callable[[int, int, float], None]
"""``on_iteration(task, iteration, value)`` after every iteration: task index (0-based, or
:data:`PRETRAIN`), iteration (0-based), the recorded value (for progress and per-iteration logs)."""

Policy = GaussianPolicy | LSTMPolicy


# -- results ------------------------------------------------------------------------------------
@dataclass
class PGResult:
    """What a method's run gives: the arrays of ``results.npz`` for :mod:`dgcrl_ref.metrics`."""

    method: str
    curves: np.ndarray
    """(N, I): row i is task i's learning curve, one point per iteration (before its update)."""
    p_end_of_task: np.ndarray
    """(N,): p_i(i Delta), the evaluation right after task i (NaN with ``evaluate=False``)."""
    p_final: np.ndarray
    """(N,): p_i(T), the evaluation after the last task (NaN with ``evaluate=False``)."""
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    """Per-method arrays: Robust/Adaptive ``pretrain_curve`` (P,); MAML ``meta_returns`` (2, P);
    LLIRL ``cluster_ids``, ``copied_from`` (N,) and, when it
    clustered the tasks itself, ``crp_choice`` (N,)."""

    def __post_init__(self):
        n = len(self.curves)
        if self.curves.ndim != 2 or self.p_end_of_task.shape != (n,) or self.p_final.shape != (n,):
            raise ValueError(f"inconsistent shapes: curves {self.curves.shape}, p_end_of_task "
                             f"{self.p_end_of_task.shape}, p_final {self.p_final.shape}")
        clash = {"curves", "p_end_of_task", "p_final"} & set(self.extras)
        if clash:
            raise ValueError(f"extras may not reuse the names {sorted(clash)}")

    def arrays(self) -> dict[str, np.ndarray]:
        """All arrays by name, as one ``results.npz`` would hold them."""
        return {"curves": self.curves, "p_end_of_task": self.p_end_of_task, "p_final": self.p_final,
                **self.extras}


def check_inputs(tasks, iterations: int) -> np.ndarray:
    """``tasks`` as an (N, task_dim) float array, N >= 1, and ``iterations`` >= 1, or ValueError."""
    tasks = np.asarray(tasks, dtype=np.float64)
    if tasks.ndim != 2 or len(tasks) == 0:
        raise ValueError(f"tasks must be a non-empty (N, task_dim) array, got shape {tasks.shape}")
    if int(iterations) != iterations or iterations < 1:
        raise ValueError(f"iterations must be a positive integer, got {iterations!r}")
    return tasks


# -- random streams -----------------------------------------------------------------------------
STREAMS = ("init", "pretrain", "train", "clustering", "choice", "evaluation")
"""The generators of a run, in the order of their spawn keys."""


@dataclass(frozen=True)
class Streams:
    """The run's generators, each a child of the one Generator's SeedSequence (spawn key + (j,)
    for the j-th name of :data:`STREAMS`): the same rng gives the same streams however often it
    is split, and no stream's draws move another's."""

    init: np.random.Generator
    """Initial policy weights."""
    pretrain: np.random.Generator
    """Robust/Adaptive pre-training (tasks and rollouts); MAML meta-training."""
    train: np.random.Generator
    """The rollouts of every task's iterations."""
    clustering: np.random.Generator
    """LLIRL: uniform-random data, environment models' weights and shuffles."""
    choice: np.random.Generator
    """LLIRL: which existing policy a new cluster copies."""
    evaluation: np.random.SeedSequence
    """Parent of the per-task evaluation generators (:meth:`evaluation_rng`)."""

    @classmethod
    def from_rng(cls, rng: np.random.Generator) -> "Streams":
        parent = rng.bit_generator.seed_seq
        children = [_child(parent, j) for j in range(len(STREAMS))]
        gens = {name: np.random.default_rng(seq) for name, seq in zip(STREAMS[:-1], children)}
        return cls(**gens, evaluation=children[-1])

    def evaluation_rng(self, task: int) -> np.random.Generator:
        """The generator of the evaluations of task ``task`` (a fresh one per call)."""
        return np.random.default_rng(_child(self.evaluation, int(task)))


def _child(parent: np.random.SeedSequence, j: int) -> np.random.SeedSequence:
    """The j-th child of ``parent``, as ``parent.spawn`` would make it, without advancing it."""
    return np.random.SeedSequence(parent.entropy, spawn_key=(*parent.spawn_key, j),
                                  pool_size=parent.pool_size)


# -- environments and tasks ---------------------------------------------------------------------
def family(env_name: str) -> str:
    """"navigation" or "locomotion" (the preset's family): which learner the domain uses."""
    return get_preset(env_name).family


def make_env(env_name: str, env_kwargs: dict | None = None) -> gym.Env:
    """``gym.make`` of the preset's id, as every other method makes it; ``env_kwargs`` go to
    ``gym.make`` (e.g. ``reward="llirl"`` for navigation, ``max_episode_steps`` to shorten H in tests)."""
    return gym.make(get_preset(env_name).env_id, **(env_kwargs or {}))


def set_task(env: gym.Env, task) -> None:
    """Make ``task`` the env's current task (LLIRL's ``sampler.reset_task``, ``baselines.py``:134)."""
    env.unwrapped.set_task(np.asarray(task, dtype=np.float64))


class RandomisedNavigationEnv(NavigationEnv):
    """Our navigation dynamics on any task of the version's length: LLIRL's ``sample_task`` draws
    puddles without filtering, so a start or goal may lie in a puddle (the agent is then stuck,
    as in the LLIRL env). Only for domain randomisation and MAML's meta-training tasks."""

    def set_task(self, task) -> None:
        task = np.asarray(task, dtype=np.float64)
        if task.shape != (TASK_DIMS[self.version],) or not np.isfinite(task).all():
            raise ValueError(f"a Navigation-v{self.version} task is {TASK_DIMS[self.version]} finite "
                             f"numbers, got {task!r}")
        self._task = task.copy()  # no legality check: the one difference from NavigationEnv


def randomisation_env(env_name: str, env_kwargs: dict | None = None) -> gym.Env:
    """An env that takes every task :func:`sample_randomised_tasks` draws: for navigation a
    :class:`RandomisedNavigationEnv` under a TimeLimit of H (``env_kwargs``' ``max_episode_steps``,
    else 100), the other ``env_kwargs`` to the env; for MuJoCo :func:`make_env` (its tasks are in range)."""
    if family(env_name) != "navigation":
        return make_env(env_name, env_kwargs)
    kwargs = dict(env_kwargs or {})
    steps = kwargs.pop("max_episode_steps", HORIZON)
    version = gym.spec(get_preset(env_name).env_id).kwargs["version"]
    return TimeLimit(RandomisedNavigationEnv(version, **kwargs), max_episode_steps=steps)


def sample_randomised_tasks(env_name: str, n: int, rng: np.random.Generator,
                            legal_only: bool = False) -> np.ndarray:
    """n tasks (n, task_dim) of LLIRL's ``sample_task`` (module docstring): navigation every entry
    U[-0.5, 0.5], MuJoCo v_g ~ U[low, high] of the body. ``legal_only`` redraws a navigation task
    until our envs accept it (our task sequences' distribution), one task after another."""
    preset = get_preset(env_name)
    if preset.family != "navigation":
        body = BODIES[env_name]
        return rng.uniform(body.low, body.high, size=(n, 1))
    version = gym.spec(preset.env_id).kwargs["version"]
    dim = TASK_DIMS[version]
    if not legal_only:
        return rng.uniform(TASK_LOW, TASK_HIGH, size=(n, dim))
    out = np.empty((n, dim))
    for k in range(n):
        while True:
            out[k] = rng.uniform(TASK_LOW, TASK_HIGH, size=dim)
            try:
                validate_tasks(version, out[k : k + 1])
                break
            except ValueError:
                continue
    return out


def concat_batches(batches: list[Batch]) -> Batch:
    """Several batches of the same horizon as one, side by side (episodes in the given order)."""
    return Batch(*(np.concatenate([getattr(b, name) for b in batches], axis=1)
                   for name in ("obs", "actions", "rewards", "mask")),
                 np.concatenate([b.episode_returns for b in batches]))


def randomised_batch(policy: Policy, env: gym.Env, tasks: np.ndarray, rng: np.random.Generator) -> Batch:
    """One domain-randomised iteration's rollouts: episode b on ``tasks[b]`` (LLIRL's
    ``sampler.domain_randomization()`` gives every worker its own task, ``baselines.py``:119,
    ``sampler.py``:78-81), played as len(tasks) single-episode batches in order and joined."""
    batches = []
    for task in tasks:
        set_task(env, task)
        batches.append(sample_batch(policy, env, rng, 1))
    return concat_batches(batches)


# -- policies -----------------------------------------------------------------------------------
def dims(env: gym.Env) -> tuple[int, int]:
    """(obs_dim, act_dim) of ``env``."""
    return int(np.prod(env.observation_space.shape)), int(np.prod(env.action_space.shape))


def new_policy(env: gym.Env, rng: np.random.Generator, hidden: tuple[int, ...] = HIDDEN) -> GaussianPolicy:
    """The Gaussian MLP policy of the LLIRL baselines (2 x 200 by default, ``baselines.py``:51-54)."""
    return GaussianPolicy(*dims(env), rng, hidden=hidden)


def twin(policy: Policy) -> Policy:
    """A policy of the same architecture holding a copy of ``policy``'s parameters (LLIRL: a new
    policy, then ``load_state_dict``). Its own initial draw comes from a throwaway generator and is
    overwritten, so no run stream is touched."""
    scratch = np.random.default_rng(0)
    if isinstance(policy, LSTMPolicy):
        new = LSTMPolicy(policy.obs_dim, policy.act_dim, scratch, policy.seq_len, policy.embed_size,
                         policy.hidden_size, policy.dtype)
    else:
        new = GaussianPolicy(policy.sizes[0], policy.act_dim, scratch, hidden=policy.sizes[1:-1],
                             dtype=policy.dtype)
    new.copy_from(policy)
    return new


def obs_dim_of(policy: Policy) -> int:
    return policy.obs_dim if isinstance(policy, LSTMPolicy) else policy.sizes[0]


# -- learners -----------------------------------------------------------------------------------
class Learner(Protocol):
    """One update per iteration on that iteration's batch; its state (optimiser moments) lives
    with it, so a learner kept across tasks carries its state over."""

    policy: Policy

    def update(self, batch: Batch) -> None: ...

    def state_dict(self) -> dict[str, np.ndarray]: ...

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None: ...


class ReinforceLearner:
    """Navigation: REINFORCE (no baseline), gradient clipped to norm 1, SGD lr 0.02
    (``reinforce.py``:31-32, :66-71; ``navi_v*_baselines.sh``:3 ``--algorithm reinforce --opt sgd --lr 0.02``)."""

    def __init__(self, policy: Policy, lr: float = reinforce.LR):
        self.policy, self.lr = policy, lr

    def update(self, batch: Batch) -> None:
        reinforce.reinforce_update(self.policy, batch, self.lr)

    def state_dict(self) -> dict[str, np.ndarray]:
        return {}  # plain SGD keeps no state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        if state:
            raise ValueError(f"REINFORCE with SGD has no state; got {sorted(state)}")


class PPOLearner:
    """MuJoCo: PPO (5 epochs, clip 0.2, full batch) on normalised GAE(0.95, 1) advantages of the
    linear feature baseline refitted on each batch, gradient clipped to norm 1, Adam lr 1e-3. The
    optimiser and the baseline are made with the learner (``ppo.py``:19-22) and kept by it;
    ``*_baselines.sh``:2-3 ``--algorithm ppo --opt adam --lr 1e-3 --baseline linear``."""

    def __init__(self, policy: Policy, lr: float = ppo.LR):
        self.policy = policy
        self.adam = Adam(policy.params, np.zeros_like(policy.params), lr)
        self.baseline = LinearFeatureBaseline(obs_dim_of(policy))

    def update(self, batch: Batch) -> None:
        A = advantages(batch, self.baseline)  # fit, predict, GAE, normalise (ppo.py:28-34)
        ppo.ppo_update(lambda: self.policy.log_prob(batch.obs, batch.actions),
                       lambda w: self.policy.grad_log_prob_weighted(batch.obs, batch.actions, w),
                       self.adam, A, batch.mask)

    def state_dict(self) -> dict[str, np.ndarray]:
        return self.adam.state_dict()  # the baseline is refitted before every use

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        self.adam.load_state_dict(state)


def learner_for(env_family: str, policy: Policy) -> ReinforceLearner | PPOLearner:
    """The learner of a domain with the LLIRL settings: REINFORCE + SGD on "navigation", PPO +
    linear baseline + GAE + Adam on "locomotion" (MuJoCo); bound to ``policy``'s parameters."""
    if env_family == "navigation":
        return ReinforceLearner(policy)
    if env_family == "locomotion":
        return PPOLearner(policy)
    raise ValueError(f"unknown family {env_family!r}; expected 'navigation' or 'locomotion'")


# -- the task loop and the evaluation -----------------------------------------------------------
def train_on_task(policy: Policy, learner: Learner, env: gym.Env, iterations: int,
                  rng: np.random.Generator, task: int, on_iteration: OnIteration | None = None,
                  batch_size: int = BATCH_SIZE) -> np.ndarray:
    """``iterations`` iterations on the env's current task; returns the learning curve (I,).

    Each: B rollouts, their mean undiscounted return recorded, then one update
    (``policy_training.py``:89-92 ``inner_train``; ``baselines.py``:136-139, :239-242).
    """
    curve = np.empty(iterations)
    for k in range(iterations):
        batch = sample_batch(policy, env, rng, batch_size)
        curve[k] = batch.mean_return  # before the update
        learner.update(batch)
        if on_iteration is not None:
            on_iteration(task, k, float(curve[k]))
    return curve


class Evaluator:
    """p_i of the module docstring: the mean undiscounted return of 16 stochastic rollouts of a
    policy on task i, on an env of its own, the noise from :meth:`Streams.evaluation_rng` (i)."""

    def __init__(self, env_name: str, tasks: np.ndarray, streams: Streams, enabled: bool = True,
                 env_kwargs: dict | None = None, episodes: int = EVALUATION_EPISODES):
        self.tasks, self.streams, self.episodes = tasks, streams, episodes
        self.env = make_env(env_name, env_kwargs) if enabled else None

    def __call__(self, i: int, policy: Policy) -> float:
        """p_i of ``policy`` (NaN when evaluation is off)."""
        if self.env is None:
            return float("nan")
        set_task(self.env, self.tasks[i])
        return sample_batch(policy, self.env, self.streams.evaluation_rng(i), self.episodes).mean_return

    def final(self, policy_of_task: Callable[[int], Policy]) -> np.ndarray:
        """p_i(T) for every task i, with the policy the method holds for task i at the end."""
        return np.array([self(i, policy_of_task(i)) for i in range(len(self.tasks))])
