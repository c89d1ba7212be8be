"""Replays recorded once and scored on many tasks, where the task enters only the reward.

On the locomotion tasks v_g changes the reward and nothing else: the dynamics, the observation
(v_g is not observed) and termination ignore it. A demonstration replayed with a fixed
continuation policy therefore runs the same states on every task, and its return on task g is

    R_k(g) = sum_{t < L_k} r(v_t^k, g),    r(v, g) = alive_bonus - error_weight |v - g|,

with v_t^k the x velocity of step t of replay k and L_k its length, both recorded once. Wherever
one policy meets many tasks (ITR and ETR, a set's quality, the final evaluation p_i(T) over all
tasks) each demonstration is rolled out once instead of once per task; the returns are the
same to the bit (``tests/test_task_free.py``), because r is computed with the same IEEE
operations as ``step`` and summed by :func:`~dgcrl_ref.rollout.episode_return`.

An env qualifies when its base env names the info entry (``REWARD_INFO``) that, with the task,
gives the reward through ``task_rewards(values, task)``, and every wrapper is one of
:data:`~dgcrl_ref.rollout.PASSIVE_WRAPPERS` (a wrapper that changed rewards would be bypassed).
The navigation envs do not: their puddles block moves and their goal ends episodes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dgcrl_ref.repository import Repository, Selection
from dgcrl_ref.rollout import Policy, episode_return, only_passive_wrappers, run_episode


def reusable(env) -> bool:
    """Whether one recorded replay per demonstration may stand in for one replay per task."""
    base = env.unwrapped
    return hasattr(base, "REWARD_INFO") and hasattr(base, "task_rewards") and only_passive_wrappers(env)


@dataclass(frozen=True)
class RecordedReplays:
    """Each demonstration's replay, recorded once: the reward's info entry at every step."""

    values: tuple[np.ndarray, ...]
    """v_t^k for t < L_k, one array per demonstration, in repository order."""

    def returns(self, env, task) -> np.ndarray:
        """R_k(task) of every demonstration, as replaying it on ``task`` would give."""
        base = env.unwrapped
        return np.array([episode_return(base.task_rewards(v, task)) for v in self.values])

    def select(self, env, task) -> Selection:
        """The guide of ``task``, as :meth:`Repository.select` picks it there."""
        return Selection.best_of(self.returns(env, task))


def record(env, repository: Repository, continuation: Policy) -> RecordedReplays:
    """Replay every demonstration once (its actions, then ``continuation``) on ``env``, whose
    current task does not matter (:func:`reusable`)."""
    if not reusable(env):
        raise ValueError(f"{env}: its dynamics may depend on the task; replay on each task instead")
    key = env.unwrapped.REWARD_INFO
    return RecordedReplays(tuple(run_episode(env, continuation, d.actions, d.length, info_key=key).info
                                 for d in repository))


def policy_returns(env, policy: Policy, tasks) -> np.ndarray:
    """The return of ``policy`` alone on each task: one recorded episode where the env allows
    it (:func:`reusable`), else one episode per task. Leaves the env on the last task."""
    if reusable(env):
        recorded = RecordedReplays((run_episode(env, policy, info_key=env.unwrapped.REWARD_INFO).info,))
        return np.array([recorded.returns(env, task)[0] for task in tasks])
    returns = []
    for task in tasks:
        env.unwrapped.set_task(task)
        returns.append(run_episode(env, policy).ret)
    return np.array(returns)


def select_on_tasks(env, repository: Repository, continuation: Policy, tasks) -> list[Selection]:
    """The guide of each task: one recorded replay per demonstration where the env allows it
    (:func:`reusable`), else every demonstration replayed on every task. Leaves the env on the
    last task."""
    recorded = record(env, repository, continuation) if reusable(env) else None
    selections = []
    for task in tasks:
        env.unwrapped.set_task(task)
        selections.append(recorded.select(env, task) if recorded else repository.select(env, continuation))
    return selections
