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
from dgcrl_ref.pg.protocol import (PRETRAIN, Evaluator, OnIteration, PGResult, Streams, check_inputs,
                                   dims, family, learner_for, make_env, new_policy, randomisation_env,
                                   sample_randomised_tasks, set_task, train_on_task, twin)
from dgcrl_ref.pg.sampler import BATCH_SIZE

METHOD = "maml"


def run(env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
        hidden: tuple[int, ...] = HIDDEN, meta_iterations: int | None = None,
        meta_batch: int = maml.META_BATCH, batch_size: int = BATCH_SIZE,
        adapted_rollouts: bool = maml.ADAPTED_ROLLOUTS, env_kwargs: dict | None = None,
        legal_only: bool = False, evaluate: bool = True,
        on_iteration: OnIteration | None = None) -> PGResult:
    """MAML: meta-train (``meta_iterations``, default ``iterations``: LLIRL's one ``num_iter``),
    then per task reload the meta-policy and fine-tune. ``on_iteration`` gets each meta-iteration
    as task :data:`~dgcrl_ref.pg.protocol.PRETRAIN` with its pre-adaptation mean return."""
    tasks = check_inputs(tasks, iterations)
    streams = Streams.from_rng(rng)
    env = make_env(env_name, env_kwargs)
    evaluator = Evaluator(env_name, tasks, streams, evaluate, env_kwargs)
    navigation = family(env_name) == "navigation"

    meta_policy = new_policy(env, streams.init, hidden)  # baselines.py:184-185
    lr = maml.FAST_LR if navigation else maml.FAST_LR_MUJOCO  # fast_lr = lr = args.lr (:189-190)
    report = None if on_iteration is None else (
        lambda k, record: on_iteration(PRETRAIN, k, float(record.pre_return)))
    meta = maml.meta_train(
        meta_policy, randomisation_env(env_name, env_kwargs),
        lambda g, k: sample_randomised_tasks(env_name, k, g, legal_only),  # :194 sample_task
        streams.pretrain, iterations if meta_iterations is None else meta_iterations,
        fast_lr=lr, opt=maml.OPT if navigation else maml.OPT_MUJOCO, lr=lr,
        baseline=None if navigation else LinearFeatureBaseline(dims(env)[0]),
        meta_batch=meta_batch, batch_size=batch_size, adapted_rollouts=adapted_rollouts,
        callback=report)

    policy = twin(meta_policy)  # :206
    learner = learner_for(family(env_name), policy)  # :208, once, state carried over
    curves, p_end = np.empty((len(tasks), iterations)), np.empty(len(tasks))
    for i, task in enumerate(tasks):  # :211
        policy.copy_from(meta_policy)  # :214
        set_task(env, task)  # :215
        curves[i] = train_on_task(policy, learner, env, iterations, streams.train, i,
                                  on_iteration, batch_size)  # :217-220
        p_end[i] = evaluator(i, policy)
    p_final = evaluator.final(lambda i: policy)  # the policy fine-tuned on the last task
    return PGResult(METHOD, curves, p_end, p_final, {"meta_returns": meta.returns})
