"""TD3 to read first: the update of Fujimoto, van Hoof & Meger (2018), one equation per line.

For a minibatch (s, a, r, s', d) of the replay buffer, d = 1 where s' is terminal::

    1. noise = clip(sigma_p eps, -c, c) max_action,  eps ~ N(0, I)      target policy smoothing
    2. a'    = clip(pi'(s') + noise, -max_action, max_action)
    3. y     = r + gamma (1 - d) min(Q1'(s', a'), Q2'(s', a'))            clipped double Q
    4. L_Q   = mean((Q1(s, a) - y)^2) + mean((Q2(s, a) - y)^2)          one Adam step, both critics
    5. every policy_delay-th update:                                      delayed policy update
         L_pi = -mean(Q1(s, pi(s))),  one Adam step on the actor,
         theta' <- tau theta + (1 - tau) theta'  for pi, Q1, Q2

The functions below are these equations in torch, gradients by autograd; the torch backend
(:class:`dgcrl_torch.TorchTD3`) calls them on its ``nn.Module`` networks. :class:`PlainTD3` is
the whole learner on nothing but a dict of tensors, for reading and for checking:
``tests/test_td3.py`` starts it and the fast NumPy learner (:mod:`dgcrl_ref.td3`, which
back-propagates by hand) from the same weights, feeds both the same batches and noise, and
finds every parameter equal to 1e-10 in float64.
"""
from __future__ import annotations

import numpy as np
import torch
from torch.nn import functional as F

from dgcrl_ref.learner import Batch, TD3Config


def target_action(actor_target, s2, eps, config: TD3Config, max_action: float):
    """Steps 1-2: a' = clip(pi'(s') + clip(sigma_p eps, -c, c) max_action, -max_action, max_action)."""
    noise = (eps * config.policy_noise).clamp(-config.noise_clip, config.noise_clip) * max_action
    return (actor_target(s2) + noise).clamp(-max_action, max_action)


def td_target(critic1_target, critic2_target, r, d, s2, a2, gamma: float):
    """Step 3: y = r + gamma (1 - d) min(Q1'(s', a'), Q2'(s', a'))."""
    s2a2 = torch.cat([s2, a2], dim=1)
    return r + gamma * (1 - d) * torch.min(critic1_target(s2a2), critic2_target(s2a2))


def critic_loss(critic1, critic2, s, a, y):
    """Step 4: L_Q = mean((Q1(s, a) - y)^2) + mean((Q2(s, a) - y)^2); also returns Q1(s, a)."""
    sa = torch.cat([s, a], dim=1)
    q1 = critic1(sa)
    return F.mse_loss(q1, y) + F.mse_loss(critic2(sa), y), q1


def actor_loss(actor, critic1, s):
    """Step 5: L_pi = -mean(Q1(s, pi(s)))."""
    return -critic1(torch.cat([s, actor(s)], dim=1)).mean()


@torch.no_grad()
def polyak(pairs, tau: float) -> None:
    """Step 5: theta' <- tau theta + (1 - tau) theta' for each (theta, theta') in ``pairs``."""
    for online, target in pairs:
        target.copy_(tau * online + (1 - tau) * target)


class PlainTD3:
    """TD3 on a dict of tensors named as ``get_params`` names them (:mod:`dgcrl_ref.td3_params`).

    Args:
        params: every online and target parameter, e.g. ``NumpyTD3(...).get_params()``.
        config: the hyperparameters (layer sizes follow from ``params`` and ``config.hidden``).
        max_action: the actor's action bound.
    """

    def __init__(self, params: dict[str, np.ndarray], config: TD3Config, max_action: float):
        self.config, self.max_action = config, max_action
        self.theta = {name: torch.tensor(value, requires_grad=not name.split(".")[0].endswith("_target"))
                      for name, value in params.items()}
        self.actor_optimizer = torch.optim.Adam(self._parameters("actor"), lr=config.actor_lr)
        self.critic_optimizer = torch.optim.Adam(self._parameters("critic1", "critic2"), lr=config.critic_lr)
        self.polyak_pairs = [(self.theta[name.replace("_target", "", 1)], value)
                             for name, value in self.theta.items() if name.split(".")[0].endswith("_target")]
        """(theta, theta') for every target parameter theta' and its online parameter theta."""
        self.updates = 0

    def _parameters(self, *nets: str) -> list[torch.Tensor]:
        return [value for name, value in self.theta.items() if name.split(".")[0] in nets]

    def network(self, net: str):
        """x -> Linear -> [LayerNorm] -> ReLU -> ... -> Linear, then max_action tanh for an actor."""
        n_linear = len(self.config.hidden) + 1

        def forward(x):
            for i in range(n_linear):
                x = x @ self.theta[f"{net}.{i}.weight"].T + self.theta[f"{net}.{i}.bias"]
                if i < n_linear - 1:
                    if self.config.layer_norm:  # torch's LayerNorm: biased variance, eps 1e-5
                        x = F.layer_norm(x, x.shape[-1:], self.theta[f"{net}.ln{i}.weight"],
                                         self.theta[f"{net}.ln{i}.bias"])
                    x = torch.relu(x)
            return self.max_action * torch.tanh(x) if net.startswith("actor") else x

        return forward

    def update(self, batch: Batch, eps: np.ndarray) -> None:
        """One TD3 update (steps 1-5) with the standard normal smoothing draws ``eps`` (B, act_dim)."""
        cfg, net = self.config, self.network
        s, a, s2 = torch.tensor(batch.obs), torch.tensor(batch.action), torch.tensor(batch.next_obs)
        r, d = torch.tensor(batch.reward)[:, None], torch.tensor(batch.terminated)[:, None]
        with torch.no_grad():  # y is a constant
            a2 = target_action(net("actor_target"), s2, torch.tensor(eps), cfg, self.max_action)
            y = td_target(net("critic1_target"), net("critic2_target"), r, d, s2, a2, cfg.gamma)
        loss, _ = critic_loss(net("critic1"), net("critic2"), s, a, y)
        self.critic_optimizer.zero_grad()
        loss.backward()
        self.critic_optimizer.step()
        self.updates += 1
        if self.updates % cfg.policy_delay == 0:
            self.actor_optimizer.zero_grad()
            # Also fills the critics' .grad, which the next critic step zeroes before its own.
            actor_loss(net("actor"), net("critic1"), s).backward()
            self.actor_optimizer.step()
            polyak(self.polyak_pairs, cfg.tau)

    def params(self) -> dict[str, np.ndarray]:
        """Every parameter, by name, as numpy arrays."""
        return {name: value.detach().numpy() for name, value in self.theta.items()}
