"""Gradient-norm clipping, on every update of the LLIRL learners (REINFORCE, PPO, MAML's outer
step): ``torch.nn.utils.clip_grad_norm_(parameters, 1.0)``, LLIRL ``myrllib/algorithms/reinforce.py``
line 70 and ``ppo.py`` line 84, called with ``clip=True`` by every caller.

On one flat gradient vector g::

    g <- g min(1, c / (||g||_2 + 1e-6)),   c = 1.0

torch takes the 2-norm of the per-tensor norms, which on one flat vector is ||g||_2 up to
rounding; the 1e-6 means even a gradient of norm exactly c is scaled (slightly) down.
"""
from __future__ import annotations

import numpy as np

MAX_GRAD_NORM = 1.0
"""c, the largest gradient norm (LLIRL: ``clip_grad_norm_(..., 1.0)``)."""
NORM_EPS = 1e-6
"""Added to the norm in torch's scale max_norm / (norm + 1e-6)."""


def clip_grad_norm(grad: np.ndarray, max_norm: float = MAX_GRAD_NORM) -> float:
    """Scale ``grad`` in place as above; returns ||g||_2 before clipping."""
    norm = float(np.linalg.norm(grad))
    grad *= min(1.0, max_norm / (norm + NORM_EPS))
    return norm
