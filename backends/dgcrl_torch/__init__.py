"""The ``torch`` backend: the TD3 equations of :mod:`dgcrl_torch.plain` on torch.nn modules.

Same networks as the NumPy backend (Linear -> [LayerNorm] -> ReLU, tanh * max_action head for
the actor), same parameter and state names (:mod:`dgcrl_ref.td3_params`), same update order,
one Adam over the actor and one over both critics. Every random draw comes from the numpy ``rng``: the initial
weights are drawn by :func:`dgcrl_ref.td3_params.initial_params` and copied in, exploration and
smoothing noise are numpy draws moved to the device, so one seed does the same thing in both
backends (up to floating point rounding of the different kernels).

torch is imported here only, so the NumPy core never needs it.
"""
from __future__ import annotations

import numpy as np
import torch
from torch import nn

from dgcrl_ref.learner import Batch, TD3Config, add_exploration_noise
from dgcrl_ref import td3_params
from dgcrl_torch.plain import actor_loss, critic_loss, polyak, target_action, td_target

_DTYPES = {"float32": torch.float32, "float64": torch.float64}


class TorchMLP(nn.ModuleDict):
    """Linear -> [LayerNorm] -> ReLU ... Linear -> head; children named as param_layout.

    ``nn.ModuleDict`` keys ``"0", "ln0", "1", ...`` give parameter names ``0.weight``,
    ``ln0.weight`` ..., exactly :func:`dgcrl_ref.mlp.param_layout`.
    """

    def __init__(self, sizes: tuple[int, ...], layer_norm: bool, max_action: float | None):
        layers = {}
        for i in range(len(sizes) - 1):
            layers[str(i)] = nn.Linear(sizes[i], sizes[i + 1])
            if layer_norm and i < len(sizes) - 2:
                layers[f"ln{i}"] = nn.LayerNorm(sizes[i + 1])  # eps 1e-5, affine: torch defaults
        super().__init__(layers)
        self.n_linear = len(sizes) - 1
        self.max_action = max_action

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for i in range(self.n_linear - 1):
            x = self[str(i)](x)
            if f"ln{i}" in self:
                x = self[f"ln{i}"](x)
            x = torch.relu(x)
        x = self[str(self.n_linear - 1)](x)
        return x if self.max_action is None else torch.tanh(x) * self.max_action


