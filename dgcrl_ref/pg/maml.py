"""MAML (Finn et al. 2017) with a PPO outer step, as the LLIRL code's MAML baseline runs it.

Sources: LLIRL ``baselines.py``:182-220 (the MAML baseline) and ``myrllib/algorithms/maml.py``
(``MetaLearner``: ``adapt`` :27-43, ``sample`` :45-59, ``step_ppo`` :87-130), itself derived from
tristandeleu/pytorch-maml-rl. Line numbers are those of the LLIRL repository.

Meta-training, one meta-iteration (``baselines.py``:193-196):

1. draw K = 16 tasks at once (``sampler.sample_task(num_tasks=args.batch_size)``, :194);
2. per task k: B = 16 rollouts D_k with the meta-parameters theta (``maml.py``:52), then B = 16
   rollouts D'_k "after adaptation" (:54-57; see *The post-adaptation rollouts* below);
3. the outer step ``step_ppo`` (:87-130), 5 epochs on all K tasks together.

The inner step (``adapt``, ``maml.py``:27-43; ``Policy.update_params``, ``policy.py``:17-26): one
plain gradient step, no clipping, no optimiser::

    L_in,k(theta) = sum_n w_kn log pi_theta(a_n|s_n)  over D_k,   w_k = -m A_k / sum m
    theta'_k      = theta - alpha grad L_in,k(theta),             alpha = fast_lr = lr

with A_k the plain returns-to-go without a baseline (navigation: ``maml.py``:28-29) and, with the
linear baseline (MuJoCo, ``--baseline linear``), GAE(gamma = 0.95, tau = 1) on a baseline fitted to
D_k, normalised over the reached steps (:30-34). The weights do not depend on theta.
``create_graph=not first_order`` with ``first_order=False`` (``policy.py``:22, ``maml.py``:106):
the outer gradient flows through grad L_in, i.e. second order.

The outer loss (``step_ppo``, ``maml.py``:87-125). Before the epochs, at the meta-parameters
theta_0 the update starts from, pi_old,k = pi_{theta'_k(theta_0)} (recomputed from D_k and detached,
:99-101), and the advantages A'_k of D'_k (returns, or normalised GAE on a baseline fitted to D'_k,
:90-97). Each epoch recomputes theta'_k(theta) from the *current* theta on the same D_k (:106),
then, over all steps of all K tasks concatenated (``torch.cat``, :121-123; one mean, N = sum m over
the K batches, not a mean of K task means)::

    r_kn   = exp(log pi_{theta'_k(theta)}(a'_n|s'_n) - log pi_old,k(a'_n|s'_n))
    L(theta) = -(1/N) sum_k sum_n m_kn min(r_kn A'_kn, clip(r_kn, 0.8, 1.2) A'_kn)   (:125)

In the first epoch theta = theta_0, so r = 1. Its gradient, with u_k = the gradient of L with
respect to theta'_k (:func:`dgcrl_ref.pg.ppo.ppo_loss` gives dL/dlog pi per step) and H_k the
Hessian of L_in,k at theta (:func:`dgcrl_ref.pg.hvp.hvp_log_prob_weighted`, exact)::

    dL/dtheta = sum_k (I - alpha H_k(theta)) u_k

then the 2-norm is clipped to 1.0 (``clip=True``, ``baselines.py``:196; ``maml.py``:129) and the
outer optimiser steps (:130): ``MetaLearner(opt=args.opt, lr=args.lr)`` (``baselines.py``:189-190,
``maml.py``:20-21), i.e. SGD lr 0.02 on navigation (``navi_v*_baselines.sh``: ``--opt sgd --lr
0.02``) and Adam lr 1e-3 on MuJoCo (``hopper/cheetah/ant_baselines.sh``: ``--opt adam --lr 1e-3``).
The optimiser is made once (``baselines.py``:189) and its state carries over all meta-iterations.

The post-adaptation rollouts. ``MetaLearner.sample`` passes the adapted parameters to
``BatchSampler.sample(policy, params=params)`` (``maml.py``:56), but the LLIRL sampler never uses
``params``: it acts with ``pi = policy(obs_tensor)`` (``myrllib/samplers/sampler.py``:27, :43), i.e.
with the meta-parameters theta. (pytorch-maml-rl's sampler does pass them:
``policy(observations_var, params=params)``.) So in the LLIRL code D'_k is a second batch of pi_theta,
and the PPO ratio at the first epoch is 1 against pi_theta' although the data come from pi_theta.
``adapted_rollouts=False`` (the default, :data:`ADAPTED_ROLLOUTS`) reproduces the LLIRL code;
``adapted_rollouts=True`` samples D'_k with theta'_k, as MAML is described (and as the brief of
issue #26 reads it).

Recorded per meta-iteration (``baselines.py``:198-201): the mean over the K tasks of the mean
undiscounted return of D_k and of D'_k. At test time (``baselines.py``:205-220, not here) every
task reloads the meta-policy and is fine-tuned for ``num_iter`` iterations by the domain's learner
(REINFORCE or PPO) with a fresh learner made once before the task loop.

Every random draw (the tasks, the rollouts' noise) comes from the one numpy Generator passed in,
in the order: K tasks, then per task D_k then D'_k.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from dgcrl_ref.adam import Adam
from dgcrl_ref.pg import gae
from dgcrl_ref.pg.baseline import LinearFeatureBaseline
from dgcrl_ref.pg.gaussian import GaussianPolicy
from dgcrl_ref.pg.hvp import hvp_log_prob_weighted
from dgcrl_ref.pg.clipping import clip_grad_norm
from dgcrl_ref.pg.ppo import CLIP, EPOCHS, ppo_loss
from dgcrl_ref.pg.reinforce import GAMMA
from dgcrl_ref.pg.sampler import BATCH_SIZE, Batch, sample_batch

META_BATCH = 16
"""Tasks per meta-iteration (``baselines.py``:194 ``num_tasks=args.batch_size``, 16)."""
FAST_LR = 0.02
"""alpha on navigation: ``fast_lr=args.lr`` (``baselines.py``:189), ``--lr 0.02`` (``navi_v1_baselines.sh``:3)."""
FAST_LR_MUJOCO = 1e-3
"""alpha on MuJoCo: ``--lr 1e-3`` (``hopper_baselines.sh``:2, ``cheetah_baselines.sh``:2, ``ant_baselines.sh``:2)."""
OPT, OPT_MUJOCO = "sgd", "adam"
"""Outer optimiser: ``opt=args.opt`` (``baselines.py``:189; ``maml.py``:20-21), sgd on navigation, adam on MuJoCo."""
MAX_GRAD_NORM = 1.0
"""Clip of the meta-gradient's 2-norm (``maml.py``:129, ``clip=True`` at ``baselines.py``:196)."""
TAU = gae.TAU
"""GAE parameter of the inner and outer advantages with the baseline (``maml.py``:12 ``tau=1.0``)."""
ADAPTED_ROLLOUTS = False
"""The LLIRL sampler ignores the adapted parameters (``sampler.py``:27, :43): D'_k is drawn with theta."""


