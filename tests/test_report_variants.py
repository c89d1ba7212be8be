"""Variants: runs grouped by (env, method, the settings that differ from the method's defaults)."""
import csv
import io
import json

import numpy as np
import pytest
from run_dirs import SEEDS, make_curves, write_run, write_unfinished

from dgcrl_ref import metrics, report
from dgcrl_ref.config import METHODS, resolve_config
from dgcrl_ref.initial_demos import shipped_demos_dir
from dgcrl_ref.report.variants import label, variant_of

ENV = "navigation-v1"


def labelled(tmp_path, method, **config):
    """The label of a run of ``method`` whose config.json holds ``config`` (written by today's
    code unless ``config_format`` is None: a run made before 2026-12-19; ``noise_scale`` None: a
    run made before 2026-12-21)."""
    full = {"env": ENV, "method": method, "seed": 6, "config_format": 2, "noise_scale": "absolute", **config}
    full = {key: value for key, value in full.items() if not (key == "noise_scale" and value is None)}
    return label(method, variant_of(tmp_path / "config.json", full))


@pytest.mark.parametrize("method, config, expected", [
    ("dgcrl", {}, "dgcrl"),
    ("dgcrl", {"reset": "actor"}, "dgcrl [reset=actor]"),
    ("dgcrl", {"reset": "both", "demo_fraction": 1.0, "curriculum": "released-code"}, "dgcrl"),
    ("dgcrl", {"demo_fraction": 0.2}, "dgcrl [demos=0.2]"),
    ("dgcrl", {"curriculum": "paper"}, "dgcrl [curriculum=paper]"),
    ("dgcrl", {"curriculum": "per-episode", "beta_schedule": "fixed", "noise_schedule": "schedule"},
     "dgcrl [curriculum=per-episode, beta=fixed, noise=schedule]"),
    # the released code's loop on navigation: beta fixed and the noise schedule are its defaults
    ("dgcrl", {"curriculum": "released-code", "beta_schedule": "fixed", "noise_schedule": "schedule"},
     "dgcrl"),
    ("dgcrl", {"curriculum": "released-code", "beta_schedule": "paper"}, "dgcrl [beta=paper]"),
    ("naive", {"noise_schedule": "constant"}, "naive"),
    # runs made before 2026-12-19 (no config_format) ran the per-episode reading
    ("dgcrl", {"config_format": None}, "dgcrl [curriculum=per-episode]"),
    ("dgcrl", {"config_format": None, "curriculum": "released-code"}, "dgcrl [curriculum=per-episode]"),
    ("dgcrl", {"config_format": None, "curriculum": "paper"}, "dgcrl [curriculum=paper]"),
    ("dgcrl", {"demos": "/data/sets/small-v1"}, "dgcrl [demos=small-v1]"),
    ("dgcrl", {"demos": str(shipped_demos_dir(ENV))}, "dgcrl"),
    ("dgcrl", {"backend": "torch", "td3": {"dtype": "float64", "hidden": [64, 64]}},
     "dgcrl [backend=torch, dtype=float64, hidden=64x64]"),
    ("dgcrl", {"td3": {"hidden": [400, 300], "dtype": "float32"}}, "dgcrl"),
    ("naive", {"reset": "none", "td3": {"hidden": [8]}}, "naive [hidden=8]"),
    # settings a method does not use are no variant of it
    ("itr", {"reset": "actor", "td3": {"hidden": [8]}, "demo_fraction": 0.6}, "itr [demos=0.6]"),
    ("etr", {"demos": "/runs/dgcrl/seed_6"}, "etr"),
    ("reference", {"td3": {"hidden": [8]}, "backend": "torch"}, "reference"),
    # the noise scale: runs made before 2026-12-21 name none and ran "bound"
    ("dgcrl", {"noise_scale": "bound"}, "dgcrl [noise-scale=bound]"),
    ("dgcrl", {"noise_scale": None}, "dgcrl [noise-scale=bound]"),
    ("dgcrl", {"noise_scale": "absolute"}, "dgcrl"),
    ("reference", {"noise_scale": "bound"}, "reference [noise-scale=bound]"),
    ("itr", {"noise_scale": "bound"}, "itr"),
    # the policy-gradient baselines vary only in their reward; TD3 settings are none of theirs
    ("pg-naive", {"noise_scale": None, "curriculum": None}, "pg-naive"),
    ("maml", {"noise_scale": None, "reward": "authors"}, "maml"),
    ("llirl", {"noise_scale": None, "reward": "llirl"}, "llirl [reward=llirl]"),
    # the protocol: a short run is a variant of every method, the paper's is none
    ("dgcrl", {"tasks": 50, "episodes": 100}, "dgcrl"),
    ("dgcrl", {"tasks": 3, "episodes": 10, "reset": "actor"}, "dgcrl [reset=actor, tasks=3, episodes=10]"),
    ("itr", {"episodes": 4}, "itr [episodes=4]"),
    ("reference", {"tasks": 3, "td3": {"hidden": [8]}}, "reference [tasks=3]"),
    ("pg-naive", {"tasks": 50, "iterations": 100, "hidden": [200, 200]}, "pg-naive"),
    ("robust", {"hidden": [64, 64], "iterations": 5}, "robust [hidden=64x64, iterations=5]"),
    ("adaptive", {"hidden": [200, 200], "episodes": 3}, "adaptive"),  # no episodes: iterations
    # the arithmetic: float32 is adaptive's default, float64 every other baseline's
    ("adaptive", {"dtype": "float32"}, "adaptive"),
    ("adaptive", {"dtype": "float64"}, "adaptive [dtype=float64]"),
    ("pg-naive", {"dtype": "float64"}, "pg-naive"),
    ("dgcrl", {"dtype": "float64"}, "dgcrl"),  # a TD3 run's dtype is td3.dtype, not this key
])
def test_labels(tmp_path, method, config, expected):
    assert labelled(tmp_path, method, **config) == expected


