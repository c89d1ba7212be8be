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
the fine-tuning rollouts. :class:`DomainRandomised` is the same procedure for any policy
architecture (Adaptive runs it with the LSTM policy).
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.pg.gaussian import HIDDEN
from dgcrl_ref.pg.protocol import (PRETRAIN, OnIteration, PGResult, Policy, family, learner_for,
                                   new_policy, randomisation_env, randomised_batch,
                                   sample_randomised_tasks, twin)
from dgcrl_ref.pg.sampler import BATCH_SIZE
from dgcrl_ref.pg.task_loop import TaskLoop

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


class DomainRandomised(TaskLoop):
    """Pre-train with domain randomisation, then per task reload and fine-tune (module docstring);
    a subclass gives the policy (:meth:`make_policy`). ``pretrain_iterations`` defaults to
    ``iterations`` (LLIRL uses ``num_iter`` for both); ``legal_only`` draws the pre-training tasks
    from our envs' distribution instead of LLIRL's."""

    def __init__(self, env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
                 pretrain_iterations: int | None = None, legal_only: bool = False, **common):
        self.pretrain_iterations = iterations if pretrain_iterations is None else pretrain_iterations
        self.legal_only = legal_only
        super().__init__(env_name, tasks, iterations, rng, **common)

    def empty_extras(self) -> dict[str, np.ndarray]:
        return {"pretrain_curve": np.full(self.pretrain_iterations, np.nan)}

    def prepare(self) -> None:
        pretrained = self.add_slot("pretrained", self.make_policy(self.streams.init),
                                   learner=False)  # baselines.py:111 (Adaptive :149)
        self.extras["pretrain_curve"] = pretrain_randomised(
            pretrained, self.env_name, self.pretrain_iterations, self.streams.pretrain,
            self.batch_size, self.env_kwargs, self.legal_only, self.on_iteration)
        # :126, :128 (Adaptive :163-164): the fine-tuned copy and its learner, made once
        self.add_slot("tuned", twin(pretrained))

    def start_task(self, i: int) -> str:
        self.policies["tuned"].copy_from(self.policies["pretrained"])  # :133 (Adaptive :169), in place
        return "tuned"

    def policy_for(self, i: int) -> Policy:
        return self.policies["tuned"]  # p_i(T): the policy fine-tuned on the last task


class Robust(DomainRandomised):
    """Robust Policy with the Gaussian MLP policy (``hidden``, 2 x 200 by default)."""

    method = METHOD

    def __init__(self, env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
                 hidden: tuple[int, ...] = HIDDEN, **settings):
        self.hidden = tuple(hidden)
        super().__init__(env_name, tasks, iterations, rng, **settings)

    def make_policy(self, rng: np.random.Generator) -> Policy:
        return new_policy(self.env, rng, self.hidden)


def run(env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
        hidden: tuple[int, ...] = HIDDEN, pretrain_iterations: int | None = None,
        batch_size: int = BATCH_SIZE, env_kwargs: dict | None = None, legal_only: bool = False,
        evaluate: bool = True, on_iteration: OnIteration | None = None) -> PGResult:
    """Robust Policy, uninterrupted (:class:`Robust`)."""
    return Robust(env_name, tasks, iterations, rng, hidden=hidden,
                  pretrain_iterations=pretrain_iterations, batch_size=batch_size,
                  env_kwargs=env_kwargs, legal_only=legal_only, evaluate=evaluate,
                  on_iteration=on_iteration).run()