# -- optimisers ---------------------------------------------------------------------------------
class SGD:
    """theta <- theta - lr g (torch.optim.SGD: no momentum, no weight decay), reading g from :attr:`grads`;
    the same interface as :class:`dgcrl_ref.adam.Adam` (``params``, ``grads``, ``step``, state)."""

    def __init__(self, params: np.ndarray, grads: np.ndarray, lr: float):
        if params.ndim != 1 or grads.shape != params.shape:
            raise ValueError("params and grads must be 1-D arrays of the same shape")
        self.params, self.grads, self.lr = params, grads, lr

    def step(self) -> None:
        self.params -= self.lr * self.grads

    def reset(self) -> None:
        """Nothing to reset: plain SGD keeps no state."""

    def state_dict(self) -> dict[str, np.ndarray]:
        return {}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        if state:
            raise ValueError(f"SGD has no state; got {sorted(state)}")


def make_optimiser(policy: GaussianPolicy, opt: str = OPT, lr: float = FAST_LR) -> SGD | Adam:
    """The outer optimiser over ``policy.params``, with its own gradient buffer (``policy.grads`` is
    overwritten by every gradient the meta-gradient computes). ``opt``: ``"sgd"`` or ``"adam"``."""
    grads = np.zeros_like(policy.params)
    if opt == "sgd":
        return SGD(policy.params, grads, lr)
    if opt == "adam":
        return Adam(policy.params, grads, lr)
    raise ValueError(f"unknown optimiser {opt!r}; expected 'sgd' or 'adam'")


