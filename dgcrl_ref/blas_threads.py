"""One BLAS thread for every computation whose bits are recorded (runs and demonstration sets).

OpenBLAS shares a single-precision matrix product between its threads by splitting it into
blocks, and how it splits depends on the thread count, so the same product of float32 matrices
can differ in its last bits between one thread and two. Measured with OpenBLAS 0.3.31 (Haswell
kernel): ``(100, 256) @ (256, 256)`` float32 differs by up to 3e-5 between 1 and 2 threads,
and a navigation-v2 set built at one thread was not rebuilt bit for bit at two. Learning turns
such differences into other trajectories, so the thread count is part of what a seed means.

We fix it at one thread, whatever ``OPENBLAS_NUM_THREADS`` says: the networks are small (a
batch of 100 through 256-unit layers), so a second thread buys little, and a sweep runs one
point per core anyway. The limit holds only while a run or a build is in progress; the caller's
NumPy is left as it was.
"""
from __future__ import annotations

from threadpoolctl import threadpool_limits

BLAS_THREADS = 1
"""Threads the BLAS library may use while a run or a build computes (see the module docstring)."""


def fixed_blas_threads(function):
    """Decorate ``function`` so that it runs with :data:`BLAS_THREADS` BLAS threads."""
    return threadpool_limits.wrap(limits=BLAS_THREADS, user_api="blas")(function)
