"""DGCRL's curriculum, written to mirror the paper's Algorithm 1 line by line.

Algorithm 1's lines: 1 input; 2 for each task; 3 select the best demonstration; 4 set its return
as r_thr; 5 h = H; 6 while h >= 0; 7 mixed policy; 8 roll out; 9 train; 10 evaluate from one
rollout; 11 if r > r_thr; 12 add the demonstration; 13 h <- h - Delta_h. The comments below
carry these numbers. Three readings of lines 5-13 (SPEC.md section 3, "Three readings"):

- ``released-code`` (default): the released code's loop, tests every 100 environment steps on
  a separate evaluation environment; :mod:`dgcrl_ref.released_loop`.
- ``per-episode``: the released code's two tests, made once per episode on the learning-curve
  rollout (this module): h starts at the guide's length; the beta-softened rollback test
  r >= beta_t r_thr (h <- max(h - Delta_h, 0)) and the strict test r > r_thr for adding, which
  also makes the rollout the guide and its return r_thr. Runs made before 2026-12-19 that
  record ``released-code`` ran this reading (:func:`dgcrl_ref.config.stored_curriculum`).
- ``paper``: Algorithm 1 with the paper's text on beta (the printed line 11 has none; ``beta_schedule
  "one"`` gives it as printed): h starts at H; one test
  r > beta_t r_thr guards adding the rollout and then h <- max(h - Delta_h, 0); the guide and
  r_thr stay fixed for the task.

The per-episode and paper readings run the task's E episodes (table A.1's budget) in place of
``while h >= 0``: once h is 0 the mixed policy is TD3 alone, and line 11 keeps adding the
rollouts that pass it.

The loop sees a Gymnasium environment with ``set_task``, a :class:`~dgcrl_ref.learner.Learner`,
a replay buffer and a :class:`~dgcrl_ref.repository.Repository`; it does not know which backend
or environment they are. With ``use_demonstrations=False`` the same loop is the Naive
(``reset="none"``) and Reference (``reset="both"``) baselines: no guide, h = 0.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from dgcrl_ref import schedule, task_free, trace
from dgcrl_ref.repository import Repository
from dgcrl_ref.rollout import Episode, horizon, run_episode

RESETS = ("both", "actor", "critic", "none")
CURRICULA = ("released-code", "per-episode", "paper")
"""The three readings of Algorithm 1 (module docstring)."""
BRANCHES = ("navigation", "locomotion")
"""The two branches of the released code's loop (:mod:`dgcrl_ref.released_loop`)."""
GATED_NOISES = ("carried", "initial")
"""How a gated navigation task explores: "carried", with the noise the released code's agent
carries out of the last guided task (its schedule's last value; SPEC.md section 3, "Gated
navigation tasks"), or "initial", with table A.1's sigma throughout, as the reference does (a
diagnostic of what the carried noise costs)."""


