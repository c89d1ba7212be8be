"""Reading a run's files: every problem is a :class:`ReportError` whose one line names the file."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from dgcrl_ref.arrays import finite_array
from dgcrl_ref.errors import UsageError


class ReportError(UsageError):
    """Bad input for the report: no runs, unreadable or inconsistent files (exit code 2)."""


def read(path: Path, load):
    """``load(path)``; an unreadable or malformed file raises ReportError naming it and saying
    why (dgcrl_ref.io's messages name the file and never pass on NumPy's pickle hints)."""
    try:
        return load(path)
    except OSError as err:
        raise ReportError(f"{path}: cannot be read ({err.strerror or err})") from err
    except ValueError as err:
        raise ReportError(str(err)) from err


def finite(path: Path, name: str, value: np.ndarray, ndim: int) -> np.ndarray:
    """``value`` as a finite float64 array of ``ndim`` dimensions, else ReportError naming ``path``."""
    try:
        return finite_array(value, name, ndim)
    except ValueError as err:
        raise ReportError(f"{path}: {err}") from err


def arrays_of(path: Path, arrays: dict, names: tuple[str, ...]) -> list[np.ndarray]:
    """The arrays ``names`` of an .npz file's contents, in order; missing ones raise ReportError."""
    missing = [name for name in names if name not in arrays]
    if missing:
        raise ReportError(f"{path}: missing {', '.join(missing)}")
    return [arrays[name] for name in names]
