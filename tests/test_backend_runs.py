"""A short DGCRL navigation run gives the same curves under the numpy and torch backends."""
import numpy as np
import pytest

from dgcrl_ref import runner
from dgcrl_ref.config import resolve_config
from dgcrl_ref.repository import Repository

pytest.importorskip("torch", reason="the torch backend needs torch")


def test_dgcrl_curves_agree_across_backends_in_float64(tmp_path, demos):
    results = {}
    for backend in ("numpy", "torch"):
        config = resolve_config("navigation-v3", "dgcrl", 6, tasks=2, episodes=4,
                                       hidden=(32, 32), batch_size=32, dtype="float64",
                                       backend=backend, demos=str(demos / "v3"))
        runner.run(config, tmp_path / backend)
        results[backend] = runner.load_results(tmp_path / backend)
    for key in ("learning_curves", "p_end_of_task", "p_final"):
        np.testing.assert_allclose(results["torch"][key], results["numpy"][key], rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(results["torch"]["horizons"], results["numpy"]["horizons"])
    sizes = [len(Repository.load(tmp_path / b / "repository")) for b in ("numpy", "torch")]
    assert sizes[0] == sizes[1]