def scratch_policy(policy: GaussianPolicy) -> GaussianPolicy:
    """A policy of the same sizes and dtype to evaluate theta'_k in (its initial weights, drawn
    from a throwaway generator, are always overwritten; ``policy``'s generator is not touched)."""
    return GaussianPolicy(policy.sizes[0], policy.act_dim, np.random.default_rng(0),
                          hidden=policy.sizes[1:-1], dtype=policy.dtype)


# -- the per-task data --------------------------------------------------------------------------
def advantages(batch: Batch, baseline: LinearFeatureBaseline | None = None, gamma: float = GAMMA) -> np.ndarray:
    """The per-step weights of a loss, (H, B): the returns-to-go without a baseline (``maml.py``:28-29,
    :64-65, :90-91), else the normalised GAE(gamma, tau = 1) on the baseline fitted to this batch
    (:30-34, :92-96)."""
    if baseline is None:
        return gae.returns_to_go(batch.rewards, batch.mask, gamma)
    baseline.fit(batch.obs, gae.returns_to_go(batch.rewards, batch.mask, gamma), batch.mask)
    values = baseline.predict(batch.obs, batch.mask)
    return gae.normalized_gae(batch.rewards, batch.mask, values, gamma, TAU)


def inner_weights(batch: Batch, baseline: LinearFeatureBaseline | None = None, gamma: float = GAMMA) -> np.ndarray:
    """w with L_in = sum_n w_n log pi(a_n|s_n): w = -m A / sum m (``maml.py``:39, the weighted mean of
    ``torch_utils.py``:7-9). Without a baseline these are the weights of
    :func:`dgcrl_ref.pg.reinforce.loss_gradient`."""
    return -(advantages(batch, baseline, gamma) * batch.mask) / np.sum(batch.mask)


@dataclass(frozen=True)
class TaskRollouts:
    """One task's data for a meta-update: D_k, D'_k and the weights derived from them."""

    task: np.ndarray
    train: Batch
    """D_k: B rollouts of the meta-policy (pre-adaptation)."""
    valid: Batch
    """D'_k: B rollouts "after adaptation" (drawn with theta in the LLIRL code; module docstring)."""
    weights: np.ndarray
    """(H, B) inner-loss weights w_k on D_k (:func:`inner_weights`)."""
    advantages: np.ndarray
    """(H, B) advantages A'_k on D'_k for the PPO loss (:func:`advantages`)."""


# -- the meta-gradient --------------------------------------------------------------------------
def adapt(policy: GaussianPolicy, task: TaskRollouts, fast_lr: float) -> np.ndarray:
    """theta' = theta - alpha grad L_in(theta) at the policy's parameters theta (``maml.py``:27-43,
    ``policy.py``:22-25: no clipping); returns theta' (the policy is unchanged, its ``grads`` overwritten)."""
    return _inner_step(policy, task.train, task.weights, fast_lr)


def _inner_step(policy: GaussianPolicy, train: Batch, weights: np.ndarray, fast_lr: float) -> np.ndarray:
    g = policy.grad_log_prob_weighted(train.obs, train.actions, weights)
    return policy.params - fast_lr * g


def task_meta_gradient(policy: GaussianPolicy, task: TaskRollouts, u: np.ndarray, fast_lr: float) -> np.ndarray:
    """d L_out(theta'(theta))/d theta = (I - alpha H_in(theta)) u, u = dL_out/dtheta' (chain rule through
    theta' = theta - alpha grad L_in(theta); H_in symmetric), H_in v exact by the R-operator."""
    Hu = hvp_log_prob_weighted(policy, task.train.obs, task.train.actions, task.weights, u)
    return u - fast_lr * Hu


def old_log_probs(policy: GaussianPolicy, tasks: list[TaskRollouts], fast_lr: float,
                  work: GaussianPolicy | None = None) -> np.ndarray:
    """log pi_old,k(a'|s') = log pi_{theta'_k(theta)}(a'|s') on each D'_k, at the policy's current theta,
    detached (``maml.py``:99-101); shape (K, H, B)."""
    work = scratch_policy(policy) if work is None else work
    out = []
    for task in tasks:
        work.set_flat(adapt(policy, task, fast_lr))
        out.append(work.log_prob(task.valid.obs, task.valid.actions))
    return np.stack(out)


