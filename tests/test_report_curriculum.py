"""The curriculum report: the dip's figures on a hand-made trace, the repository's size from a real
run against its initial set, and the command's outputs and refusals."""
from pathlib import Path

import numpy as np
import pytest

from dgcrl_ref import cli
from dgcrl_ref.report import curriculum
from dgcrl_ref.report.runs import Run, find_run_dirs, load_run
from dgcrl_ref.repository import Repository


@pytest.fixture(scope="module")
def runs(tmp_path_factory, demos):
    out = tmp_path_factory.mktemp("curriculum") / "runs"
    common = ["navigation-v3", "--tasks", "2", "--episodes", "4", "--hidden", "8", "--seeds", "6",
              "14", "--quiet"]
    assert cli.main(common + ["--demos", str(demos / "v3"), "--out", str(out / "dgcrl")]) == 0
    assert cli.main(common + ["--method", "naive", "--out", str(out / "naive")]) == 0
    return out


def hand_made(r, r_thr, rolled_back, g) -> curriculum.Traced:
    r = np.asarray(r, float)
    run = Run(Path("x"), "navigation-v3", "dgcrl", 6, r, np.zeros(len(r)), None, len(r))
    return curriculum.Traced(run, r, np.zeros_like(r, dtype=int), np.asarray(r_thr, float),
                             np.asarray(rolled_back, bool), np.asarray(g, float),
                             np.arange(1, len(r) + 1), np.ones(len(r), int), None)


def test_the_dip_is_the_gap_to_the_guide_and_its_rollbacks_below_the_threshold():
    # two tasks, guides returning -10 and -20; gaps per episode: (0+0)/2, (-30-10)/2, (-4-0)/2, (0+0)/2
    t = hand_made(r=[[-10, -40, -14, -10], [-20, -30, -20, -20]],
                  r_thr=[[-10, -10, -10, -10], [-20, -20, -20, -20]],
                  rolled_back=[[True, True, False, True], [False, True, True, False]],
                  g=[-10, -20])
    np.testing.assert_array_equal(curriculum.gap_curve(t), [0, -20, -2, 0])
    m = curriculum.dip(t)
    assert (m["depth"], m["at_episode"], m["width"]) == (-20, 2, 1)  # only episode 2 is below -10
    # 5 rollbacks; below r_thr: task 1 episode 2 (-40 < -10), task 2 episode 2 (-30 < -20)
    assert m["rollbacks"] == 5 and m["below_share"] == pytest.approx(2 / 5)
    assert m["below_share_in_dip"] == 1.0


def test_no_dip_no_width():
    t = hand_made(r=[[1, 2]], r_thr=[[0, 0]], rolled_back=[[False, False]], g=[0])
    m = curriculum.dip(t)
    assert m["width"] == 0 and m["rollbacks"] == 0 and m["below_share"] is None


def test_the_repository_grows_from_the_initial_set(runs, demos):
    initial = len(Repository.load(demos / "v3"))
    for run_dir in find_run_dirs([runs / "dgcrl"]):
        t = curriculum.load_traced(load_run(run_dir))
        added = np.load(run_dir / "results.npz")["added"].sum(axis=1)
        np.testing.assert_array_equal(t.sizes, initial + np.cumsum(added))


def test_each_task_counts_its_own_additions_not_the_initial_set(runs, demos):
    initial = len(Repository.load(demos / "v3"))
    for run_dir in find_run_dirs([runs / "dgcrl"]):
        t = curriculum.load_traced(load_run(run_dir))
        added = np.load(run_dir / "results.npz")["added"].sum(axis=1)
        np.testing.assert_array_equal(t.added, added)
        assert t.added[0] == t.sizes[0] - initial  # the first task: its size less the initial set
        rows = curriculum.worst_tasks([t])
        assert {r["task"]: r["added"] for r in rows} == {i + 1: added[i] for i in range(len(added))}
        table = curriculum.markdown([t]).splitlines()
        worst = [line for line in table if line.startswith("| ") and line.count("|") == 7][1:]
        assert [line.split(" | ")[-1] for line in worst] == [f"{added[r['task'] - 1]} |" for r in rows]


def test_counts_print_as_integers_and_means_of_counts_keep_a_decimal():
    assert [curriculum._count(x) for x in (85.0, 0.0, 1.5)] == ["85", "0", "1.5"]


def test_the_repository_size_axis_has_integer_ticks(runs, tmp_path, monkeypatch):
    figures = []
    monkeypatch.setattr(curriculum, "save_figure", lambda fig, base: figures.append(fig) or [])
    traced = curriculum.load_traced_runs([runs / "dgcrl"])
    curriculum.plot(traced, tmp_path / "c", reps=20, seed=0)
    size_axis = figures[0].axes[1]
    figures[0].canvas.draw()  # tick positions are fixed when the figure is drawn
    ticks = size_axis.get_yticks()
    assert len(ticks) and all(float(tick).is_integer() for tick in ticks)


def test_the_command_writes_the_table_figure_and_numbers_of_dgcrl_runs_only(runs, tmp_path):
    assert curriculum.main([str(runs), "--reps", "20", "--out", str(tmp_path / "c")]) == 0
    lines = (tmp_path / "c.md").read_text().splitlines()
    rows = [line for line in lines if line.startswith("| navigation-v3 | dgcrl")]
    assert [row.split(" | ")[2] for row in rows] == ["6", "14"]  # the naive runs are skipped
    worst = lines[lines.index(next(l for l in lines if l.startswith("Tasks where dgcrl"))) + 4]
    p_final = np.mean([np.load(d / "results.npz")["p_final"] for d in find_run_dirs([runs / "dgcrl"])], axis=0)
    assert worst.startswith(f"| {int(p_final.argmin()) + 1} | {p_final.min():.2f} |")
    assert (tmp_path / "c.png").stat().st_size > 0 and (tmp_path / "c.pdf").is_file()
    assert (tmp_path / "c.json").is_file()


def test_seeds_option_keeps_only_those_runs(runs, tmp_path):
    assert curriculum.main([str(runs), "--seeds", "14", "--reps", "20", "--out", str(tmp_path / "c")]) == 0
    rows = [line for line in (tmp_path / "c.md").read_text().splitlines()
            if line.startswith("| navigation-v3 | dgcrl")]
    assert [row.split(" | ")[2] for row in rows] == ["14"]


def test_runs_without_a_curriculum_are_refused(runs, capsys):
    assert curriculum.main([str(runs / "naive")]) == 2
    assert "no dgcrl runs" in capsys.readouterr().err


def test_a_trace_of_the_wrong_shape_is_refused(runs, tmp_path, capsys):
    import shutil

    run_dir = find_run_dirs([runs / "dgcrl"])[0]
    bad = tmp_path / "bad" / "dgcrl" / "seed_6"
    shutil.copytree(run_dir, bad)
    arrays = dict(np.load(bad / "results.npz"))
    arrays["rolled_back"] = arrays["rolled_back"][:, :2]
    np.savez(bad / "results.npz", **arrays)
    assert curriculum.main([str(bad)]) == 2
    assert "rolled_back has shape (2, 2), expected (2, 4)" in capsys.readouterr().err
