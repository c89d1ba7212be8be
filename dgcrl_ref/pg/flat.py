"""One flat parameter vector per policy: what MAML's inner step, gradient clipping and copies
between policies (LLIRL's ``load_state_dict``) work on."""
from __future__ import annotations

import numpy as np


class FlatParameters:
    """A policy whose parameters all live in one vector :attr:`params` (and gradients in
    :attr:`grads`, same layout); subclasses set both in ``__init__``."""

    params: np.ndarray
    grads: np.ndarray

    def flat(self) -> np.ndarray:
        """A copy of all parameters as one vector."""
        return self.params.copy()

    def set_flat(self, theta: np.ndarray) -> None:
        """Write all parameters from one vector of the :meth:`flat` layout."""
        theta = np.asarray(theta)
        if theta.shape != self.params.shape:
            raise ValueError(f"expected a flat vector of shape {self.params.shape}, got {theta.shape}")
        self.params[:] = theta

    def copy_from(self, other: "FlatParameters") -> None:
        """Take another policy's parameters (LLIRL's ``load_state_dict`` between policies,
        ``baselines.py``:169)."""
        self.set_flat(other.params)