@pytest.mark.parametrize("source, expected", [
    ({}, "etr"),
    ({"reset": "none"}, "etr [reset=none]"),
    ({"noise_scale": "bound"}, "etr [noise-scale=bound]"),
    ({"noise_scale": None}, "etr [noise-scale=bound]"),  # a DGCRL run made before 2026-12-21
    ({"episodes": 10, "reset": "none"}, "etr [reset=none]"),  # etr's own protocol: the paper's
])
def test_etr_has_the_variant_of_the_dgcrl_run_it_executes(tmp_path, source, expected):
    """Two etr runs of one seed that execute the repositories of two different DGCRL runs are
    two rows, not a collision: each carries its DGCRL run's variant (its ``demos``, relative to
    its own folder, names that run)."""
    dgcrl = {"env": ENV, "method": "dgcrl", "seed": 6, "config_format": 2, "noise_scale": "absolute", **source}
    dgcrl = {key: value for key, value in dgcrl.items() if value is not None}
    (tmp_path / "dgcrl" / "seed_6").mkdir(parents=True)
    (tmp_path / "dgcrl" / "seed_6" / "config.json").write_text(json.dumps(dgcrl))
    etr = {"env": ENV, "method": "etr", "seed": 6, "config_format": 2, "noise_scale": "absolute",
           "demos": "../../dgcrl/seed_6"}
    assert label("etr", variant_of(tmp_path / "etr" / "seed_6" / "config.json", etr)) == expected


def saved(config):
    """A RunConfig as config.json holds it (the runner saves ``to_json()`` as JSON)."""
    return json.loads(json.dumps(config.to_json()))


def test_the_defaults_are_those_of_resolve_config(tmp_path):
    """A run made with every default has no variant; one made with every option has them all."""
    for method in METHODS:
        demos = str(shipped_demos_dir(ENV)) if method == "etr" else None
        config = saved(resolve_config(ENV, method, 6, demos=demos))
        assert variant_of(tmp_path / "config.json", config) == (), method
    config = saved(resolve_config(ENV, "dgcrl", 6, reset="critic", demo_fraction=0.6,
                                  curriculum="paper", beta_schedule="fixed",
                                  noise_schedule="schedule", dtype="float64", hidden=(32, 16)))
    assert label("dgcrl", variant_of(tmp_path / "config.json", config)) == (
        "dgcrl [reset=critic, demos=0.6, curriculum=paper, beta=fixed, noise=schedule, "
        "dtype=float64, hidden=32x16]")


@pytest.mark.parametrize("config, message", [
    ({"td3": {"hidden": "64"}}, "td3.hidden must be a list of positive integers, got '64'"),
    ({"td3": {"hidden": [64, 0]}}, "td3.hidden must be a list of positive integers"),
    ({"demo_fraction": "0.2"}, "demo_fraction must be a number, got '0.2'"),
    ({"reset": 3}, "reset must be a non-empty string, got 3"),
])
def test_bad_settings_are_refused(tmp_path, capsys, config, message):
    write_run(tmp_path, ENV, "dgcrl", 6, settings=config)
    assert report.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "config.json: " in err and message in err


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """navigation-v1: plain dgcrl, dgcrl [reset=actor] (lower returns), dgcrl [demos=0.2]
    (seeds 6 and 14 only), itr (seed 20 unfinished), reference."""
    root = tmp_path_factory.mktemp("variants")
    for seed in SEEDS:
        write_run(root, ENV, "dgcrl", seed, forgetting=-0.5)
        write_run(root, ENV, "dgcrl", seed, settings={"reset": "actor"}, level=-3.0)
        write_run(root, ENV, "reference", seed)
        if seed != 20:
            write_run(root, ENV, "dgcrl", seed, settings={"demo_fraction": 0.2}, level=-4.0)
            write_run(root, ENV, "itr", seed)
    write_unfinished(root, ENV, "itr", 20, done=2)
    return root