@dataclass(frozen=True)
class CurriculumConfig:
    """What the curriculum needs to know about one experiment (SPEC.md sections 2 and 3)."""

    episodes: int
    """E: episodes per task (table A.1: 100 navigation, 200 hopper, 500 ant / half-cheetah)."""
    delta_h: int
    """Delta_h: steps the guide horizon rolls back after a good episode (table A.1)."""
    batch_size: int
    """TD3 minibatch; updates start once the buffer holds one batch (released code)."""
    exploration_noise: float
    """sigma of the Gaussian exploration noise (table A.1), in the units :attr:`noise_unit` converts."""
    noise_schedule: str = "constant"
    """"constant" (table A.1) or "schedule" (0.08 to 0.01, released navigation code)."""
    beta_schedule: str = "paper"
    """"paper" (1.3 / 0.7 to 1 at 75%), "fixed" (1.2, released navigation code) or "one"."""
    reset: str = "both"
    """Learner reset at each new task: "both" (paper), "actor", "critic" or "none"."""
    use_demonstrations: bool = True
    """False runs the same loop without any guide or repository (Naive, Reference)."""
    curriculum: str = "released-code"
    """The reading of Algorithm 1: "released-code", "per-episode" or "paper" (module docstring)."""
    branch: str = "navigation"
    """Which branch of the released code's loop runs (``released-code`` only): "navigation"
    (DGTD3.py ``js_train_navi``) or "locomotion" (``js_train``), from the env's preset."""
    navigation_gate: bool = True
    """Whether the released code's loop trains a navigation task whose r_thr is not above -25 with
    plain TD3 (``released-code`` on navigation only; :data:`dgcrl_ref.released_loop.NAVIGATION_GATE`)."""
    gated_noise: str = "carried"
    """The exploration noise of a gated task after a guided one: "carried" (the released code's)
    or "initial" (:data:`GATED_NOISES`)."""
    noise_unit: float = 1.0
    """The factor that turns the noise values above into fractions of the action bound: 1 when
    they are fractions already (``--noise-scale bound``), 1 / max_action when they are absolute
    (``absolute``, the released code's; :func:`dgcrl_ref.learner.noise_unit`)."""

    def __post_init__(self) -> None:
        if self.episodes <= 0 or self.batch_size <= 0 or self.delta_h < 0:
            raise ValueError("episodes and batch_size must be positive and delta_h non-negative")
        if self.reset not in RESETS:
            raise ValueError(f"unknown reset strategy {self.reset!r}; choose from {RESETS}")
        if self.curriculum not in CURRICULA:
            raise ValueError(f"unknown curriculum {self.curriculum!r}; choose from {CURRICULA}")
        if self.branch not in BRANCHES:
            raise ValueError(f"unknown branch {self.branch!r}; choose from {BRANCHES}")
        if self.gated_noise not in GATED_NOISES:
            raise ValueError(f"unknown gated noise {self.gated_noise!r}; choose from {GATED_NOISES}")
        schedule.beta(0, self.episodes, -1.0, self.beta_schedule)  # validates the names
        schedule.exploration_noise(0, self.episodes, self.exploration_noise, self.noise_schedule)
        if not self.noise_unit > 0:
            raise ValueError(f"noise_unit must be positive, got {self.noise_unit}")

    def sigma(self, episode: int) -> float:
        """The exploration std of 0-based ``episode``, as a fraction of the action bound (what
        :meth:`~dgcrl_ref.learner.Learner.act` takes)."""
        return self.noise_unit * schedule.exploration_noise(
            episode, self.episodes, self.exploration_noise, self.noise_schedule)

    def initial_sigma(self) -> float:
        """The exploration std the released code's agent is made with (DGTD3's ``action_noise``:
        table A.1's sigma, whatever the schedule), as a fraction of the action bound."""
        return self.noise_unit * self.exploration_noise

    def gated_sigma(self, guided_before: bool) -> float:
        """The exploration std of a gated navigation task (:mod:`dgcrl_ref.released_loop`): the
        initial sigma until a task of the sequence has been guided, then the one the agent carries
        out of it, unless ``gated_noise`` is "initial"."""
        carried = guided_before and self.gated_noise == "carried"
        return self.sigma_after_task() if carried else self.initial_sigma()

    def sigma_after_task(self) -> float:
        """The exploration std the released code's agent carries out of a task (its schedule's
        value after the last episode), as a fraction of the action bound."""
        return self.noise_unit * schedule.noise_after_task(
            self.episodes, self.exploration_noise, self.noise_schedule)


@dataclass
class TaskRecord:
    """What happened on one task."""

    trace: dict[str, np.ndarray]
    """Per-episode trace, shape (E,) per field of :data:`dgcrl_ref.trace.FIELDS`."""
    initial_threshold: float
    """r_thr right after guide selection (nan without demonstrations)."""

    @property
    def curve(self) -> np.ndarray:
        """p_i per episode: the return of the noiseless evaluation rollout (line 10)."""
        return self.trace["learning_curves"]

    @property
    def horizons(self) -> np.ndarray:
        """Guide horizon h of each episode's rollouts (lines 7-8)."""
        return self.trace["horizons"]

    @property
    def added(self) -> int:
        """Demonstrations this task added to the repository (line 12)."""
        return int(self.trace["added"].sum())


def reset_learner(learner, buffer, strategy: str) -> None:
    """Re-initialise per strategy; any reset also clears the replay buffer (SPEC.md section 3)."""
    if strategy == "none":
        return
    learner.reset(actor=strategy in ("both", "actor"), critic=strategy in ("both", "critic"))
    buffer.clear()


def store_and_update(learner, buffer, rng: np.random.Generator, batch_size: int,
                     stats: trace.UpdateStats | None = None):
    """Line 9 as an on-step callback: store the transition; one TD3 update once the buffer
    holds a batch (the released code's ``memory.ready()``). ``stats`` collects the losses."""

    def on_step(s, a, r, s2, terminated):
        buffer.add(s, a, r, s2, terminated)
        if len(buffer) >= batch_size:
            losses = learner.update(buffer.sample(batch_size, rng))
            if stats is not None:
                stats.add(losses)

    return on_step


