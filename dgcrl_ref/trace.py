"""The per-episode trace of every decision the curriculum makes (SPEC.md section 3, "Trace").

One array per field, shape (tasks, episodes) in ``results.npz`` and in every checkpoint; one
row per episode in ``progress.csv``. A reader of one task's rows can replay every decision of
Algorithm 1 by hand: ``thresholds`` and ``betas`` are the numbers the tests of line 11 compare
``learning_curves`` (r) against, ``rolled_back`` and ``added`` are their outcomes, and the next
row's ``horizons`` is the h they leave.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Field(NamedTuple):
    dtype: type
    fill: float | int | bool
    """Value before the episode ran (and where a field does not apply, e.g. no guide)."""
    doc: str


FIELDS: dict[str, Field] = {
    "learning_curves": Field(np.float64, np.nan,
                             "r: return of the noiseless evaluation rollout (line 10), the learning-curve point p_i"),
    "horizons": Field(np.int64, 0, "h: guide horizon at the episode's start (per-episode, paper: of its "
                      "two rollouts, lines 7-8, 10)"),
    "guide_index": Field(np.int64, -1, "position in the repository of the episode's guide (-1: no guide)"),
    "guide_length": Field(np.int64, 0, "L: length of that guide; the rollouts follow it for min(h, L) steps"),
    "thresholds": Field(np.float64, np.nan, "r_thr at the episode's start, the first test's (line 11)"),
    "betas": Field(np.float64, np.nan, "beta_t of the episode (SPEC.md section 3, the rollback factor)"),
    "rolled_back": Field(np.bool_, False, "the rollback test passed: h <- max(h - Delta_h, 0) (line 13)"),
    "added": Field(np.bool_, False, "a rollout joined the repository in the episode (line 12)"),
    "tests": Field(np.int64, 0, "tests of line 11 made in the episode (per-episode, paper: one, on the "
                   "evaluation rollout; released-code: one every 100 environment steps of the task)"),
    "passes": Field(np.int64, 0, "tests whose rollback test passed: h <- max(h - Delta_h, 0)"),
    "additions": Field(np.int64, 0, "rollouts that joined the repository in the episode (line 12)"),
    "repeats": Field(np.int64, 0, "released-code: adding tests passed by the guide's own full replay "
                     "(the released code stores that copy again; we keep one)"),
    "test_returns": Field(np.float64, np.nan, "R of the episode's last test rollout (NaN: no test)"),
    "train_returns": Field(np.float64, np.nan, "return of the training rollout (with exploration noise, line 8)"),
    "train_lengths": Field(np.int64, 0, "steps of the training rollout"),
    "eval_lengths": Field(np.int64, 0, "steps of the evaluation rollout"),
    "updates": Field(np.int64, 0, "TD3 updates made during the training rollout (line 9)"),
    "critic_loss": Field(np.float64, np.nan, "mean L_Q over the episode's updates (NaN: none)"),
    "actor_loss": Field(np.float64, np.nan, "mean L_pi over the episode's delayed actor steps (NaN: none)"),
    "q1_mean": Field(np.float64, np.nan, "mean over the episode's updates of the batch mean of Q1(s, a)"),
}
"""Every trace field: its type, its value before the episode, and what it holds."""


def tasks_guided(guide_index: np.ndarray) -> np.ndarray:
    """Per task (a row of ``guide_index``, shape (tasks, episodes)): did any episode follow a
    guide? A task the released loop's navigation gate leaves unguided has -1 throughout."""
    return (guide_index >= 0).any(axis=1)


def empty(*shape: int) -> dict[str, np.ndarray]:
    """Trace arrays of ``shape`` ((episodes,) for one task, (tasks, episodes) for a run)."""
    return {name: np.full(shape, f.fill, dtype=f.dtype) for name, f in FIELDS.items()}


class UpdateStats:
    """Running means of the losses that :meth:`Learner.update` returns over one episode."""

    def __init__(self):
        self.updates = self.actor_steps = 0
        self.critic_loss = self.actor_loss = self.q1_mean = 0.0

    def add(self, losses: dict[str, float]) -> None:
        self.updates += 1
        self.critic_loss += losses.get("critic_loss", np.nan)
        self.q1_mean += losses.get("q1_mean", np.nan)
        if "actor_loss" in losses:
            self.actor_steps += 1
            self.actor_loss += losses["actor_loss"]

    def means(self) -> dict[str, float | int]:
        per_update = (lambda total: total / self.updates) if self.updates else (lambda total: np.nan)
        return {"updates": self.updates, "critic_loss": per_update(self.critic_loss),
                "q1_mean": per_update(self.q1_mean),
                "actor_loss": self.actor_loss / self.actor_steps if self.actor_steps else np.nan}
