"""The paper's "MAML" baseline (LLIRL ``baselines.py``:182-223), on :func:`dgcrl_ref.pg.maml.meta_train`.

1. Meta-training, ``num_iter`` meta-iterations (:193-202): each draws 16 tasks from the
   environment's ``sample_task`` (no puddle filtering), per task 16 rollouts, one inner
   policy-gradient step, 16 more rollouts, and one second-order PPO outer step over all 16 tasks
   (:mod:`dgcrl_ref.pg.maml` gives the details, and that the LLIRL sampler draws the
   "post-adaptation" rollouts with the meta-parameters: ``adapted_rollouts=False``, the default).
   Navigation: fast lr = outer lr = 0.02, SGD, no baseline; MuJoCo: 1e-3, Adam, the linear
   baseline (``MetaLearner(fast_lr=args.lr, opt=args.opt, lr=args.lr, baseline=args.baseline)``,
   :189-190, with the ``*_baselines.sh`` arguments).
2. For every task in order: reload the meta-policy (:214) and fine-tune ``num_iter`` iterations
   with the domain's learner (REINFORCE or PPO, :217-220), made once before the task loop (:208).

Metrics (:mod:`dgcrl_ref.pg.protocol`): p_i(i Delta) evaluates the policy fine-tuned on task i
right after its last update; p_i(T) evaluates the policy fine-tuned on the last task, on task i.

Draws: ``streams.init`` the meta-policy's weights, ``streams.pretrain`` meta-training (tasks and
rollouts, in :func:`~dgcrl_ref.pg.maml.meta_train`'s order), ``streams.train`` the fine-tuning.
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.pg import maml
from dgcrl_ref.pg.baseline import LinearFeatureBaseline
from dgcrl_ref.pg.gaussian import HIDDEN
from dgcrl_ref.pg.protocol import (PRETRAIN, OnIteration, PGResult, Policy, dims, new_policy,
                                   randomisation_env, sample_randomised_tasks, twin)
from dgcrl_ref.pg.sampler import BATCH_SIZE
from dgcrl_ref.pg.task_loop import TaskLoop

METHOD = "maml"


class MAML(TaskLoop):
    """MAML: meta-train (``meta_iterations``, default ``iterations``: LLIRL's one ``num_iter``),
    then per task reload the meta-policy and fine-tune. ``on_iteration`` gets each meta-iteration
    as task :data:`~dgcrl_ref.pg.protocol.PRETRAIN` with its pre-adaptation mean return."""

    method = METHOD

    def __init__(self, env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
                 hidden: tuple[int, ...] = HIDDEN, meta_iterations: int | None = None,
                 meta_batch: int = maml.META_BATCH, adapted_rollouts: bool = maml.ADAPTED_ROLLOUTS,
                 legal_only: bool = False, **common):
        self.hidden = tuple(hidden)
        self.meta_iterations = iterations if meta_iterations is None else meta_iterations
        self.meta_batch, self.adapted_rollouts, self.legal_only = meta_batch, adapted_rollouts, legal_only
        super().__init__(env_name, tasks, iterations, rng, **common)

    def make_policy(self, rng: np.random.Generator) -> Policy:
        return new_policy(self.env, rng, self.hidden)  # baselines.py:184-185

    def empty_extras(self) -> dict[str, np.ndarray]:
        return {"meta_returns": np.full((2, self.meta_iterations), np.nan)}

    def prepare(self) -> None:
        meta_policy = self.add_slot("meta", self.make_policy(self.streams.init), learner=False)
        navigation = self.family == "navigation"
        lr = maml.FAST_LR if navigation else maml.FAST_LR_MUJOCO  # fast_lr = lr = args.lr (:189-190)
        report = None if self.on_iteration is None else (
            lambda k, record: self.on_iteration(PRETRAIN, k, float(record.pre_return)))
        meta = maml.meta_train(
            meta_policy, randomisation_env(self.env_name, self.env_kwargs),
            lambda g, k: sample_randomised_tasks(self.env_name, k, g, self.legal_only),  # :194 sample_task
            self.streams.pretrain, self.meta_iterations,
            fast_lr=lr, opt=maml.OPT if navigation else maml.OPT_MUJOCO, lr=lr,
            baseline=None if navigation else LinearFeatureBaseline(dims(self.env)[0]),
            meta_batch=self.meta_batch, batch_size=self.batch_size,
            adapted_rollouts=self.adapted_rollouts, callback=report)
        self.extras["meta_returns"] = meta.returns
        self.add_slot("tuned", twin(meta_policy))  # :206, :208: its learner made once, state carried over

    def start_task(self, i: int) -> str:
        self.policies["tuned"].copy_from(self.policies["meta"])  # :214
        return "tuned"

    def policy_for(self, i: int) -> Policy:
        return self.policies["tuned"]  # p_i(T): the policy fine-tuned on the last task


def run(env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
        hidden: tuple[int, ...] = HIDDEN, meta_iterations: int | None = None,
        meta_batch: int = maml.META_BATCH, batch_size: int = BATCH_SIZE,
        adapted_rollouts: bool = maml.ADAPTED_ROLLOUTS, env_kwargs: dict | None = None,
        legal_only: bool = False, evaluate: bool = True,
        on_iteration: OnIteration | None = None) -> PGResult:
    """MAML, uninterrupted (:class:`MAML`)."""
    return MAML(env_name, tasks, iterations, rng, hidden=hidden, meta_iterations=meta_iterations,
                meta_batch=meta_batch, adapted_rollouts=adapted_rollouts, legal_only=legal_only,
                batch_size=batch_size, env_kwargs=env_kwargs, evaluate=evaluate,
                on_iteration=on_iteration).run()