def meta_objective(policy: GaussianPolicy, tasks: list[TaskRollouts], logp_old: np.ndarray,
                   fast_lr: float, clip: float = CLIP, work: GaussianPolicy | None = None,
                   first_order: bool = False) -> tuple[float, np.ndarray]:
    """The PPO meta-loss L(theta) of one epoch (``maml.py``:104-125) at the policy's theta, and its
    second-order gradient sum_k (I - alpha H_k) u_k (unclipped), flat. ``first_order=True`` drops the
    H_k term (sum_k u_k: LLIRL's ``adapt(first_order=True)``, ``maml.py``:27; never used by its
    MAML baseline, which calls ``step_ppo`` and so the default ``first_order=False``)."""
    work = scratch_policy(policy) if work is None else work
    adapted, logp_new = [], []
    for task in tasks:  # theta'_k(theta), recomputed from the current theta (maml.py:106)
        theta_k = adapt(policy, task, fast_lr)
        work.set_flat(theta_k)
        adapted.append(theta_k)
        logp_new.append(work.log_prob(task.valid.obs, task.valid.actions))
    # One mean over all reached steps of all K tasks (torch.cat then weighted_mean, maml.py:121-125).
    A = np.stack([task.advantages for task in tasks])
    mask = np.stack([task.valid.mask for task in tasks])
    loss, dL_dlogp = ppo_loss(np.stack(logp_new), logp_old, A, mask, clip)
    grad = np.zeros_like(policy.params)
    for k, (task, theta_k) in enumerate(zip(tasks, adapted)):
        work.set_flat(theta_k)
        u = work.grad_log_prob_weighted(task.valid.obs, task.valid.actions, dL_dlogp[k])
        grad += u if first_order else task_meta_gradient(policy, task, u, fast_lr)
    return loss, grad


@dataclass
class MetaStats:
    """Per epoch of one meta-update: the loss before the step and the meta-gradient norm before clipping."""

    losses: np.ndarray
    grad_norms: np.ndarray


def meta_update(policy: GaussianPolicy, optimiser: SGD | Adam, tasks: list[TaskRollouts], fast_lr: float,
                epochs: int = EPOCHS, clip: float = CLIP, max_grad_norm: float | None = MAX_GRAD_NORM,
                work: GaussianPolicy | None = None) -> MetaStats:
    """``step_ppo`` (``maml.py``:87-130): pi_old at the starting theta, then ``epochs`` times the
    meta-loss and its gradient, the norm clipped to ``max_grad_norm`` (None: no clip), one optimiser
    step. ``optimiser`` updates ``policy.params`` (:func:`make_optimiser`)."""
    if optimiser.params is not policy.params:
        raise ValueError("the optimiser must update policy.params (make_optimiser(policy, ...))")
    work = scratch_policy(policy) if work is None else work
    logp_old = old_log_probs(policy, tasks, fast_lr, work)
    losses, norms = np.zeros(epochs), np.zeros(epochs)
    for epoch in range(epochs):
        losses[epoch], optimiser.grads[...] = meta_objective(policy, tasks, logp_old, fast_lr, clip, work)
        if max_grad_norm is None:
            norms[epoch] = np.linalg.norm(optimiser.grads)
        else:
            norms[epoch] = clip_grad_norm(optimiser.grads, max_grad_norm)
        optimiser.step()
    return MetaStats(losses, norms)


# -- sampling and the training loop -------------------------------------------------------------
def collect(policy: GaussianPolicy, env, tasks: np.ndarray, rng: np.random.Generator, fast_lr: float,
            baseline: LinearFeatureBaseline | None = None, gamma: float = GAMMA, batch_size: int = BATCH_SIZE,
            adapted_rollouts: bool = ADAPTED_ROLLOUTS, work: GaussianPolicy | None = None) -> list[TaskRollouts]:
    """``MetaLearner.sample`` (``maml.py``:45-59): per task, set it, D_k with theta, D'_k with theta
    (the LLIRL code) or theta'_k (``adapted_rollouts``); both drawn from ``rng``, D_k first."""
    work = scratch_policy(policy) if work is None else work
    out = []
    for task in tasks:
        env.unwrapped.set_task(task)
        train = sample_batch(policy, env, rng, batch_size)
        weights = inner_weights(train, baseline, gamma)
        if adapted_rollouts:
            work.set_flat(_inner_step(policy, train, weights, fast_lr))
            valid = sample_batch(work, env, rng, batch_size)
        else:
            valid = sample_batch(policy, env, rng, batch_size)
        out.append(TaskRollouts(np.asarray(task), train, valid, weights, advantages(valid, baseline, gamma)))
    return out


