"""The paper's "Robust Policy" baseline (LLIRL ``baselines.py``:109-143).

1. Pre-training with domain randomisation: ``num_iter`` iterations, each 16 rollouts on 16
   tasks of their own, drawn from the environment's ``sample_task`` (no puddle filtering;
   :func:`~dgcrl_ref.pg.protocol.sample_randomised_tasks`), then one update of the domain's
   learner (``baselines.py``:118-122, a learner of its own, :113).
2. For every task in order: reload the pre-trained weights (:133) and fine-tune ``num_iter``
   iterations (:136-139). The fine-tuning learner is made once, before the task loop (:128), so
   its optimiser's state (Adam on MuJoCo) carries over from task to task while the weights are
   reset.

Metrics (:mod:`dgcrl_ref.pg.protocol`): p_i(i Delta) evaluates the policy fine-tuned on task i
right after its last update; p_i(T) evaluates the policy fine-tuned on the last task, on task i.

Draws: ``streams.init`` the pre-training policy's weights; ``streams.pretrain`` each
pre-training iteration's 16 tasks, then its 16 episodes' noise in task order; ``streams.train``
the fine-tuning rollouts. :func:`run_domain_randomised` is the same procedure for any policy
architecture (Adaptive runs it with the LSTM policy).
"""
from __future__ import annotations

from typing import Callable

import gymnasium as gym
import numpy as np

from dgcrl_ref.pg.gaussian import HIDDEN
from dgcrl_ref.pg.protocol import (PRETRAIN, Evaluator, OnIteration, PGResult, Policy, Streams,
                                   check_inputs, family, learner_for, make_env, new_policy,
                                   randomisation_env, randomised_batch, sample_randomised_tasks,
                                   set_task, train_on_task, twin)
from dgcrl_ref.pg.sampler import BATCH_SIZE

METHOD = "robust"


def pretrain_randomised(policy: Policy, env_name: str, iterations: int, rng: np.random.Generator,
                        batch_size: int = BATCH_SIZE, env_kwargs: dict | None = None,
                        legal_only: bool = False, on_iteration: OnIteration | None = None) -> np.ndarray:
    """Domain-randomised pre-training of ``policy`` in place; returns its curve (``rews_pre_robust``)."""
    env = randomisation_env(env_name, env_kwargs)
    learner = learner_for(family(env_name), policy)  # baselines.py:113 (Adaptive :150)
    curve = np.empty(iterations)
    for k in range(iterations):  # :118
        tasks = sample_randomised_tasks(env_name, batch_size, rng, legal_only)  # :119, one per rollout
        batch = randomised_batch(policy, env, tasks, rng)  # :120
        curve[k] = batch.mean_return  # :121, before the update
        learner.update(batch)  # :122
        if on_iteration is not None:
            on_iteration(PRETRAIN, k, float(curve[k]))
    return curve


def run_domain_randomised(method: str, env_name: str, tasks: np.ndarray, iterations: int,
                          rng: np.random.Generator,
                          make_policy: Callable[[gym.Env, np.random.Generator], Policy], *,
                          pretrain_iterations: int | None = None, batch_size: int = BATCH_SIZE,
                          env_kwargs: dict | None = None, legal_only: bool = False,
                          evaluate: bool = True, on_iteration: OnIteration | None = None) -> PGResult:
    """Pre-train with domain randomisation, then per task reload and fine-tune (module docstring);
    ``make_policy(env, rng)`` builds the pre-training policy. ``pretrain_iterations`` defaults
    to ``iterations`` (LLIRL uses ``num_iter`` for both)."""
    tasks = check_inputs(tasks, iterations)
    streams = Streams.from_rng(rng)
    env = make_env(env_name, env_kwargs)
    evaluator = Evaluator(env_name, tasks, streams, evaluate, env_kwargs)

    pretrained = make_policy(env, streams.init)  # baselines.py:111 (Adaptive :149)
    pretrain_curve = pretrain_randomised(
        pretrained, env_name, iterations if pretrain_iterations is None else pretrain_iterations,
        streams.pretrain, batch_size, env_kwargs, legal_only, on_iteration)

    policy = twin(pretrained)  # :126 (Adaptive :163)
    learner = learner_for(family(env_name), policy)  # :128 (Adaptive :164): once, state carried over
    curves, p_end = np.empty((len(tasks), iterations)), np.empty(len(tasks))
    for i, task in enumerate(tasks):  # :131
        policy.copy_from(pretrained)  # :133 (Adaptive :169), in place: the learner stays bound
        set_task(env, task)  # :134
        curves[i] = train_on_task(policy, learner, env, iterations, streams.train, i,
                                  on_iteration, batch_size)  # :136-139
        p_end[i] = evaluator(i, policy)
    p_final = evaluator.final(lambda i: policy)  # the policy fine-tuned on the last task
    return PGResult(method, curves, p_end, p_final, {"pretrain_curve": pretrain_curve})


def run(env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
        hidden: tuple[int, ...] = HIDDEN, pretrain_iterations: int | None = None,
        batch_size: int = BATCH_SIZE, env_kwargs: dict | None = None, legal_only: bool = False,
        evaluate: bool = True, on_iteration: OnIteration | None = None) -> PGResult:
    """Robust Policy with the Gaussian MLP policy (``hidden``, 2 x 200 by default)."""
    return run_domain_randomised(
        METHOD, env_name, tasks, iterations, rng, lambda env, g: new_policy(env, g, hidden),
        pretrain_iterations=pretrain_iterations, batch_size=batch_size, env_kwargs=env_kwargs,
        legal_only=legal_only, evaluate=evaluate, on_iteration=on_iteration)