def rows_of(text, section="IQM"):
    return {(r["method"], r["variant"]): r for r in csv.DictReader(io.StringIO(text))
            if r["section"] == section}


def run_csv(*args):
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setattr("sys.stdout", out)
        assert report.main([*map(str, args), "--format", "csv", "--reps", "50"]) == 0
    return out.getvalue()


def test_rows_per_variant(root, capsys):
    assert report.main([str(root), "--reps", "20"]) == 0
    lines = capsys.readouterr().out.splitlines()
    labels = [line.split(" | ")[1] for line in lines if line.startswith(f"| {ENV} |")]
    iqm = labels[:labels.index("reference") + 1]
    assert iqm == ["dgcrl", "dgcrl [demos=0.2]", "dgcrl [reset=actor]", "itr", "reference"]
    assert labels[len(iqm):] == ["dgcrl [demos=0.2]", "dgcrl [reset=actor]", "itr", "reference"]
    seeds = {line.split(" | ")[1]: line.split(" | ")[2] for line in lines if line.startswith(f"| {ENV} |")}
    assert seeds["dgcrl [demos=0.2]"] == "2"


def test_a_variant_is_compared_with_the_reference_of_its_seed(root):
    rows = rows_of(run_csv(root, "--ft-ceiling", "own"))
    runs = report.load_runs([root])
    reference = {r.seed: r for r in runs if r.method == "reference"}
    actor = [r for r in runs if r.variant == (("reset", "actor"),)]
    expected = [metrics.forward_transfer(r.curves, reference[r.seed].curves) for r in actor]
    assert float(rows[("dgcrl", "reset=actor")]["ft"]) == pytest.approx(np.mean(expected), rel=1e-12)
    assert float(rows[("dgcrl", "reset=actor")]["ft"]) < float(rows[("dgcrl", "")]["ft"])


def test_plain_dgcrl_is_compared_with_every_other_row(root):
    rows = rows_of(run_csv(root), "P(dgcrl > method)")
    assert set(rows) == {("dgcrl", "demos=0.2"), ("dgcrl", "reset=actor"), ("itr", ""),
                         ("reference", "")}
    assert float(rows[("dgcrl", "reset=actor")]["ap"]) == 1.0  # plain dgcrl is higher on every seed
    # itr seed 20 is unfinished: AP compares the 3 dgcrl seeds with itr's 2 finished ones.
    assert rows[("itr", "")]["ap_note"] == "(3 vs 2 seeds)"
    assert rows[("itr", "")]["unfinished"] == "seed 20: 2 of 4 tasks done, tasks 3-4 missing"


def test_unfinished_on_one_side_of_a_comparison(tmp_path):
    for seed in SEEDS[:2]:
        write_run(tmp_path, ENV, "dgcrl", seed)
        write_unfinished(tmp_path, ENV, "etr", seed, done=3, settings={"demos": f"/runs/seed_{seed}"})
    rows = rows_of(run_csv(tmp_path), "P(dgcrl > method)")
    assert rows[("etr", "")]["ap_note"] == "n/a (unfinished: p_i(T) needs the last task)"
    assert rows[("etr", "")]["ft_note"] == "n/a (no reference run)"


def test_without_plain_dgcrl_there_is_no_comparison(tmp_path, capsys):
    for seed in SEEDS[:2]:
        write_run(tmp_path, ENV, "dgcrl", seed, settings={"reset": "actor"})
        write_run(tmp_path, ENV, "itr", seed)
    assert report.main([str(tmp_path), "--reps", "20"]) == 0
    out = capsys.readouterr().out
    assert "| P(dgcrl > method)" not in out and "\n| navigation-v1 | itr |" in out
    assert (f"No P(dgcrl > method) for {ENV}: it has no plain dgcrl runs (only dgcrl [reset=actor])."
            in out.splitlines())


