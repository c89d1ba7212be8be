"""The noise scale: noise values read as fractions of the action bound (``bound``) or as action
units, as the released code adds them (``absolute``)."""
import dataclasses
import json

import numpy as np
import pytest

from dgcrl_ref import cli, runner
from dgcrl_ref.config import RunConfig, RunError, curriculum_config, resolve_config
from dgcrl_ref.initial_demos import build_initial_repository, set_noise_scale
from dgcrl_ref.io import load_npz
from dgcrl_ref.learner import noise_unit, with_noise_unit
from dgcrl_ref.presets import get_preset

TINY = dict(tasks=2, episodes=3, hidden=(16, 16), batch_size=32)


def test_noise_unit():
    assert noise_unit("bound", 0.1) == 1.0
    assert noise_unit("absolute", 0.1) == pytest.approx(10.0)
    assert noise_unit("absolute", 1.0) == 1.0
    with pytest.raises(ValueError, match="unknown noise scale 'relative'"):
        noise_unit("relative", 1.0)


@pytest.mark.parametrize("env, bound", [("navigation-v1", 0.1), ("hopper", 1.0)])
def test_absolute_noise_is_action_units(env, bound):
    """The released code's values in action units: navigation's 0.08 - 0.07 e / E schedule and
    sigma_p = c = 0.02 are 0.8 and 0.2 of its bound 0.1; on MuJoCo (bound 1) the scales agree."""
    pytest.importorskip("mujoco") if env == "hopper" else None
    config = resolve_config(env, "dgcrl")  # the default: absolute
    plain = resolve_config(env, "dgcrl", noise_scale="bound")
    curriculum, plain_curriculum = curriculum_config(config), curriculum_config(plain)
    for e in (0, 50, config.episodes - 1):
        assert curriculum.sigma(e) * bound == pytest.approx(plain_curriculum.sigma(e))
    assert curriculum.sigma_after_task() * bound == pytest.approx(plain_curriculum.sigma_after_task())
    td3 = with_noise_unit(config.td3, curriculum.noise_unit)  # what the runner builds the learner with
    assert td3.policy_noise * bound == pytest.approx(config.td3.policy_noise)
    assert td3.noise_clip * bound == pytest.approx(config.td3.noise_clip)
    assert with_noise_unit(plain.td3, plain_curriculum.noise_unit) is plain.td3
    if bound == 1.0:
        assert td3 == plain.td3 and curriculum.sigma(0) == plain_curriculum.sigma(0)


def test_with_noise_unit_leaves_the_rest():
    td3 = get_preset("navigation-v1").td3
    scaled = with_noise_unit(td3, 4.0)
    assert (scaled.policy_noise, scaled.noise_clip) == (4 * td3.policy_noise, 4 * td3.noise_clip)
    assert dataclasses.replace(scaled, policy_noise=td3.policy_noise, noise_clip=td3.noise_clip) == td3


def test_an_absolute_run_is_a_bound_run_with_the_values_over_the_bound(tmp_path):
    """End to end: TD3 with absolute noise on navigation (bound 0.1) is, bit for bit, TD3 whose
    fractions of the bound are the values times 10 -- the learner and the loop read nothing else."""
    absolute = resolve_config("navigation-v1", "reference", 3, **TINY)
    plain = resolve_config("navigation-v1", "reference", 3, noise_scale="bound", **TINY)
    bound = dataclasses.replace(plain, exploration_noise=absolute.exploration_noise * 10,
                                td3=with_noise_unit(absolute.td3, 10.0))
    for name, config in (("absolute", absolute), ("bound", bound), ("plain", plain)):
        runner.run(config, tmp_path / name)
    a, b, p = (load_npz(tmp_path / n / "results.npz") for n in ("absolute", "bound", "plain"))
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a["learning_curves"], p["learning_curves"])


def test_config_json_records_the_scale_and_old_ones_read_bound(tmp_path):
    config = resolve_config("navigation-v1", "naive", noise_scale="bound")
    data = json.loads(json.dumps(config.to_json()))
    assert data["noise_scale"] == "bound"
    assert RunConfig.from_json(data) == config
    assert resolve_config("navigation-v1", "naive").noise_scale == "absolute"
    del data["noise_scale"]  # a config.json made before 2026-12-21
    assert RunConfig.from_json(data).noise_scale == "bound"


def test_bad_and_ignored_scales_are_refused(capsys, tmp_path):
    with pytest.raises(RunError, match="unknown noise scale"):
        resolve_config("navigation-v1", "dgcrl", noise_scale="relative")
    with pytest.raises(RunError, match="--noise-scale does not apply to --method itr"):
        resolve_config("navigation-v1", "itr", noise_scale="absolute")
    for method in ("itr", "pg-naive"):
        assert cli.main(["navigation-v1", "--method", method, "--noise-scale", "absolute",
                         "--out", str(tmp_path / method)]) == 2
        assert "--noise-scale" in capsys.readouterr().err


def test_builder_reads_the_scale_and_records_it():
    """A set built with absolute noise (the default) on navigation differs from the bound build,
    and each says how it was made (a set that names no scale, built before the option, ran bound)."""
    absolute = build_initial_repository("navigation-v3", episodes=2, tasks=1, seed=0)
    plain = build_initial_repository("navigation-v3", episodes=2, tasks=1, seed=0, noise_scale="bound")
    assert (plain.provenance["noise_scale"], absolute.provenance["noise_scale"]) == ("bound", "absolute")
    assert set_noise_scale({}) == "bound"
    assert any(not np.array_equal(x.actions, y.actions) for x, y in zip(plain, absolute)) \
        or len(plain) != len(absolute)