def training_episode(env, learner, buffer, rng: np.random.Generator, batch_size: int,
                     sigma: float, guide: np.ndarray | None = None, h: int = 0,
                     stats: trace.UpdateStats | None = None) -> Episode:
    """Lines 7-9: roll out the mixed policy with exploration noise sigma after the guide prefix;
    store every transition (guide steps too) and do one TD3 update per environment step once
    the buffer holds a batch. ``stats`` collects the updates' losses."""
    return run_episode(env, lambda s: learner.act(s, noise_std=sigma), guide, h,
                       store_and_update(learner, buffer, rng, batch_size, stats))


def learn_task(i: int, env, learner, buffer, repository: Repository | None,
               config: CurriculumConfig, rng: np.random.Generator,
               on_episode: Callable[[int, dict], None] | None = None) -> TaskRecord:
    """Algorithm 1 for task M_i (line 2: the environment's current task), under the
    ``per-episode`` or ``paper`` reading (``released-code``: :func:`dgcrl_ref.released_loop.learn_task`).

    ``rng`` draws the replay minibatches; the learner draws its own noise from ``learner.rng``.
    ``on_episode(episode, row)`` is told after every episode, with that episode's trace row.
    """
    if config.use_demonstrations and config.curriculum == "released-code":
        raise ValueError("the released code's loop is dgcrl_ref.released_loop.learn_task")
    E = config.episodes
    reset_learner(learner, buffer, config.reset)                      # (reset strategy)
    guide, guide_index, r_thr, h = None, -1, -np.inf, 0
    if config.use_demonstrations:
        selection = repository.select(env, learner.act)              # 3: pi_g,i = argmax return
        guide_index = selection.index
        guide = repository[guide_index].actions
        r_thr = selection.threshold                                   # 4: r_thr,i = its return
        h = horizon(env) if config.curriculum == "paper" else len(guide)  # 5: h = H
    initial_threshold = r_thr if config.use_demonstrations else np.nan
    rows = trace.empty(E)

    for e in range(E):                                                # 6: the task's E episodes
        sigma = config.sigma(e)
        row = {"horizons": h, "guide_index": guide_index,
               "guide_length": 0 if guide is None else len(guide)}
        stats = trace.UpdateStats()
        train = training_episode(env, learner, buffer, rng, config.batch_size, sigma,
                                 guide, h, stats)                     # 7-9: mixed policy, train
        evaluation: Episode = run_episode(env, learner.act, guide, h)  # 10: evaluate one rollout
        r = evaluation.ret
        row.update(stats.means(), learning_curves=r, train_returns=train.ret,
                   train_lengths=len(train.actions), eval_lengths=len(evaluation.actions))
        if guide is not None:                                        # 11: the test(s) on r
            beta_t = schedule.beta(e, E, r_thr, config.beta_schedule)
            decision = schedule.decide(config.curriculum, r, r_thr, h, beta_t, config.delta_h,
                                       len(evaluation.actions))
            if decision.added:
                repository.add(evaluation.actions, "task", i, e, r)   # 12: add the rollout
            if decision.new_guide:
                guide, guide_index = evaluation.actions, len(repository) - 1
            row.update(thresholds=r_thr, betas=beta_t, rolled_back=decision.rolled_back,
                       added=decision.added, tests=1, passes=int(decision.rolled_back),
                       additions=int(decision.added), test_returns=r)
            h, r_thr = decision.h, decision.threshold                 # 13: h <- h - Delta_h
        for name, value in row.items():
            rows[name][e] = value
        if on_episode is not None:
            on_episode(e, {name: rows[name][e] for name in rows})
    return TaskRecord(rows, float(initial_threshold))


def evaluate_agent(env, learner_act, repository: Repository | None) -> float:
    """p_i: what the agent achieves when it meets the env's current task (SPEC.md section 4).

    With a repository: the best demonstration, then the policy (the selection return). Without
    one (Naive, Reference): the deterministic policy alone.
    """
    if repository is not None and len(repository):
        return repository.select(env, learner_act).threshold
    return run_episode(env, learner_act).ret


def evaluate_on_tasks(env, learner_act, repository: Repository | None, tasks) -> np.ndarray:
    """:func:`evaluate_agent` on each of ``tasks`` with one policy and repository, each replay
    recorded once where the task enters only the reward (:mod:`dgcrl_ref.task_free`): the
    same values, to the bit. Leaves the env on the last task."""
    if repository is not None and len(repository):
        selections = task_free.select_on_tasks(env, repository, learner_act, tasks)
        return np.array([selection.threshold for selection in selections])
    return task_free.policy_returns(env, learner_act, tasks)
