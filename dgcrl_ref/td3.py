"""TD3 (Fujimoto, van Hoof & Meger 2018) on the hand-written NumPy MLP: the ``numpy`` backend.

Networks (hidden widths and LayerNorm from :class:`~dgcrl_ref.learner.TD3Config`)::

    actor   pi(s)      : obs_dim -> hidden -> act_dim, head max_action * tanh
    critics Q1, Q2(s,a): obs_dim + act_dim (input concat(s, a)) -> hidden -> 1, identity head
    targets pi', Q1', Q2': copies at initialisation, then Polyak averages

One update (:meth:`NumpyTD3.update`), B transitions (s, a, r, s', d), d = terminated::

    1. noise = clip(sigma_p * eps, -c, c) * max_action,  eps ~ N(0, 1) of shape (B, act_dim)
    2. a'    = clip(pi'(s') + noise, -max_action, max_action)
    3. y     = r + gamma * (1 - d) * min(Q1'(s', a'), Q2'(s', a'))          (a constant)
    4. L_Q   = mean((Q1(s, a) - y)^2) + mean((Q2(s, a) - y)^2);  one Adam step over both critics
    5. every policy_delay-th update:
         L_pi = -mean(Q1(s, pi(s))), gradient into the actor only; one Adam step on the actor;
         theta' <- (1 - tau) theta' + tau theta for pi, Q1, Q2 (critics after step 4)

Parameter names (:meth:`NumpyTD3.get_params`, shared by every backend): ``"{net}.{param}"`` with
``net`` one of ``actor, critic1, critic2, actor_target, critic1_target, critic2_target`` and
``param`` as in :func:`dgcrl_ref.mlp.param_layout`: ``"{i}.weight"`` / ``"{i}.bias"`` for Linear
``i`` (0 = first, len(hidden) = output; weight shape (out, in) as torch) and ``"ln{i}.weight"`` /
``"ln{i}.bias"`` for the LayerNorm after hidden Linear ``i``. E.g. ``actor.0.weight``,
``actor.ln0.weight``, ``critic2_target.2.bias``.

:meth:`NumpyTD3.state_dict` adds, as arrays (float64 moments, int64 counts)::

    actor_optimizer.exp_avg.{name}, actor_optimizer.exp_avg_sq.{name}   for each actor param
    critic_optimizer.exp_avg.{name}, critic_optimizer.exp_avg_sq.{name} for critic1.*, critic2.*
    actor_optimizer.step, critic_optimizer.step, update_counter

Reset (:meth:`NumpyTD3.reset`): a part that is reset gets fresh weights from ``rng`` (actor
first, then critic1, critic2), its targets copied and its Adam state zeroed. The update counter
(which decides when the delayed actor step happens) is reset with the actor: a fresh actor starts
on the same delay schedule as a fresh agent.
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.adam import CHUNK, Adam, blocks
from dgcrl_ref.learner import Batch, TD3Config, add_exploration_noise, clip_in_place
from dgcrl_ref.mlp import MLP, init_params, num_params, param_layout

NETWORKS = ("actor", "critic1", "critic2", "actor_target", "critic1_target", "critic2_target")
"""Network names, in the order of :meth:`NumpyTD3.get_params`."""


def network_sizes(obs_dim: int, act_dim: int, hidden: tuple[int, ...]) -> dict[str, tuple[int, ...]]:
    """Layer sizes (in, *hidden, out) of the actor and of each critic."""
    return {"actor": (obs_dim, *hidden, act_dim), "critic": (obs_dim + act_dim, *hidden, 1)}


def param_names(obs_dim: int, act_dim: int, config: TD3Config) -> dict[str, tuple[int, ...]]:
    """Every exported parameter name -> shape, in :data:`NETWORKS` order."""
    sizes = network_sizes(obs_dim, act_dim, config.hidden)
    names = {}
    for net in NETWORKS:
        layout = param_layout(sizes["actor" if net.startswith("actor") else "critic"], config.layer_norm)
        names.update({f"{net}.{name}": shape for name, shape in layout})
    return names


def check_param_names(params: dict[str, np.ndarray], expected: dict[str, tuple[int, ...]]) -> None:
    """Refuse a parameter dict whose names are not exactly :func:`param_names` (KeyError)."""
    missing, extra = expected.keys() - params.keys(), params.keys() - expected.keys()
    if missing or extra:
        raise KeyError(f"parameter names differ: missing {sorted(missing)}, unexpected {sorted(extra)}")


def initial_params(
    obs_dim: int,
    act_dim: int,
    config: TD3Config,
    rng: np.random.Generator,
    actor: bool = True,
    critic: bool = True,
) -> dict[str, np.ndarray]:
    """Fresh online parameters (float64), drawn from ``rng``: actor, then critic1, critic2.

    Every backend initialises through this function, so one seed gives one set of weights.
    """
    sizes = network_sizes(obs_dim, act_dim, config.hidden)
    nets = (["actor"] if actor else []) + (["critic1", "critic2"] if critic else [])
    params = {}
    for net in nets:
        drawn = init_params(sizes["actor" if net == "actor" else "critic"], config.layer_norm, rng)
        params.update({f"{net}.{name}": value for name, value in drawn.items()})
    return params


class _UpdateWork:
    """Per-batch-size buffers of one update, in the learner's dtype."""

    def __init__(self, batch: int, obs_dim: int, act_dim: int, dtype: np.dtype):
        self.sa = np.empty((batch, obs_dim + act_dim), dtype)  # [s | a]
        self.s2a2 = np.empty((batch, obs_dim + act_dim), dtype)  # [s' | a']
        self.spi = np.empty((batch, obs_dim + act_dim), dtype)  # [s | pi(s)]
        self.reward = np.empty((batch, 1), dtype)
        self.discount = np.empty((batch, 1), dtype)  # gamma * (1 - terminated)
        self.noise = np.empty((batch, act_dim), dtype)
        self.y = np.empty((batch, 1), dtype)
        self.td = np.empty((2, batch, 1), dtype)  # Qk(s, a) - y, k = 1, 2
        self.dq_actor = np.full((batch, 1), -1.0 / batch, dtype)  # d(-mean Q)/dQ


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
        self.update_counter = 0
        """Critic updates since the actor was (re)initialised; drives the policy delay."""
        self._work: dict[int, _UpdateWork] = {}
        self.reset()

    def _networks(self) -> dict[str, MLP]:
        return {net: getattr(self, net) for net in NETWORKS}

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
        """One TD3 update (module docstring, steps 1-5).

        Returns ``critic_loss`` (L_Q), ``q1_mean`` (the batch mean of Q1(s, a) before the step)
        and, on delayed steps, ``actor_loss`` (L_pi).
        """
        B = len(batch.reward)
        w = self._load_batch(batch)
        eps = self.rng.standard_normal((B, self.act_dim)) if smoothing_noise is None else smoothing_noise
        if eps.shape != (B, self.act_dim):
            raise ValueError(f"smoothing_noise must have shape {(B, self.act_dim)}, got {eps.shape}")
        self._target_action(w, eps)
        self._critic_target(w)
        critic_loss, q1_mean = self._critic_step(w)
        losses = {"critic_loss": critic_loss, "q1_mean": q1_mean}
        self.update_counter += 1
        if self.update_counter % self.config.policy_delay == 0:
            losses["actor_loss"] = self._actor_step(w)
            self._polyak_update()
        return losses

    def _load_batch(self, batch: Batch) -> _UpdateWork:
        """Cast the batch once into this batch size's work buffers."""
        B = len(batch.reward)
        if B not in self._work:
            self._work[B] = _UpdateWork(B, self.obs_dim, self.act_dim, self.dtype)
        w, o = self._work[B], self.obs_dim
        w.sa[:, :o] = batch.obs
        w.sa[:, o:] = batch.action
        w.spi[:, :o] = batch.obs
        w.s2a2[:, :o] = batch.next_obs
        w.reward[:, 0] = batch.reward
        np.subtract(1.0, batch.terminated, out=w.discount[:, 0], casting="same_kind")
        w.discount *= self.config.gamma
        return w

    def _target_action(self, w: _UpdateWork, eps: np.ndarray) -> None:
        """Steps 1-2: a' = clip(pi'(s') + clip(sigma_p eps, -c, c) max_action, +-max_action)."""
        cfg, noise, o = self.config, w.noise, self.obs_dim
        noise[...] = eps
        noise *= cfg.policy_noise
        clip_in_place(noise, cfg.noise_clip)
        noise *= self.max_action
        next_action = w.s2a2[:, o:]
        np.add(self.actor_target.forward(w.s2a2[:, :o]), noise, out=next_action)
        clip_in_place(next_action, self.max_action)

    def _critic_target(self, w: _UpdateWork) -> None:
        """Step 3: y = r + gamma (1 - d) min(Q1', Q2')(s', a')."""
        q = self.critics_target.forward(w.s2a2)  # (2, B, 1)
        np.minimum(q[0], q[1], out=w.y)
        w.y *= w.discount
        w.y += w.reward

    def _critic_step(self, w: _UpdateWork) -> tuple[float, float]:
        """Step 4: Adam step on L_Q. dL/dQk = 2 (Qk - y) / B (as torch's mse_loss backward).
        Returns (L_Q, mean Q1(s, a)), both before the step."""
        B, td = len(w.y), w.td
        q = self.critics.forward(w.sa)  # (2, B, 1)
        q1_mean = float(q[0].mean())
        np.subtract(q, w.y, out=td)
        loss = 0.0
        for k in (0, 1):
            loss += float(np.dot(td[k, :, 0], td[k, :, 0])) / B
        td *= 2.0 / B
        self.critics.backward(td)
        self.critic_optimizer.step()
        return loss, q1_mean

    def _actor_step(self, w: _UpdateWork) -> float:
        """Step 5: Adam step on L_pi = -mean Q1(s, pi(s)); dL/da = dQ1/da through Q1's input."""
        o = self.obs_dim
        w.spi[:, o:] = self.actor.forward(w.sa[:, :o])
        q = self.critic1.forward(w.spi)
        loss = -float(q.mean())
        # No critic parameter gradients: the critics are not stepped here.
        d_input = self.critic1.backward(w.dq_actor, param_grads=False, input_grad=True)
        self.actor.backward(d_input[:, o:])
        self.actor_optimizer.step()
        return loss

    def _polyak_update(self) -> None:
        """theta' <- tau theta + (1 - tau) theta' (Fujimoto's order), actor and both critics."""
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
        """Online and target parameters, float64, PyTorch layout (names: module docstring)."""
        return {
            f"{net}.{name}": value
            for net, mlp in self._networks().items()
            for name, value in mlp.export().items()
        }

    def set_params(self, params: dict[str, np.ndarray]) -> None:
        """Load every parameter of :meth:`get_params` (any backend's); Adam state is kept."""
        check_param_names(params, param_names(self.obs_dim, self.act_dim, self.config))
        for net in NETWORKS:
            self._load_net(net, params)

    def state_dict(self) -> dict[str, np.ndarray]:
        """Parameters, Adam moments and step counts, update counter (names: module docstring)."""
        state = self.get_params()
        for opt_name, opt, nets in self._optimizers():
            moments = {"exp_avg": opt.m, "exp_avg_sq": opt.v}
            for key, flat in moments.items():
                offset = 0
                for net in nets:
                    for name, view in getattr(self, net).p.items():
                        state[f"{opt_name}.{key}.{net}.{name}"] = (
                            flat[offset : offset + view.size].reshape(view.shape).astype(np.float64)
                        )
                        offset += view.size
            state[f"{opt_name}.step"] = np.array(opt.t, dtype=np.int64)
        state["update_counter"] = np.array(self.update_counter, dtype=np.int64)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` exactly (also one written by another backend)."""
        self.set_params({k: v for k, v in state.items() if k.split(".")[0] in NETWORKS})
        for opt_name, opt, nets in self._optimizers():
            moments = {}
            for key in ("exp_avg", "exp_avg_sq"):
                moments[key] = np.concatenate(
                    [
                        np.asarray(state[f"{opt_name}.{key}.{net}.{name}"]).ravel()
                        for net in nets
                        for name in getattr(self, net).p
                    ]
                )
            opt.load_state_dict({"m": moments["exp_avg"], "v": moments["exp_avg_sq"], "t": state[f"{opt_name}.step"]})
        self.update_counter = int(state["update_counter"])

    def _optimizers(self) -> tuple[tuple[str, Adam, tuple[str, ...]], ...]:
        """(state-dict prefix, optimiser, networks in its flat-buffer order)."""
        return (
            ("actor_optimizer", self.actor_optimizer, ("actor",)),
            ("critic_optimizer", self.critic_optimizer, ("critic1", "critic2")),
        )
