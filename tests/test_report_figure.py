"""The "average return per episode" figure: which lines go in which panel, the numbers of its
table against the curves computed by hand, and the command's outputs."""
import json

import numpy as np
import pytest
from run_dirs import EPISODES, SEEDS, write_run, write_unfinished

from dgcrl_ref import stats
from dgcrl_ref.report import figure
from dgcrl_ref.report.plots import line_name
from dgcrl_ref.report.runs import load_runs

V1, V3 = "navigation-v1", "navigation-v3"


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """navigation-v1: dgcrl, its reset variants, itr, reference, and etr stopped after 1 of 4
    tasks on one seed; navigation-v3: dgcrl and its curriculum variant on one seed."""
    root = tmp_path_factory.mktemp("figure")
    for seed in SEEDS:
        for settings in ({}, {"reset": "actor"}, {"reset": "critic"}):
            write_run(root, V1, "dgcrl", seed, settings=settings)
        write_run(root, V1, "itr", seed)
        write_run(root, V1, "reference", seed)
        etr = {"demos": f"/runs/dgcrl/seed_{seed}"}
        if seed == 20:
            write_unfinished(root, V1, "etr", seed, done=1, settings=etr)
        else:
            write_run(root, V1, "etr", seed, settings=etr)
    write_run(root, V3, "dgcrl", 6)
    write_run(root, V3, "dgcrl", 6, settings={"curriculum": "paper"})
    return root


def test_panels_hold_the_plain_methods_and_each_study_with_a_variant(root):
    by_panel = figure.panels(load_runs([root]))
    assert list(by_panel) == [(V1, "methods"), (V1, "ablation-reset"), (V3, "methods"),
                              (V3, "curriculum")]
    assert list(by_panel[V1, "methods"]) == ["dgcrl", "etr", "itr", "reference"]
    # plain dgcrl is the paper's "both"; the sensitivity panel has no variant run, so none
    assert list(by_panel[V1, "ablation-reset"]) == ["reset=actor", "reset=critic", "reset=both"]
    assert list(by_panel[V3, "curriculum"]) == ["curriculum=released-code", "curriculum=paper"]
    assert all(len(g) == 3 for g in by_panel[V1, "methods"].values())


def test_a_line_averages_over_the_tasks_every_seed_finished(root):
    etr = figure.panels(load_runs([root]))[V1, "methods"]["etr"]
    curves, done = figure.average_curves(etr)
    assert done == 1 and curves.shape == (3, EPISODES)
    np.testing.assert_array_equal(curves[0], etr[0].curves[0])


def test_the_numbers_are_the_iqm_curve_s_points(root):
    rows = {(r["env"], r["panel"], r["line"]): r for r in figure.numbers(load_runs([root]))}
    group = figure.panels(load_runs([root]))[V1, "methods"]["dgcrl"]
    curves = np.stack([run.curves.mean(axis=0) for run in group])
    iqm_curve = stats.iqm(curves, axis=0)
    r = rows[V1, "methods", "dgcrl"]
    assert (r["seeds"], r["tasks"]) == (3, 4)
    assert r["first"] == pytest.approx(iqm_curve[0]) and r["last"] == pytest.approx(iqm_curve[-1])
    assert r["lowest"] == pytest.approx(iqm_curve.min())
    assert r["lowest_at_episode"] == int(np.argmin(iqm_curve)) + 1
    assert r["mean"] == pytest.approx(stats.iqm(curves.mean(axis=1, keepdims=True)))
    # the same dgcrl runs fill the methods panel and the ablation's "both"
    both = rows[V1, "ablation-reset", "reset=both"]
    assert {k: v for k, v in both.items() if k != "panel" and k != "line"} == \
        {k: v for k, v in r.items() if k != "panel" and k != "line"}


def test_the_command_writes_the_table_numbers_and_figure(root, tmp_path):
    pytest.importorskip("matplotlib")
    assert figure.main([str(root), "--reps", "20", "--out", str(tmp_path / "returns")]) == 0
    table = (tmp_path / "returns.md").read_text()
    assert "| navigation-v1 | ablation-reset | reset=actor | 3 | 4 |" in table
    # lines: 4 methods + 3 resets on navigation-v1, 1 method + 2 curricula on navigation-v3
    assert len(json.loads((tmp_path / "returns.json").read_text())) == 10
    first = (tmp_path / "returns.pdf").read_bytes()
    assert (tmp_path / "returns.png").stat().st_size > 0
    assert figure.main([str(root), "--reps", "20", "--out", str(tmp_path / "returns")]) == 0
    assert (tmp_path / "returns.pdf").read_bytes() == first


def test_without_runs_the_command_says_so(tmp_path, capsys):
    assert figure.main([str(tmp_path)]) == 2
    assert "python -m dgcrl_ref.report.figure: error:" in capsys.readouterr().err


def test_seeds_option_draws_only_those_runs(root, tmp_path):
    assert figure.main([str(root), "--seeds", "6", "14", "--out", str(tmp_path / "f"), "--reps", "20"]) == 0
    rows = json.loads((tmp_path / "f.json").read_text())
    assert {r["seeds"] for r in rows if r["env"] == V1} == {2}


def test_legend_entries_count_seeds_and_tasks_in_the_singular_and_plural():
    assert line_name("reset=actor", 1, 1) == "reset=actor (1 seed, 1 task)"
    assert line_name("dgcrl", 5, 50) == "dgcrl (5 seeds, 50 tasks)"
