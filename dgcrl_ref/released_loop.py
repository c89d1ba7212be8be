"""The released code's loop: ``--curriculum released-code``, the default (SPEC.md section 3,
"The released code's loop").

How the authors' released code runs one task (XueYang0130/DGCRL, commit a8271aa,
``DGCRL/DGCRL/DGCRL/train/DG_train.py`` lines 156-254 and ``DGTD3.py``: ``js_train`` lines
369-463 for MuJoCo, ``js_train_navi`` lines 465-558 for navigation), as this module runs it::

    select the guide (every demonstration replayed in full); r_thr = its return    (lines 3-4)
    navigation: r_thr <= -25  ->  plain TD3 for the task, no guide
    h = len(guide) - Delta_h                                            (no floor: h < 0 is no guide)
    for each episode e = 1..E:
        for each step of the training rollout:                                   (lines 7-9)
            a = guide[p] (p += 1) while h > 0 and p < h, else the actor + exploration noise
            store the transition; one TD3 update
            every 100th step of the task, mid-episode, on the evaluation env:    (line 10)
                R = return of the test rollout (guide for h steps, then the deterministic actor)
                if round(R) >= round(r_thr) * beta_e:                            (line 11)
                    h <- max(h - Delta_h, 0)                                     (line 13)
                    if round(R) >= round(r_thr):                                 (line 12)
                        navigation: if the rollout is shorter than H (it reached the goal):
                            it joins and becomes the guide, r_thr <- R, and h <- its length
                            if it is shorter than the old guide, else the rolled-back h
                        locomotion: r_thr <- R if the rolled-back h is <= 0; the rollout joins
                            and becomes the guide with h <- its full length
        the learning-curve point: the test rollout's return with the guide and h at the episode's end

``round`` is 4 decimals (:func:`dgcrl_ref.schedule.round4`); beta_e uses the 1-based episode e.
The training rollout goes on with a new guide and h from its pointer p, as the code's does.
Where the code would store the guide's own full replay again (a deterministic env replays a
full-length guide exactly), the repository keeps the one copy and the trace counts a repeat:
the guide, h and r_thr come out as the code's, the repository without duplicates.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from dgcrl_ref import schedule, trace
from dgcrl_ref.curriculum import CurriculumConfig, TaskRecord, reset_learner, store_and_update, training_episode
from dgcrl_ref.repository import Repository
from dgcrl_ref.rollout import episode_ends, horizon, run_episode

TEST_EVERY = 100
"""Environment steps of the task between two tests (DGTD3.py lines 409 and 498,
``global_step % 100 == 0``; DG_train.py sets ``global_step = 0`` at each task)."""
TEST_COLUMNS = ("task", "episode", "test_returns", "thresholds", "betas", "horizons", "guide_length",
                "test_lengths", "passed", "joined")
"""One test's row: where it was made, R, r_thr, beta_e, h and the guide's length before it, the
test rollout's length, and what it decided (SPEC.md section 6, "Cross-checking a curriculum")."""
NAVIGATION_GATE = -25.0
"""Navigation tasks whose selected r_thr is not above this train plain TD3 without a guide
(DG_train.py, the navigation block: ``if disc_ret_thres > -25``)."""


@dataclass
class Guide:
    """The guide of the task as the loop changes it: its actions, repository index, h and r_thr."""

    actions: np.ndarray
    index: int
    h: int
    r_thr: float


