"""TD3 (Fujimoto, van Hoof & Meger 2018) on the hand-written NumPy MLP: the ``numpy`` backend.

Networks and parameter names: :mod:`dgcrl_ref.td3_params`. One update (:meth:`NumpyTD3.update`),
B transitions (s, a, r, s', d), d = terminated, one method per equation::

    1. noise = clip(sigma_p * eps, -c, c) * max_action,  eps ~ N(0, 1) of shape (B, act_dim)
    2. a'    = clip(pi'(s') + noise, -max_action, max_action)
    3. y     = r + gamma * (1 - d) * min(Q1'(s', a'), Q2'(s', a'))          (a constant)
    4. L_Q   = mean((Q1(s, a) - y)^2) + mean((Q2(s, a) - y)^2);  one Adam step over both critics
    5. every policy_delay-th update:
         L_pi = -mean(Q1(s, pi(s))), gradient into the actor only; one Adam step on the actor;
         theta' <- (1 - tau) theta' + tau theta for pi, Q1, Q2 (critics after step 4)

The same update, written plainly with torch autograd, is ``dgcrl_torch.plain`` (read it first);
``tests/test_td3.py`` holds the two to 1e-10 in float64. This one is built for speed: the twin
critics (and their targets) are evaluated as one stacked network, and the networks write their
activations into one :class:`~dgcrl_ref.mlp.Workspace`, reused by every update.

Reset (:meth:`NumpyTD3.reset`): a part that is reset gets fresh weights from ``rng`` (actor
first, then critic1, critic2), its targets copied and its Adam state zeroed. The update counter
(which decides when the delayed actor step happens) is reset with the actor: a fresh actor starts
on the same delay schedule as a fresh agent.
"""
from __future__ import annotations

import math

import numpy as np

from dgcrl_ref.adam import CHUNK, Adam, blocks
from dgcrl_ref.learner import Batch, TD3Config, add_exploration_noise, clip_in_place
from dgcrl_ref.mlp import MLP, Workspace, num_params
from dgcrl_ref.td3_params import (
    MOMENTS,
    NETWORKS,
    OPTIMIZERS,
    check_param_names,
    initial_params,
    network_sizes,
    optimizer_params,
    optimizer_state,
    param_names,
    read_optimizer_state,
)


def network_memory(obs_dim: int, act_dim: int, config: TD3Config, batch_size: int) -> int:
    """Bytes a TD3 learner holds at most: the actor and twin critics (parameters, gradients,
    two Adam moments, targets) and the activations of one minibatch, for the memory checks
    that refuse a width too large before any network is built."""
    sizes = network_sizes(obs_dim, act_dim, config.hidden)
    n = num_params(sizes["actor"], config.layer_norm) + 2 * num_params(sizes["critic"], config.layer_norm)
    itemsize = np.dtype(config.dtype).itemsize
    widest = batch_size * max(config.hidden) * 2 * (len(config.hidden) + 1) * 8
    return n * 5 * itemsize + widest * 3


