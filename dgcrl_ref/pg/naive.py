"""The paper's "Naive" baseline: LLIRL's CA ("continuous adaptation", ``baselines.py``:227-243).

One policy and one learner, made once, fine-tuned on tasks 1..N in order; nothing is ever reset:
the policy that ends task i is where task i+1 starts, and the optimiser's state (Adam's moments
on MuJoCo) carries over too. Not our TD3 ``naive`` method: this one is the policy-gradient learner
of the LLIRL code (REINFORCE on navigation, PPO on MuJoCo; :func:`~dgcrl_ref.pg.protocol.learner_for`).

Metrics (:mod:`dgcrl_ref.pg.protocol`): p_i(i Delta) evaluates the one policy right after task i,
p_i(T) evaluates the same policy after the last task, on task i.
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.pg.gaussian import HIDDEN
from dgcrl_ref.pg.protocol import (Evaluator, OnIteration, PGResult, Streams, check_inputs, family,
                                   learner_for, make_env, new_policy, set_task, train_on_task)
from dgcrl_ref.pg.sampler import BATCH_SIZE

METHOD = "pg-naive"


def run_pg_naive(env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
                 hidden: tuple[int, ...] = HIDDEN, batch_size: int = BATCH_SIZE,
                 env_kwargs: dict | None = None, evaluate: bool = True,
                 on_iteration: OnIteration | None = None) -> PGResult:
    """Naive (CA) on ``tasks`` (N, task_dim), ``iterations`` per task (LLIRL: ``num_iter``)."""
    tasks = check_inputs(tasks, iterations)
    streams = Streams.from_rng(rng)
    env = make_env(env_name, env_kwargs)
    evaluator = Evaluator(env_name, tasks, streams, evaluate, env_kwargs)

    policy = new_policy(env, streams.init, hidden)  # baselines.py:229-230
    learner = learner_for(family(env_name), policy)  # :231, once for the whole sequence

    curves, p_end = np.empty((len(tasks), iterations)), np.empty(len(tasks))
    for i, task in enumerate(tasks):  # :235
        set_task(env, task)  # :237
        curves[i] = train_on_task(policy, learner, env, iterations, streams.train, i,
                                  on_iteration, batch_size)  # :239-242
        p_end[i] = evaluator(i, policy)
    p_final = evaluator.final(lambda i: policy)
    return PGResult(METHOD, curves, p_end, p_final)


run = run_pg_naive
"""The name every method module has (``robust.run``, ``maml_method.run``, ...)."""