def learn_task(i: int, env, eval_env, learner, buffer, repository: Repository,
               config: CurriculumConfig, rng: np.random.Generator,
               on_episode: Callable[[int, dict], None] | None = None,
               on_test: Callable[[dict], None] | None = None,
               guided_before: bool = False) -> TaskRecord:
    """Task M_i as the released code runs it (module docstring); ``eval_env`` holds the same
    task as ``env`` and takes every test and learning-curve rollout, so that a test in the
    middle of an episode leaves the training rollout where it was. ``on_test`` is told each
    test's row (:data:`TEST_COLUMNS`), as ``crosscheck curriculum --curriculum released-code``
    reads them. ``guided_before``: whether an earlier task of the sequence was guided, which
    sets the noise of a gated task (:func:`_plain_td3_task`)."""
    reset_learner(learner, buffer, config.reset)                      # (reset strategy)
    selection = repository.select(env, learner.act)                  # 3-4: guide and r_thr
    r_thr = selection.threshold
    if config.branch == "navigation" and config.navigation_gate and not r_thr > NAVIGATION_GATE:
        return _plain_td3_task(env, eval_env, learner, buffer, config, rng, r_thr, on_episode,
                               guided_before)
    actions = repository[selection.index].actions
    guide = Guide(actions, selection.index, len(actions) - config.delta_h, r_thr)  # 5
    E, H = config.episodes, horizon(env)
    rows, steps_of_task = trace.empty(E), 0
    for e in range(E):
        sigma = config.sigma(e)
        row = {"horizons": guide.h, "guide_index": guide.index, "guide_length": len(guide.actions),
               "thresholds": guide.r_thr, "tests": 0, "passes": 0, "additions": 0, "repeats": 0,
               "betas": schedule.beta(e + 1, E, guide.r_thr, config.beta_schedule)}
        stats = trace.UpdateStats()
        on_step = store_and_update(learner, buffer, rng, config.batch_size, stats)
        obs, _ = env.reset()
        pointer = steps = 0
        train_rewards = []
        while True:                                                   # 7-9: one training rollout
            steps_of_task += 1
            if guide.h > 0 and pointer < guide.h:
                action = np.asarray(guide.actions[pointer], dtype=np.float64)
                pointer += 1
            else:
                action = np.asarray(learner.act(obs, noise_std=sigma), dtype=np.float64)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            on_step(obs, action, float(reward), next_obs, bool(terminated))
            train_rewards.append(float(reward))
            obs, steps = next_obs, steps + 1
            if steps_of_task % TEST_EVERY == 0:
                _test(guide, eval_env, learner, repository, config, i, e, H, row, on_test)
            if truncated or episode_ends(steps, bool(terminated), H):
                break
        curve = run_episode(eval_env, learner.act, guide.actions, guide.h)  # the curve point
        row.update(stats.means(), learning_curves=curve.ret, train_lengths=steps,
                   train_returns=float(np.sum(train_rewards)), eval_lengths=len(curve.actions),
                   rolled_back=row["passes"] > 0, added=row["additions"] > 0)
        _record(rows, e, row, on_episode)
    return TaskRecord(rows, float(r_thr))


def _test(guide: Guide, eval_env, learner, repository: Repository, config: CurriculumConfig,
          i: int, e: int, H: int, row: dict, on_test: Callable[[dict], None] | None = None) -> None:
    """One test (lines 10-13 as the released code makes them), updating ``guide`` and ``row``."""
    test = run_episode(eval_env, learner.act, guide.actions, guide.h)   # 10: the test rollout
    beta_e = schedule.beta(e + 1, config.episodes, guide.r_thr, config.beta_schedule)
    outcome = schedule.released_test(config.branch, test.ret, guide.r_thr, guide.h, beta_e,  # 11-13
                                     config.delta_h, len(test.actions), len(guide.actions), H)
    row.update(tests=row["tests"] + 1, passes=row["passes"] + outcome.passed,
               test_returns=test.ret, betas=beta_e)
    if on_test is not None:
        on_test(dict(zip(TEST_COLUMNS, (i, e, test.ret, guide.r_thr, beta_e, guide.h, len(guide.actions),
                                        len(test.actions), outcome.passed, outcome.joins))))
    if outcome.joins:                                                 # 12: add the demonstration
        new = test.actions
        if new.shape == guide.actions.shape and np.array_equal(new, guide.actions):
            row["repeats"] += 1
        else:
            repository.add(new, "task", i, e, test.ret)
            guide.actions, guide.index = new, len(repository) - 1
            row["additions"] += 1
    guide.h, guide.r_thr = outcome.h, outcome.threshold


def _plain_td3_task(env, eval_env, learner, buffer, config: CurriculumConfig,
                    rng: np.random.Generator, r_thr: float,
                    on_episode: Callable[[int, dict], None] | None, guided_before: bool) -> TaskRecord:
    """A navigation task below :data:`NAVIGATION_GATE`: TD3 alone for E episodes (DGTD3.py
    ``train``), with the noise the code's agent holds: ``js_train_navi`` sets it along its
    schedule and leaves its value after the last episode, so after a guided task it is that
    value, and before any its initial sigma (DGTD3's ``action_noise`` argument, table A.1's);
    ``config.gated_noise == "initial"`` keeps the initial sigma after a guided task too (a
    diagnostic). Curve points from the deterministic actor on ``eval_env``."""
    E = config.episodes
    sigma = config.gated_sigma(guided_before)
    rows = trace.empty(E)
    for e in range(E):
        stats = trace.UpdateStats()
        train = training_episode(env, learner, buffer, rng, config.batch_size, sigma, stats=stats)
        curve = run_episode(eval_env, learner.act)
        row = {**stats.means(), "learning_curves": curve.ret, "train_returns": train.ret,
               "train_lengths": len(train.actions), "eval_lengths": len(curve.actions)}
        _record(rows, e, row, on_episode)
    return TaskRecord(rows, float(r_thr))


def _record(rows: dict[str, np.ndarray], e: int, row: dict,
            on_episode: Callable[[int, dict], None] | None) -> None:
    for name, value in row.items():
        rows[name][e] = value
    if on_episode is not None:
        on_episode(e, {name: rows[name][e] for name in rows})
