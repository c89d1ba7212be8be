"""Open-format, atomic file writes: arrays as .npz (never pickled), metadata as JSON."""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

_UMASK = os.umask(0)
os.umask(_UMASK)


_TEMP_SUFFIX = ".tmp"


def is_unfinished_write(path: Path) -> bool:
    """Whether ``path`` is the temporary file of an atomic write that never reached its rename
    (the process was killed in between): ``.NAME.XXXXXXXX.tmp``. It holds nothing of a result."""
    name = Path(path).name
    return name.startswith(".") and name.endswith(_TEMP_SUFFIX)


def _atomic_write(path: Path, write) -> None:
    """Write through ``write(fileobj)`` to a temporary file beside ``path``, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=_TEMP_SUFFIX)
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600 files; results are for sharing
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save_npz(path: Path, arrays: dict[str, np.ndarray], compressed: bool = False) -> None:
    """Atomically save named arrays (``compressed``: deflated, for files that are kept and
    shared, such as results.npz); object arrays are refused (they would need pickle)."""
    for name, value in arrays.items():
        if np.asarray(value).dtype == object:
            raise TypeError(f"array {name!r} has dtype object, which .npz can only store pickled")
    save = np.savez_compressed if compressed else np.savez
    _atomic_write(Path(path), lambda f: save(f, **arrays))


ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
""".npz files are zip archives: a local file header, or the end record of an empty archive."""


def load_npz(path: Path) -> dict[str, np.ndarray]:
    """Load every array of an .npz without ever unpickling.

    Anything but a readable archive of plain arrays raises ValueError naming the file and what
    is wrong with it (not an archive, truncated or damaged, an object array); a missing file
    raises FileNotFoundError.
    """
    path = Path(path)
    with open(path, "rb") as f:
        head = f.read(4)
    if head not in ZIP_MAGIC:
        raise ValueError(f"{path}: not an .npz array file (it is not a zip archive)")
    try:
        with np.load(path, allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    except ValueError as err:
        if "pickle" in str(err).lower():  # numpy's words for an object array
            raise ValueError(f"{path}: holds an object array, which would need pickle; "
                             "dgcrl_ref stores and loads plain arrays only") from err
        raise ValueError(f"{path}: damaged .npz array file ({err})") from err
    except Exception as err:  # zipfile.BadZipFile, zlib.error, EOFError, OSError: a damaged archive
        raise ValueError(f"{path}: damaged or truncated .npz array file "
                         f"({type(err).__name__})") from err


def save_bytes(path: Path, data: bytes) -> None:
    """Atomically write raw bytes (tables, figures)."""
    _atomic_write(Path(path), lambda f: f.write(data))


def save_json(path: Path, obj: Any) -> None:
    """Atomically write ``obj`` as indented JSON."""
    text = json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n"
    _atomic_write(Path(path), lambda f: f.write(text.encode()))


def load_json(path: Path) -> Any:
    """Read JSON; errors name the file."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: not valid JSON ({err})") from err


def unwritable_reason(path: Path) -> str | None:
    """Why files cannot be created at ``path`` (None if they can): a file stands in the way, or
    the nearest existing folder refuses a trial file (the test is made, not guessed from bits)."""
    for place in (Path(path), *Path(path).parents):
        if place.exists():
            if not place.is_dir():
                return f"{place} is a file, not a directory"
            try:
                with tempfile.TemporaryFile(dir=place):
                    return None
            except OSError as err:
                return f"{place} cannot be written ({err.strerror or err})"
    return None

