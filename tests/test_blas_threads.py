"""Runs and builds compute with one BLAS thread, whatever the caller's NumPy is set to."""
import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from dgcrl_ref.blas_threads import BLAS_THREADS, fixed_blas_threads
from dgcrl_ref.initial_demos import build_initial_repository


def blas_threads() -> int:
    return next(lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas")


def test_the_limit_holds_inside_and_the_caller_keeps_its_own():
    seen = []
    limited = fixed_blas_threads(lambda: seen.append(blas_threads()))
    with threadpool_limits(limits=2, user_api="blas"):
        limited()
        assert blas_threads() == 2
    assert seen == [BLAS_THREADS]


def test_a_build_is_the_same_whatever_the_callers_thread_count():
    """Six episodes are enough for TD3's float32 minibatch products to run (and, unlimited, for
    two threads to build other demonstrations than one: measured with OpenBLAS 0.3.31)."""
    builds = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            builds.append(list(build_initial_repository("navigation-v2", episodes=6, tasks=1, seed=0)))
    assert len(builds[0]) == len(builds[1]) > 1
    for x, y in zip(*builds):
        np.testing.assert_array_equal(x.actions, y.actions)


def test_a_set_records_the_thread_count_it_was_built_with():
    repository = build_initial_repository("navigation-v1", episodes=1, tasks=1, seed=0)
    assert repository.provenance["blas"]["threads"] == BLAS_THREADS
