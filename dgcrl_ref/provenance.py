"""Where and with what a result was produced: the machine and the versions of the libraries
whose arithmetic it depends on (recorded in every run's summary.json and every demonstration
set's repository.json, so that a bit-for-bit comparison knows what it compares under)."""
from __future__ import annotations

import os
import platform
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

NUMERIC_PACKAGES = ("numpy", "gymnasium", "mujoco", "torch")
"""The packages whose versions can change simulated trajectories or learned weights."""


def versions() -> dict[str, str | None]:
    """Python, dgcrl-ref and :data:`NUMERIC_PACKAGES` versions (None: not installed)."""
    found: dict[str, str | None] = {"python": platform.python_version()}
    for name in ("dgcrl-ref", *NUMERIC_PACKAGES):
        try:
            found[name] = version(name)
        except PackageNotFoundError:
            found[name] = None
    return found


def differing_versions(recorded: dict, packages=NUMERIC_PACKAGES) -> dict[str, tuple]:
    """``{package: (recorded, installed)}`` for every package of ``packages`` that ``recorded``
    names and whose installed version differs (a local label such as ``+cpu`` is ignored)."""
    installed = versions()
    differ = {}
    for name in packages:
        if name in recorded and _public(recorded[name]) != _public(installed.get(name)):
            differ[name] = (recorded[name], installed.get(name))
    return differ


def _public(text: str | None) -> str | None:
    return None if text is None else text.split("+")[0]


def machine_info() -> dict:
    """Where a run ran: CPU model and count, platform, Python and NumPy versions, the BLAS
    kernel (:func:`blas`) and NumPy's SIMD targets (:func:`numpy_simd`)."""
    return {"cpu": _cpu_model(), "cpus": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": versions()["numpy"], "blas": blas(),
            "numpy_simd": numpy_simd()}


def numpy_simd() -> list[str]:
    """The SIMD targets NumPy's own loops dispatch to in this process: what ``numpy.show_runtime()``
    prints as "found" (read from the same two attributes), the CPU's minus those named in
    ``NPY_DISABLE_CPU_FEATURES``.

    Like the BLAS kernel, they change bits: under NumPy 2.4.6 the X86_V4 (AVX-512) loops of
    float64 exp, log, log1p, expm1 and power (float32 log1p, expm1, power) round otherwise than
    the X86_V3 (AVX2) ones, so the policy-gradient methods' Gaussian log-densities differ between
    an AVX-512 and an AVX2 CPU even under one BLAS kernel (SPEC.md section 3, "Bit for bit").
    """
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return [target for target in __cpu_dispatch__ if __cpu_features__.get(target)]


def differing_machine(recorded: dict | None) -> list[str]:
    """What differs, between the machine a run recorded (summary.json's ``machine``) and this
    process, that changes bits: the BLAS library or kernel and NumPy's SIMD targets, one line
    each (empty: nothing known differs; a record that lacks one says so)."""
    recorded = recorded or {}
    lines = []
    kernels = differing_blas(recorded.get("blas"))
    if kernels is not None:
        lines.append(f"OpenBLAS kernel {kernels[0] or 'not recorded'} (recorded) vs {kernels[1]} (here)")
    targets, here = recorded.get("numpy_simd"), numpy_simd()
    if targets is None:
        lines.append(f"NumPy SIMD targets not recorded; here {' '.join(here) or 'none'}")
    elif targets != here:
        lines.append(f"NumPy SIMD targets {' '.join(targets) or 'none'} (recorded) vs "
                     f"{' '.join(here) or 'none'} (here)")
    return lines


def blas() -> dict[str, str | None]:
    """The BLAS library NumPy calls, its version and the kernel it runs, as threadpoolctl reports.

    Same library versions are not enough for the same bits: OpenBLAS picks a kernel for the CPU
    at load time (SkylakeX on AVX-512 CPUs, Haswell on AVX2 ones, or the one named by
    ``OPENBLAS_CORETYPE``), and kernels sum matrix products in different orders, so a product
    can differ in its last bits from one kernel to another (SPEC.md section 3, "Bit for bit").
    ``threads``: how many threads it may use now (one during a run or a build:
    :mod:`dgcrl_ref.blas_threads`).
    """
    import numpy  # noqa: F401  (loads the BLAS library, so that threadpoolctl sees it)
    from threadpoolctl import threadpool_info

    for lib in threadpool_info():
        if lib.get("user_api") == "blas":
            return {"library": lib.get("internal_api"), "version": lib.get("version"),
                    "kernel": lib.get("architecture"), "threads": lib.get("num_threads")}
    return {"library": None, "version": None, "kernel": None, "threads": None}


def differing_blas(recorded: dict | None) -> tuple | None:
    """``(recorded kernel, kernel here)`` when a result records another BLAS library or kernel
    than this process runs (or records none: made before kernels were recorded), else None."""
    here = blas()
    if recorded is None:
        return (None, here["kernel"])
    if (recorded.get("library"), recorded.get("kernel")) != (here["library"], here["kernel"]):
        return (recorded.get("kernel"), here["kernel"])
    return None


def _cpu_model() -> str:
    cpuinfo = Path("/proc/cpuinfo")  # Linux; elsewhere platform.processor() is the best guess
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor()


def physical_memory() -> int | None:
    """Bytes of physical memory, or None where the system does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None