class NumpyTD3:
    """TD3 learner implementing :class:`dgcrl_ref.learner.Learner` with NumPy only."""

    def __init__(
        self, obs_dim: int, act_dim: int, max_action: float, config: TD3Config, rng: np.random.Generator
    ):
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.max_action = float(max_action)
        self.config = config
        self.rng = rng
        self.dtype = np.dtype(config.dtype)
        sizes = network_sizes(self.obs_dim, self.act_dim, config.hidden)
        ln = config.layer_norm
        self.actor = MLP(sizes["actor"], ln, self.max_action, self.dtype)
        self.actor_target = MLP(sizes["actor"], ln, self.max_action, self.dtype, trainable=False)
        # The twin critics share one flat buffer (one module in Fujimoto's code): one Adam, and
        # one Polyak operation, cover both. The update evaluates them as one stacked MLP
        # (critics, critics_target): half the NumPy calls, the same bits. critic1 alone serves
        # the actor loss; the four single views also name the parameters.
        n = num_params(sizes["critic"], ln)
        self.critics = MLP(sizes["critic"], ln, None, self.dtype, stack=2)
        self.critics_target = MLP(sizes["critic"], ln, None, self.dtype, stack=2, trainable=False)
        self.critic1, self.critic2 = (
            MLP(sizes["critic"], ln, None, self.dtype, self.critics.params[k], self.critics.grads[k])
            for k in (slice(0, n), slice(n, 2 * n))
        )
        self.critic1_target, self.critic2_target = (
            MLP(sizes["critic"], ln, None, self.dtype, self.critics_target.params[k], trainable=False)
            for k in (slice(0, n), slice(n, 2 * n))
        )
        self.actor_optimizer = Adam(self.actor.params, self.actor.grads, config.actor_lr)
        self.critic_optimizer = Adam(self.critics.params, self.critics.grads, config.critic_lr)
        # Polyak pairs (target, online) in cache-sized blocks, as in Adam.
        self._polyak_blocks = [
            (target[k], online[k])
            for target, online in ((self.actor_target.params, self.actor.params),
                                   (self.critics_target.params, self.critics.params))
            for k in blocks(online.size)
        ]
        self._polyak_tmp = np.empty(CHUNK, self.dtype)
        self.workspace = Workspace()
        """Where every network writes its activations during :meth:`update` (arrays reused by
        the next update; :meth:`act` allocates its own)."""
        self.update_counter = 0
        """Critic updates since the actor was (re)initialised; drives the policy delay."""
        self.reset()

    # ---------------------------------------------------------------------------- acting
    def act(self, obs: np.ndarray, noise_std: float = 0.0) -> np.ndarray:
        """pi(s) for one observation (obs_dim,) or a batch (n, obs_dim), float64.

        With ``noise_std > 0``: + N(0, (noise_std * max_action)^2) per dimension, then clipped.
        """
        obs = np.asarray(obs)
        if obs.shape[-1:] != (self.obs_dim,) or obs.ndim > 2:
            raise ValueError(f"obs must have shape ({self.obs_dim},) or (n, {self.obs_dim}), got {obs.shape}")
        x = np.ascontiguousarray(obs.reshape(-1, self.obs_dim), dtype=self.dtype)
        action = self.actor.forward(x).astype(np.float64)
        if noise_std > 0:
            add_exploration_noise(action, noise_std, self.max_action, self.rng)
        return action[0] if obs.ndim == 1 else action

    # ---------------------------------------------------------------------------- learning
    def update(self, batch: Batch, smoothing_noise: np.ndarray | None = None) -> dict[str, float]:
        """One TD3 update, steps 1-5 of the module docstring, on arrays of the learner's dtype.

        Returns ``critic_loss`` (L_Q), ``q1_mean`` (the batch mean of Q1(s, a) before the step)
        and, on delayed steps, ``actor_loss`` (L_pi).
        """
        B = len(batch.reward)
        eps = self.rng.standard_normal((B, self.act_dim)) if smoothing_noise is None else smoothing_noise
        if eps.shape != (B, self.act_dim):
            raise ValueError(f"smoothing_noise must have shape {(B, self.act_dim)}, got {eps.shape}")
        s, a, s2 = (np.asarray(v, self.dtype) for v in (batch.obs, batch.action, batch.next_obs))
        r = np.asarray(batch.reward, self.dtype)[:, None]
        not_done = np.asarray(1.0 - batch.terminated, self.dtype)[:, None]

        noise = self._smoothing_noise(eps)                              # 1
        a2 = self._target_action(s2, noise)                             # 2
        y = self._td_target(r, not_done, s2, a2)                        # 3
        critic_loss, q1_mean = self._critic_step(s, a, y)               # 4
        losses = {"critic_loss": critic_loss, "q1_mean": q1_mean}
        self.update_counter += 1
        if self.update_counter % self.config.policy_delay == 0:         # 5
            losses["actor_loss"] = self._actor_step(s)
            self._polyak_update()
        return losses

    def _smoothing_noise(self, eps: np.ndarray) -> np.ndarray:
        """Step 1: clip(sigma_p eps, -c, c) max_action, (B, act_dim)."""
        noise = eps.astype(self.dtype) * self.config.policy_noise
        clip_in_place(noise, self.config.noise_clip)
        noise *= self.max_action
        return noise

    def _target_action(self, s2: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """Step 2: a' = clip(pi'(s') + noise, -max_action, max_action), (B, act_dim)."""
        a2 = self.actor_target.forward(s2, self.workspace) + noise
        clip_in_place(a2, self.max_action)
        return a2

    def _td_target(self, r: np.ndarray, not_done: np.ndarray, s2: np.ndarray, a2: np.ndarray) -> np.ndarray:
        """Step 3: y = r + gamma (1 - d) min(Q1'(s', a'), Q2'(s', a')), (B, 1); no gradient."""
        q1_target, q2_target = self.critics_target.forward(np.concatenate([s2, a2], axis=1), self.workspace)
        return r + self.config.gamma * not_done * np.minimum(q1_target, q2_target)

    def _critic_step(self, s: np.ndarray, a: np.ndarray, y: np.ndarray) -> tuple[float, float]:
        """Step 4: one Adam step on L_Q, with dL_Q/dQk = 2 (Qk - y) / B (torch's mse_loss backward).

        Returns (L_Q, mean Q1(s, a)), both before the step.
        """
        B = len(y)
        q = self.critics.forward(np.concatenate([s, a], axis=1), self.workspace)  # (2, B, 1)
        q1_mean = float(q[0].mean())
        td = q - y  # Qk(s, a) - y
        critic_loss = sum(float(np.dot(td_k[:, 0], td_k[:, 0])) / B for td_k in td)
        td *= 2.0 / B
        self.critics.backward(td, workspace=self.workspace)
        self.critic_optimizer.step()
        return critic_loss, q1_mean

    def _actor_step(self, s: np.ndarray) -> float:
        """Step 5: one Adam step on L_pi = -mean Q1(s, pi(s)), through dL_pi/da = dQ1/da / -B.

        Only the actor gets gradients: the critic's backward computes dQ1/d(s, a) (its input)
        and no parameter gradients, since the critics are not stepped here. Returns L_pi.
        """
        B = len(s)
        pi = self.actor.forward(s, self.workspace)
        q1 = self.critic1.forward(np.concatenate([s, pi], axis=1), self.workspace)
        actor_loss = -float(q1.mean())
        dq1 = np.full(q1.shape, -1.0 / B, self.dtype)  # dL_pi/dQ1
        d_input = self.critic1.backward(dq1, param_grads=False, input_grad=True, workspace=self.workspace)
        self.actor.backward(d_input[:, self.obs_dim:], workspace=self.workspace)
        self.actor_optimizer.step()
        return actor_loss

    def _polyak_update(self) -> None:
        """Step 5: theta' <- tau theta + (1 - tau) theta' (Fujimoto's order), actor and both critics."""
        tau = self.config.tau
        for target, online in self._polyak_blocks:
            tmp = self._polyak_tmp[: online.size]
            np.multiply(online, tau, out=tmp)
            target *= 1 - tau
            target += tmp

    # ---------------------------------------------------------------------------- state
    def reset(self, actor: bool = True, critic: bool = True) -> None:
        """Fresh weights from ``rng`` for the chosen parts, targets copied, Adam state zeroed."""
        fresh = initial_params(self.obs_dim, self.act_dim, self.config, self.rng, actor, critic)
        if actor:
            self._load_net("actor", fresh)
            self.actor_target.params[...] = self.actor.params
            self.actor_optimizer.reset()
            self.update_counter = 0
        if critic:
            self._load_net("critic1", fresh)
            self._load_net("critic2", fresh)
            self.critics_target.params[...] = self.critics.params
            self.critic_optimizer.reset()

    def _load_net(self, net: str, params: dict[str, np.ndarray]) -> None:
        try:
            getattr(self, net).load({name: params[f"{net}.{name}"] for name in getattr(self, net).p})
        except ValueError as err:  # MLP.load names the parameter within the network
            raise ValueError(f"{net}.{err}") from err

    def get_params(self) -> dict[str, np.ndarray]:
        """Online and target parameters, float64, PyTorch layout (names: :mod:`dgcrl_ref.td3_params`)."""
        return {f"{net}.{name}": value for net in NETWORKS for name, value in getattr(self, net).export().items()}

    def set_params(self, params: dict[str, np.ndarray]) -> None:
        """Load every parameter of :meth:`get_params` (any backend's); Adam state is kept."""
        check_param_names(params, param_names(self.obs_dim, self.act_dim, self.config))
        for net in NETWORKS:
            self._load_net(net, params)

    def state_dict(self) -> dict[str, np.ndarray]:
        """Parameters, Adam moments and step counts, update counter (names: :mod:`dgcrl_ref.td3_params`)."""
        state = self.get_params()
        names = param_names(self.obs_dim, self.act_dim, self.config)
        for optimizer in OPTIMIZERS:
            adam, shapes = getattr(self, optimizer), optimizer_params(names, optimizer)
            moments = {moment: _split(getattr(adam, flat), shapes) for moment, flat in MOMENTS.items()}
            state.update(optimizer_state(optimizer, moments, adam.t))
        state["update_counter"] = np.array(self.update_counter, dtype=np.int64)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` exactly (also one written by another backend)."""
        self.set_params({k: v for k, v in state.items() if k.split(".")[0] in NETWORKS})
        names = param_names(self.obs_dim, self.act_dim, self.config)
        for optimizer in OPTIMIZERS:
            moments, step = read_optimizer_state(state, optimizer, optimizer_params(names, optimizer))
            flat = {MOMENTS[moment]: np.concatenate([v.ravel() for v in values.values()])
                    for moment, values in moments.items()}
            getattr(self, optimizer).load_state_dict({**flat, "t": step})
        self.update_counter = int(state["update_counter"])


def _split(flat: np.ndarray, shapes: dict[str, tuple[int, ...]]) -> dict[str, np.ndarray]:
    """The consecutive pieces of a flat vector, named and shaped by ``shapes`` (float64 copies)."""
    pieces, offset = {}, 0
    for name, shape in shapes.items():
        size = math.prod(shape)
        pieces[name] = flat[offset : offset + size].reshape(shape).astype(np.float64)
        offset += size
    return pieces