@dataclass
class MetaIteration:
    """What one meta-iteration records: the recorded returns (``baselines.py``:198-201) and the update's stats."""

    pre_return: float
    """Mean over the K tasks of the mean undiscounted return of D_k."""
    post_return: float
    """The same over D'_k."""
    stats: MetaStats
    tasks: np.ndarray


def meta_iteration(policy: GaussianPolicy, optimiser: SGD | Adam, env,
                   sample_task: Callable[[np.random.Generator, int], np.ndarray], rng: np.random.Generator,
                   fast_lr: float = FAST_LR, baseline: LinearFeatureBaseline | None = None,
                   meta_batch: int = META_BATCH, batch_size: int = BATCH_SIZE, gamma: float = GAMMA,
                   epochs: int = EPOCHS, clip: float = CLIP, max_grad_norm: float | None = MAX_GRAD_NORM,
                   adapted_rollouts: bool = ADAPTED_ROLLOUTS, work: GaussianPolicy | None = None) -> MetaIteration:
    """One meta-iteration (``baselines.py``:194-201): K tasks from ``sample_task(rng, K)`` (an array of
    K task vectors, the domain-randomisation distribution), their rollouts, one :func:`meta_update`."""
    work = scratch_policy(policy) if work is None else work
    tasks = np.asarray(sample_task(rng, meta_batch))
    data = collect(policy, env, tasks, rng, fast_lr, baseline, gamma, batch_size, adapted_rollouts, work)
    stats = meta_update(policy, optimiser, data, fast_lr, epochs, clip, max_grad_norm, work)
    k = len(data)
    pre = sum(t.train.mean_return for t in data) / k
    post = sum(t.valid.mean_return for t in data) / k
    return MetaIteration(pre, post, stats, tasks)


@dataclass
class MetaTrainResult:
    """The meta-training curves: ``returns[0]`` pre-, ``returns[1]`` post-adaptation (LLIRL's
    ``rews_pre_maml``, shape (2, iterations)), and each iteration's per-epoch losses and norms."""

    returns: np.ndarray
    losses: np.ndarray
    grad_norms: np.ndarray


def meta_train(policy: GaussianPolicy, env, sample_task: Callable[[np.random.Generator, int], np.ndarray],
               rng: np.random.Generator, iterations: int, fast_lr: float = FAST_LR, opt: str = OPT,
               lr: float | None = None, baseline: LinearFeatureBaseline | None = None,
               meta_batch: int = META_BATCH, batch_size: int = BATCH_SIZE, gamma: float = GAMMA,
               epochs: int = EPOCHS, clip: float = CLIP, max_grad_norm: float | None = MAX_GRAD_NORM,
               adapted_rollouts: bool = ADAPTED_ROLLOUTS, optimiser: SGD | Adam | None = None,
               callback: Callable[[int, MetaIteration], None] | None = None) -> MetaTrainResult:
    """Meta-train ``policy`` in place for ``iterations`` meta-iterations (``baselines.py``:189-202).

    The outer optimiser is ``opt`` with ``lr`` (default ``fast_lr``: LLIRL passes ``args.lr`` as both,
    ``baselines.py``:189-190), made once here unless ``optimiser`` is given (to resume: pass the
    restored optimiser and generator). ``callback(i, record)`` runs after iteration i (progress,
    checkpoints). Navigation: the defaults (SGD, alpha = lr = 0.02, no baseline); MuJoCo:
    ``fast_lr=FAST_LR_MUJOCO, opt="adam", baseline=LinearFeatureBaseline(obs_dim)``.
    """
    if optimiser is None:
        optimiser = make_optimiser(policy, opt, fast_lr if lr is None else lr)
    work = scratch_policy(policy)
    returns = np.zeros((2, iterations))
    losses, norms = np.zeros((iterations, epochs)), np.zeros((iterations, epochs))
    for i in range(iterations):
        record = meta_iteration(policy, optimiser, env, sample_task, rng, fast_lr, baseline, meta_batch,
                                batch_size, gamma, epochs, clip, max_grad_norm, adapted_rollouts, work)
        returns[:, i] = record.pre_return, record.post_return
        losses[i], norms[i] = record.stats.losses, record.stats.grad_norms
        if callback is not None:
            callback(i, record)
    return MetaTrainResult(returns, losses, norms)
