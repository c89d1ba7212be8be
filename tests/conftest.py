"""Test settings: Hypothesis profiles and the session's small demonstration repositories."""
import os

import pytest


def _hypothesis_profiles() -> None:
    """Load the Hypothesis profile of this machine (``ci`` under CI), where Hypothesis is
    installed: the notebooks extra runs tests/test_notebooks.py without it."""
    try:
        from hypothesis import HealthCheck, settings
    except ImportError:
        return
    settings.register_profile(
        "default", deadline=None, max_examples=100, suppress_health_check=[HealthCheck.too_slow]
    )
    settings.register_profile(
        "ci", deadline=None, max_examples=60, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
    )
    settings.load_profile("ci" if os.environ.get("CI") else "default")


_hypothesis_profiles()


def _one_blas_thread() -> None:
    """One BLAS thread for the whole session, as every run and build has (dgcrl_ref.blas_threads):
    many tests drive the learner directly, and its products are small, so on a 2-core machine a
    second thread mostly waits (measured beside two background jobs: 15 training episodes of a
    64x64 learner took 4.2 s at one thread, 170 s at two). Tests that need another count set it
    themselves (tests/test_blas_threads.py)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")


_one_blas_thread()

@pytest.fixture(scope="session")
def demos(tmp_path_factory):
    """A small initial repository per navigation version (2 default tasks, 2 episodes each)."""
    from dgcrl_ref.initial_demos import build_initial_repository

    root = tmp_path_factory.mktemp("demos")
    for version in (1, 2, 3):
        build_initial_repository(f"navigation-v{version}", episodes=2, tasks=2).save(root / f"v{version}")
    return root
