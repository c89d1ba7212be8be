"""TD3's parameters as every backend names, initialises and saves them.

Networks (hidden widths and LayerNorm from :class:`~dgcrl_ref.learner.TD3Config`)::

    actor   pi(s)      : obs_dim -> hidden -> act_dim, head max_action * tanh
    critics Q1, Q2(s,a): obs_dim + act_dim (input concat(s, a)) -> hidden -> 1, identity head
    targets pi', Q1', Q2': copies at initialisation, then Polyak averages

Parameter names (``get_params``): ``"{net}.{param}"`` with ``net`` one of :data:`NETWORKS` and
``param`` as in :func:`dgcrl_ref.mlp.param_layout`: ``"{i}.weight"`` / ``"{i}.bias"`` for Linear
``i`` (0 = first, len(hidden) = output; weight shape (out, in) as torch) and ``"ln{i}.weight"`` /
``"ln{i}.bias"`` for the LayerNorm after hidden Linear ``i``. E.g. ``actor.0.weight``,
``actor.ln0.weight``, ``critic2_target.2.bias``.

``state_dict`` adds, as arrays (float64 moments, int64 counts), for each Adam of
:data:`OPTIMIZERS` and each parameter ``name`` of the networks it steps::

    {optimizer}.exp_avg.{name}, {optimizer}.exp_avg_sq.{name}, {optimizer}.step

and ``update_counter``; so a state dict written by one backend loads into another.
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.learner import TD3Config
from dgcrl_ref.mlp import init_params, param_layout

NETWORKS = ("actor", "critic1", "critic2", "actor_target", "critic1_target", "critic2_target")
"""Network names, in the order of ``get_params``."""

OPTIMIZERS = {"actor_optimizer": ("actor",), "critic_optimizer": ("critic1", "critic2")}
"""Each Adam (its state-dict prefix, also the learner's attribute) -> the networks it steps, in
the order of its parameters: one Adam over both critics, as over Fujimoto et al.'s twin-critic
module."""

MOMENTS = {"exp_avg": "m", "exp_avg_sq": "v"}
"""torch.optim.Adam's names of the first and second moments (:class:`dgcrl_ref.adam.Adam`'s m, v)."""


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


def optimizer_params(names: dict[str, tuple[int, ...]], optimizer: str) -> dict[str, tuple[int, ...]]:
    """The parameters (name -> shape, from :func:`param_names`) that ``optimizer`` steps, in its order."""
    return {name: shape for name, shape in names.items() if name.split(".")[0] in OPTIMIZERS[optimizer]}


def optimizer_state(optimizer: str, moments: dict[str, dict[str, np.ndarray]], step: int) -> dict[str, np.ndarray]:
    """The state-dict entries of one Adam, from ``moments[moment][name]`` (moment in :data:`MOMENTS`)."""
    state = {f"{optimizer}.{moment}.{name}": np.asarray(value, dtype=np.float64)
             for moment, values in moments.items() for name, value in values.items()}
    state[f"{optimizer}.step"] = np.array(step, dtype=np.int64)
    return state


def read_optimizer_state(
    state: dict[str, np.ndarray], optimizer: str, names
) -> tuple[dict[str, dict[str, np.ndarray]], int]:
    """The inverse of :func:`optimizer_state` for the parameter ``names`` (in the optimiser's
    order): (moments[moment][name], step)."""
    moments = {moment: {name: np.asarray(state[f"{optimizer}.{moment}.{name}"]) for name in names}
               for moment in MOMENTS}
    return moments, int(state[f"{optimizer}.step"])
