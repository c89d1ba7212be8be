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
from dgcrl_ref.pg.protocol import OnIteration, PGResult, Policy, new_policy
from dgcrl_ref.pg.sampler import BATCH_SIZE
from dgcrl_ref.pg.task_loop import TaskLoop

METHOD = "pg-naive"


class PGNaive(TaskLoop):
    """Naive (CA) on a task sequence, ``iterations`` per task (LLIRL: ``num_iter``)."""

    method = METHOD

    def __init__(self, env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
                 hidden: tuple[int, ...] = HIDDEN, **common):
        self.hidden = tuple(hidden)
        super().__init__(env_name, tasks, iterations, rng, **common)

    def make_policy(self, rng: np.random.Generator) -> Policy:
        return new_policy(self.env, rng, self.hidden)  # baselines.py:229-230

    def prepare(self) -> None:
        self.add_slot("policy", self.make_policy(self.streams.init))  # its learner: :231, once

    def start_task(self, i: int) -> str:
        return "policy"  # :235-242: the one policy goes on, nothing reset

    def policy_for(self, i: int) -> Policy:
        return self.policies["policy"]  # p_i(T): the one policy after the last task


def run(env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
        hidden: tuple[int, ...] = HIDDEN, batch_size: int = BATCH_SIZE,
        env_kwargs: dict | None = None, evaluate: bool = True,
        on_iteration: OnIteration | None = None) -> PGResult:
    """Naive (CA), uninterrupted (:class:`PGNaive`)."""
    return PGNaive(env_name, tasks, iterations, rng, hidden=hidden, batch_size=batch_size,
                   env_kwargs=env_kwargs, evaluate=evaluate, on_iteration=on_iteration).run()

