"""The one input check of the evaluation code: a non-empty, finite, real float64 array.

Used by :mod:`dgcrl_ref.metrics` (per-run arrays), :mod:`dgcrl_ref.stats` (score matrices) and
:mod:`dgcrl_ref.report` (the arrays of ``results.npz``); each caller names what it checks, and
the report adds the file name to the message.
"""
from __future__ import annotations

import numpy as np


def _describe(ndim: int, at_least: bool) -> str:
    return f"at least {ndim}-D" if at_least else f"{ndim}-D"


def finite_array(values, name: str, ndim: int, *, at_least: bool = False) -> np.ndarray:
    """``values`` as float64 with ``ndim`` dimensions (or more, ``at_least``), else ValueError.

    Refused: the wrong number of dimensions, no elements, a non-real dtype (strings, objects,
    booleans, complex numbers) and any NaN or infinity. Integers are converted exactly as NumPy
    converts them to float64.
    """
    arr = np.asarray(values)
    if arr.ndim < ndim or (arr.ndim > ndim and not at_least):
        raise ValueError(f"{name} must be {_describe(ndim, at_least)}, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty (shape {arr.shape})")
    real = np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
    if not real:
        raise ValueError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr
