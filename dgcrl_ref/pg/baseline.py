"""The linear feature baseline (Duan et al. 2016, supplementary 2) of the LLIRL code's PPO.

A batch is time-major: observations s of shape (H, B, n), a mask m of shape (H, B) that is 1 on
the steps an episode reached and 0 after it ended. With k_t = sum_{t' <= t} m_t' the step count
(1, 2, ... along an episode) and a_t = k_t / 100, each step's feature vector is (2n + 4 entries)::

    x_t = m_t * (s_t, s_t^2, a_t, a_t^2, a_t^3, 1)

(every entry is 0 on the steps after an episode ended). With X the (H B, 2n + 4) matrix of
all x_t and y the discounted returns-to-go (:func:`dgcrl_ref.pg.gae.returns_to_go`), the fit is
ridge regression through the normal equations::

    (X^T X + lambda I) w = X^T y,     lambda = 1e-5

and the value of a step is V_t = x_t . w. Rows of the padded steps are 0 and add nothing to
X^T X or X^T y. If the solver fails, lambda grows by 10 and the fit is tried again, 5 tries in all.

Solver. The LLIRL code calls ``torch.lstsq(X^T y, X^T X + lambda I)``, i.e. LAPACK ``gels``:
a QR factorisation of the square matrix A = X^T X + lambda I, then a triangular solve that fails
(torch raises RuntimeError, which the retry loop catches) when a diagonal entry of R is exactly
0. For a square A of full rank the least-squares problem min ||A w - b|| has the one solution
w = A^{-1} b, so ``numpy.linalg.lstsq(A, b)`` (LAPACK ``gelsd``, SVD) returns the same w up to
rounding; A is symmetric positive definite whenever lambda > 0, so in practice the first try
succeeds in both. ``gelsd`` itself never fails on a singular A (it returns the minimum-norm
solution), so the retry test is gels's own: an exact 0 on the diagonal of A's QR factor R.

The baseline keeps no state between iterations: every fit starts again from lambda = 1e-5 and
overwrites w (the LLIRL code refits it on each batch before using it).
"""
from __future__ import annotations

import numpy as np

REG_COEFF = 1e-5
"""Initial ridge coefficient lambda (llirl myrllib/baselines/baseline.py:12)."""
REG_GROWTH = 10.0
"""Added to lambda after a failed solve (baseline.py:47)."""
TRIES = 5
"""Solves tried before giving up (baseline.py:39)."""
TIME_SCALE = 100.0
"""Divisor of the step count in the time features, a constant, not the horizon (baseline.py:27)."""


def feature_size(obs_dim: int) -> int:
    """2 n + 4: s, s^2, three powers of the time feature, a constant (baseline.py:21)."""
    return 2 * int(obs_dim) + 4


def features(obs: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """x of shape (H, B, 2n + 4) from observations (H, B, n) and mask (H, B) (baseline.py:23-29).

    x = m * (s, s^2, a, a^2, a^3, 1), a = cumsum_t(m) / 100: the step count starts at 1.
    """
    obs = np.asarray(obs)
    dtype = np.result_type(obs.dtype, np.float32)
    m = np.asarray(mask, dtype=dtype)[..., None]
    s = obs.astype(dtype, copy=False) * m
    a = np.cumsum(m, axis=0) * m / TIME_SCALE
    return np.concatenate([s, s**2, a, a**2, a**3, m], axis=-1)


def is_singular(A: np.ndarray) -> bool:
    """gels's failure test: the QR factor R of A has an exactly zero diagonal entry."""
    r = np.linalg.qr(A, mode="r")
    return bool(np.any(np.diagonal(r) == 0))


def solve_normal_equations(XtX: np.ndarray, Xty: np.ndarray, reg_coeff: float = REG_COEFF) -> np.ndarray:
    """w with (X^T X + lambda I) w = X^T y, lambda = reg_coeff, + 10 per failed try (baseline.py:37-52)."""
    eye = np.eye(XtX.shape[0], dtype=XtX.dtype)
    for _ in range(TRIES):
        A = XtX + reg_coeff * eye
        if not is_singular(A):
            w, *_ = np.linalg.lstsq(A, Xty, rcond=None)
            return w
        reg_coeff += REG_GROWTH
    raise np.linalg.LinAlgError(
        "LinearFeatureBaseline: X^T X + lambda I is singular for every lambda tried "
        f"(last {reg_coeff}); the design matrix is not full rank"
    )


class LinearFeatureBaseline:
    """V_t = x_t . w, refitted by ridge least squares on every batch; see the module docstring."""

    def __init__(self, obs_dim: int, reg_coeff: float = REG_COEFF):
        self.obs_dim = int(obs_dim)
        self.reg_coeff = float(reg_coeff)
        # w starts at 0 (baseline.py:17); it is always refitted before use.
        self.weights = np.zeros(feature_size(self.obs_dim))

    @property
    def feature_size(self) -> int:
        return feature_size(self.obs_dim)

    def features(self, obs: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """x of shape (H, B, 2n + 4); :func:`features`."""
        if np.shape(obs)[-1] != self.obs_dim:
            raise ValueError(f"observations have {np.shape(obs)[-1]} entries, the baseline {self.obs_dim}")
        return features(obs, mask)

    def fit(self, obs: np.ndarray, returns: np.ndarray, mask: np.ndarray) -> None:
        """w = (X^T X + lambda I)^{-1} X^T y over all H B steps (baseline.py:31-53)."""
        X = self.features(obs, mask).reshape(-1, self.feature_size)
        y = np.asarray(returns, dtype=X.dtype).reshape(-1)
        self.weights = solve_normal_equations(X.T @ X, X.T @ y, self.reg_coeff)

    def predict(self, obs: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """V of shape (H, B): x_t . w, 0 on the padded steps (baseline.py:55-57)."""
        return self.features(obs, mask) @ self.weights