class TorchTD3:
    """TD3 learner implementing :class:`dgcrl_ref.learner.Learner` with PyTorch.

    Args:
        device: "cpu" or "cuda" (any torch device string).
    """

    @staticmethod
    def check_device(device: str) -> None:
        """Refuse (ValueError) a device string torch cannot parse or a device this machine lacks."""
        try:
            parsed = torch.device(device)
        except (RuntimeError, TypeError) as err:
            raise ValueError(f"{device!r} is not a torch device (examples: cpu, cuda, cuda:1)") from err
        if parsed.type == "cuda":
            if not torch.cuda.is_available():
                raise ValueError(f"device {device!r}: CUDA is not available to torch on this machine")
            if parsed.index is not None and parsed.index >= torch.cuda.device_count():
                raise ValueError(f"device {device!r}: this machine has {torch.cuda.device_count()} CUDA device(s)")
        elif parsed.type == "mps" and not torch.backends.mps.is_available():
            raise ValueError(f"device {device!r}: MPS is not available to torch on this machine")
        elif parsed.type not in ("cpu", "cuda", "mps"):
            raise ValueError(f"device {device!r}: the torch backend runs on cpu, cuda or mps")

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        max_action: float,
        config: TD3Config,
        rng: np.random.Generator,
        device: str = "cpu",
    ):
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.max_action = float(max_action)
        self.config = config
        self.rng = rng
        self.device = torch.device(device)
        self.dtype = _DTYPES[config.dtype]
        sizes = td3_params.network_sizes(self.obs_dim, self.act_dim, config.hidden)
        for net in td3_params.NETWORKS:
            head = self.max_action if net.startswith("actor") else None
            mlp = TorchMLP(sizes["actor" if head else "critic"], config.layer_norm, head)
            setattr(self, net, mlp.to(self.device, self.dtype))
            if net.endswith("target"):
                mlp.requires_grad_(False)
        self._polyak_pairs = [(p, p_target) for net in ("actor", "critic1", "critic2")
                              for p, p_target in zip(getattr(self, net).parameters(),
                                                     getattr(self, f"{net}_target").parameters())]
        self.update_counter = 0
        self.reset()

    def _networks(self) -> dict[str, TorchMLP]:
        return {net: getattr(self, net) for net in td3_params.NETWORKS}

    def _tensor(self, array: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(np.asarray(array), dtype=self.dtype, device=self.device)

    # ---------------------------------------------------------------------------- acting
    @torch.no_grad()
    def act(self, obs: np.ndarray, noise_std: float = 0.0) -> np.ndarray:
        """pi(s) for (obs_dim,) or (n, obs_dim), float64; optional clipped Gaussian noise."""
        obs = np.asarray(obs)
        if obs.shape[-1:] != (self.obs_dim,) or obs.ndim > 2:
            raise ValueError(f"obs must have shape ({self.obs_dim},) or (n, {self.obs_dim}), got {obs.shape}")
        action = self.actor(self._tensor(obs.reshape(-1, self.obs_dim))).cpu().numpy().astype(np.float64)
        if noise_std > 0:
            add_exploration_noise(action, noise_std, self.max_action, self.rng)
        return action[0] if obs.ndim == 1 else action

    # ---------------------------------------------------------------------------- learning
    def update(self, batch: Batch, smoothing_noise: np.ndarray | None = None) -> dict[str, float]:
        """One TD3 update: the equations of :mod:`dgcrl_torch.plain` on this learner's networks."""
        cfg = self.config
        B = len(batch.reward)
        eps = self.rng.standard_normal((B, self.act_dim)) if smoothing_noise is None else smoothing_noise
        if eps.shape != (B, self.act_dim):
            raise ValueError(f"smoothing_noise must have shape {(B, self.act_dim)}, got {eps.shape}")
        s, a, s2 = self._tensor(batch.obs), self._tensor(batch.action), self._tensor(batch.next_obs)
        r = self._tensor(batch.reward).reshape(B, 1)
        d = self._tensor(batch.terminated).reshape(B, 1)
        with torch.no_grad():
            a2 = target_action(self.actor_target, s2, self._tensor(eps), cfg, self.max_action)
            y = td_target(self.critic1_target, self.critic2_target, r, d, s2, a2, cfg.gamma)
        loss_q, q1 = critic_loss(self.critic1, self.critic2, s, a, y)
        self.critic_optimizer.zero_grad(set_to_none=True)
        loss_q.backward()
        self.critic_optimizer.step()
        loss, q1_mean = torch.stack([loss_q.detach(), q1.detach().mean()]).tolist()  # one sync
        losses = {"critic_loss": loss, "q1_mean": q1_mean}
        self.update_counter += 1
        if self.update_counter % cfg.policy_delay == 0:
            loss_pi = actor_loss(self.actor, self.critic1, s)
            actor_params = list(self.actor.parameters())
            # Gradient into the actor only (the critics are not stepped here).
            for p, g in zip(actor_params, torch.autograd.grad(loss_pi, actor_params)):
                p.grad = g
            self.actor_optimizer.step()
            losses["actor_loss"] = loss_pi.item()
            polyak(self._polyak_pairs, cfg.tau)
        return losses

    # ---------------------------------------------------------------------------- state
    def reset(self, actor: bool = True, critic: bool = True) -> None:
        """Fresh weights from ``rng`` (drawn as NumpyTD3 does), targets copied, Adam zeroed."""
        fresh = td3_params.initial_params(self.obs_dim, self.act_dim, self.config, self.rng, actor, critic)
        parts = (["actor"] if actor else []) + (["critic1", "critic2"] if critic else [])
        for net in parts:
            self._load_net(net, fresh, net)
            self._load_net(f"{net}_target", fresh, net)
        if actor:
            self.actor_optimizer = self._new_actor_optimizer()
            self.update_counter = 0
        if critic:
            self.critic_optimizer = self._new_critic_optimizer()

    def _new_actor_optimizer(self) -> torch.optim.Adam:
        return torch.optim.Adam(self.actor.parameters(), lr=self.config.actor_lr)

    def _new_critic_optimizer(self) -> torch.optim.Adam:
        # One Adam over both critics, as Fujimoto's twin-critic module.
        return torch.optim.Adam([*self.critic1.parameters(), *self.critic2.parameters()], lr=self.config.critic_lr)

    @torch.no_grad()
    def _load_net(self, net: str, params: dict[str, np.ndarray], source: str) -> None:
        for name, p in getattr(self, net).named_parameters():
            value = np.asarray(params[f"{source}.{name}"])
            if tuple(value.shape) != tuple(p.shape):
                raise ValueError(f"{source}.{name}: expected shape {tuple(p.shape)}, got {value.shape}")
            p.copy_(self._tensor(value))

    def get_params(self) -> dict[str, np.ndarray]:
        """Online and target parameters, float64, PyTorch layout (names: dgcrl_ref.td3)."""
        return {
            f"{net}.{name}": p.detach().cpu().numpy().astype(np.float64)
            for net, mlp in self._networks().items()
            for name, p in mlp.named_parameters()
        }

    def set_params(self, params: dict[str, np.ndarray]) -> None:
        """Load every parameter of :meth:`get_params` (any backend's); Adam state is kept."""
        td3_params.check_param_names(params, td3_params.param_names(self.obs_dim, self.act_dim, self.config))
        for net in td3_params.NETWORKS:
            self._load_net(net, params, net)

    def _optimizer_params(self, optimizer: str) -> dict[str, nn.Parameter]:
        """The parameters ``optimizer`` steps, by their exported names, in its order."""
        return {f"{net}.{name}": p for net in td3_params.OPTIMIZERS[optimizer]
                for name, p in getattr(self, net).named_parameters()}

    def state_dict(self) -> dict[str, np.ndarray]:
        """Same keys and meaning as :meth:`dgcrl_ref.td3.NumpyTD3.state_dict`."""
        state = self.get_params()
        for optimizer in td3_params.OPTIMIZERS:
            adam, params = getattr(self, optimizer), self._optimizer_params(optimizer)
            # torch creates a parameter's state at its first step: until then moments are 0.
            moments = {moment: {name: adam.state[p][moment].cpu().numpy() if p in adam.state
                                else np.zeros(tuple(p.shape)) for name, p in params.items()}
                       for moment in td3_params.MOMENTS}
            steps = [int(adam.state[p]["step"]) for p in params.values() if p in adam.state]
            state.update(td3_params.optimizer_state(optimizer, moments, steps[0] if steps else 0))
        state["update_counter"] = np.array(self.update_counter, dtype=np.int64)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` exactly (also one written by NumpyTD3)."""
        self.set_params({k: v for k, v in state.items() if k.split(".")[0] in td3_params.NETWORKS})
        self.actor_optimizer = self._new_actor_optimizer()
        self.critic_optimizer = self._new_critic_optimizer()
        for optimizer in td3_params.OPTIMIZERS:
            adam, params = getattr(self, optimizer), self._optimizer_params(optimizer)
            moments, step = td3_params.read_optimizer_state(state, optimizer, params)
            if step == 0:
                continue  # a fresh optimiser: torch creates the state at the first step
            for name, p in params.items():
                adam.state[p] = {"step": torch.tensor(float(step)),
                                 **{moment: self._tensor(values[name]) for moment, values in moments.items()}}
        self.update_counter = int(state["update_counter"])
