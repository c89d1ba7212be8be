"""The cross-check recipe: a recorded update stream replays on the torch backend to 1e-9."""
import numpy as np
import pytest

from dgcrl_ref import crosscheck
from dgcrl_ref.learner import TD3Config, make_learner


def test_record_then_replay_on_numpy_is_exact(tmp_path):
    path = tmp_path / "stream.npz"
    crosscheck.record(path, "hopper", updates=12, batch_size=8, hidden=(16, 16))
    meta, stream, initial, final = crosscheck.load_stream(path)
    assert stream["obs"].shape == (12, 8, 11) and "actor.0.weight" in initial
    config = TD3Config(**{**meta["config"], "hidden": tuple(meta["config"]["hidden"])})
    learner = make_learner("numpy", 11, 3, 1.0, config, np.random.default_rng(123))
    diffs = crosscheck.replay(path, learner)
    assert len(diffs) == len(final) and max(diffs.values()) == 0.0


def test_replay_on_torch_agrees_to_1e9(tmp_path):
    pytest.importorskip("torch", reason="the torch backend needs torch")
    path = tmp_path / "stream.npz"
    assert crosscheck.main(["record", str(path), "--updates", "30", "--batch", "16",
                            "--hidden", "32", "24"]) == 0
    meta, *_ = crosscheck.load_stream(path)
    config = TD3Config(**{**meta["config"], "hidden": tuple(meta["config"]["hidden"])})
    learner = make_learner("torch", 2, 2, 0.1, config, np.random.default_rng(0))
    diffs = crosscheck.replay(path, learner)
    assert max(diffs.values()) < 1e-9


def test_a_wrong_implementation_is_caught(tmp_path):
    path = tmp_path / "stream.npz"
    crosscheck.record(path, "navigation", updates=6, batch_size=8, hidden=(8,))
    meta, *_ = crosscheck.load_stream(path)
    config = TD3Config(**{**meta["config"], "hidden": (8,), "tau": 0.5})  # a different tau
    learner = make_learner("numpy", 2, 2, 0.1, config, np.random.default_rng(0))
    assert max(crosscheck.replay(path, learner).values()) > 1e-6


def test_foreign_file_is_refused(tmp_path):
    path = tmp_path / "x.npz"
    np.savez(path, a=np.zeros(3))
    with pytest.raises(ValueError, match="cross-check stream"):
        crosscheck.load_stream(path)


def test_every_option_of_record_says_what_it_does():
    subcommands = next(a for a in crosscheck._parser()._actions if a.dest == "command")
    record = subcommands.choices["record"]
    assert all(action.help for action in record._actions)
