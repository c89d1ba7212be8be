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

@pytest.fixture(scope="session")
def demos(tmp_path_factory):
    """A small initial repository per navigation version (2 default tasks, 2 episodes each)."""
    from dgcrl_ref.initial_demos import build_initial_repository

    root = tmp_path_factory.mktemp("demos")
    for version in (1, 2, 3):
        build_initial_repository(f"navigation-v{version}", episodes=2, tasks=2).save(root / f"v{version}")
    return root