def test_two_runs_of_one_variant_and_seed(tmp_path, capsys):
    write_run(tmp_path / "a", ENV, "dgcrl", 6, settings={"reset": "actor"})
    write_run(tmp_path / "b", ENV, "dgcrl", 6, settings={"reset": "actor"})
    write_run(tmp_path / "b", ENV, "dgcrl", 6, settings={"reset": "critic"})  # another variant
    assert report.main([str(tmp_path)]) == 2
    assert "two runs of env=navigation-v1 method=dgcrl [reset=actor] seed=6: " in capsys.readouterr().err


def test_two_references_of_one_seed(tmp_path, capsys):
    write_run(tmp_path, ENV, "reference", 6)
    write_run(tmp_path, ENV, "reference", 6, settings={"td3": {"hidden": [8]}})
    assert report.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "two reference runs of env=navigation-v1 seed=6: " in err
    assert "one reference per env, seed, noise scale, tasks and episodes; references have no other variants" in err


def test_runs_of_two_protocols_are_two_rows_each_with_its_own_reference(tmp_path, capsys):
    """A short run (another task or episode count) is never averaged with the others, and its
    forward transfer is against the reference of its own protocol."""
    short = {"tasks": 3}
    write_run(tmp_path, ENV, "dgcrl", 6)
    write_run(tmp_path, ENV, "dgcrl", 14, tasks=3, settings=short)
    write_run(tmp_path, ENV, "reference", 6)
    write_run(tmp_path, ENV, "reference", 14, tasks=3, settings=short)
    runs = report.load_runs([tmp_path])
    assert sorted(run.label for run in runs) == [  # the fixtures' runs have 4 tasks
        "dgcrl [tasks=3]", "dgcrl [tasks=4]", "reference [tasks=3]", "reference [tasks=4]"]
    ft = report.forward_transfer_by_run(runs)
    assert sorted(key[2:] for key in ft) == [((("tasks", "3"),), 14), ((("tasks", "4"),), 6)]
    assert report.main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| navigation-v1 | dgcrl [tasks=3] | 1 |" in out and "| navigation-v1 | dgcrl [tasks=4] | 1 |" in out


def test_each_noise_scale_has_its_own_reference(tmp_path):
    """Forward transfer compares a run with TD3 under its own noise: dgcrl [noise-scale=bound]
    with reference [noise-scale=bound], the plain dgcrl and a method without a learner (itr)
    with the plain reference."""
    fractions = {"noise_scale": "bound"}
    curves = {name: make_curves("dgcrl", 6, level=level) for name, level in
              [("ref", -9.0), ("ref_bound", -3.0), ("dgcrl", -4.0), ("dgcrl_bound", -2.0), ("itr", -5.0)]}
    write_run(tmp_path, ENV, "reference", 6, curves=curves["ref"])
    write_run(tmp_path, ENV, "reference", 6, curves=curves["ref_bound"], settings=fractions)
    write_run(tmp_path, ENV, "dgcrl", 6, curves=curves["dgcrl"])
    write_run(tmp_path, ENV, "dgcrl", 6, curves=curves["dgcrl_bound"], settings=fractions)
    write_run(tmp_path, ENV, "itr", 6, curves=curves["itr"])
    ft = report.forward_transfer_by_run(report.load_runs([tmp_path]), ceiling="own")

    def expected(mine, theirs):
        offset = metrics.auc_offset(curves[mine], curves[theirs])
        return metrics.forward_transfer_per_task(curves[mine], curves[theirs], offset, "largest-area")

    scale = (("noise_scale", "bound"),)
    np.testing.assert_array_equal(ft[(ENV, "dgcrl", scale, 6)], expected("dgcrl_bound", "ref_bound"))
    np.testing.assert_array_equal(ft[(ENV, "dgcrl", (), 6)], expected("dgcrl", "ref"))
    np.testing.assert_array_equal(ft[(ENV, "itr", (), 6)], expected("itr", "ref"))
    assert not np.array_equal(expected("dgcrl_bound", "ref_bound"), expected("dgcrl_bound", "ref"))
    assert (ENV, "reference", scale, 6) not in ft


def test_context_shared_by_an_env_is_no_variant_but_study_settings_stay():
    from dgcrl_ref.report.variants import shared_context

    demos, actor = ("demos", "paper-level"), ("reset", "actor")
    entries = {"navigation-v3": [("dgcrl", (demos,)), ("dgcrl", (actor, demos)), ("itr", (demos,)),
                                 ("naive", ()), ("reference", ())],
               "navigation-v1": [("dgcrl", (actor,)), ("dgcrl", (actor,))],  # a study, not context
               "navigation-v2": [("dgcrl", (demos,)), ("itr", ())]}  # not shared: stays a variant
    assert shared_context(entries) == {"navigation-v3": (demos,)}
