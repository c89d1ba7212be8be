"""The report on unfinished runs: real runs stopped after a checkpoint, read from that checkpoint."""
import csv
import io
import shutil

import numpy as np
import pytest

from dgcrl_ref import metrics, report, runner
from dgcrl_ref.config import options_for, resolve_config
from dgcrl_ref.io import load_json, load_npz, save_json
from dgcrl_ref.report import captions, plots

ENV, TASKS = "navigation-v3", 3
#: The labels of the fixture's runs: small networks and the session's demonstration set.
DGCRL, NAIVE = "dgcrl", "naive"


def run_until(config, folder, checkpoints=None):
    """Run ``config`` into ``folder``, stopped right after its ``checkpoints``-th checkpoint."""
    if checkpoints is None:
        return runner.run(config, folder)
    save, left = runner._Run.save_checkpoint, iter(range(checkpoints - 1, -1, -1))

    def save_and_count(self):  # Ctrl-C right after the last allowed checkpoint
        save(self)
        if next(left) == 0:
            raise KeyboardInterrupt

    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setattr(runner._Run, "save_checkpoint", save_and_count)
        with pytest.raises(KeyboardInterrupt):
            runner.run(config, folder)
    assert not (folder / "results.npz").exists()


@pytest.fixture(scope="module")
def root(tmp_path_factory, demos):
    """dgcrl: seed 6 finished, seed 14 stopped after 2 tasks; reference: seed 6 finished, seed
    14 after 1 task; naive: seed 6 stopped after 2 tasks (the only naive run)."""
    root = tmp_path_factory.mktemp("unfinished")
    plan = [("dgcrl", 6, None), ("dgcrl", 14, 2), ("reference", 6, None), ("reference", 14, 1),
            ("naive", 6, 2)]
    for method, seed, checkpoints in plan:
        config = resolve_config(ENV, method, seed, tasks=TASKS, episodes=3, **options_for(
            method, hidden=(8,), batch_size=32, demos=str(demos / "v3")))
        run_until(config, root / method / f"seed_{seed}", checkpoints)
    return root


def table(*args, reps=50):
    """(exit code, stdout) of the report."""
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setattr("sys.stdout", out)
        code = report.main([*map(str, args), "--reps", str(reps)])
    return code, out.getvalue()


def csv_by_label(text):
    return {(r["section"], r["method"], r["variant"]): r for r in csv.DictReader(io.StringIO(text))}


def by_key(runs):
    return {(r.method, r.seed): r for r in runs}


def test_unfinished_runs_are_read_from_their_checkpoints(root):
    runs = by_key(report.load_runs([root]))
    cut = runs[("dgcrl", 14)]
    assert not cut.finished and cut.p_final is None and (cut.tasks_done, cut.tasks) == (2, TASKS)
    latest = load_json(root / "dgcrl" / "seed_14" / "checkpoint" / "latest.json")
    arrays = load_npz(root / "dgcrl" / "seed_14" / "checkpoint" / latest["folder"] / "arrays.npz")
    np.testing.assert_array_equal(cut.curves, arrays["learning_curves"][:2])
    np.testing.assert_array_equal(cut.p_end_of_task, arrays["p_end_of_task"][:2])
    assert np.isnan(arrays["learning_curves"][2]).all()  # the task not yet done
    assert runs[("dgcrl", 6)].finished and runs[("reference", 14)].tasks_done == 1


def test_every_table_names_the_unfinished_runs(root):
    code, text = table(root)
    assert code == 0
    lines = text.splitlines()
    for line in (f"unfinished: {ENV} {DGCRL} seed 14: 2 of 3 tasks done, task 3 missing",
                 f"unfinished: {ENV} {NAIVE} seed 6: 2 of 3 tasks done, task 3 missing",
                 f"unfinished: {ENV} reference seed 14: 1 of 3 tasks done, tasks 2-3 missing"):
        assert line in lines
    assert captions.UNFINISHED_LINE in lines
    assert f"unfinished: {ENV} {DGCRL} seed 6" not in text  # finished
    code, text = table(root, "--layout", "curriculum")  # plain dgcrl is its released-code column
    assert f"unfinished: {ENV} {DGCRL} seed 14: 2 of 3 tasks done, task 3 missing" in text
    assert f"unfinished: {ENV} {NAIVE} seed 6" not in text  # naive has no column here


def test_ap_and_forgetting_use_the_finished_runs_and_say_so(root):
    code, text = table(root, "--format", "csv", "--ft-ceiling", "peak-return")
    rows = csv_by_label(text)
    dgcrl = rows[("IQM", "dgcrl", "")]
    finished = by_key(report.load_runs([root]))[("dgcrl", 6)]
    assert float(dgcrl["ap"]) == metrics.average_performance(finished.p_final)
    assert dgcrl["ap_note"] == "interval n/a: 1 seed (1/2 seeds finished)"
    assert dgcrl["forgetting_note"].endswith("(1/2 seeds finished)")
    assert dgcrl["unfinished"] == "seed 14: 2 of 3 tasks done, task 3 missing"
    naive = rows[("IQM", "naive", "")]
    assert naive["ap"] == "" and naive["ap_note"] == "n/a (unfinished: p_i(T) needs the last task)"
    assert naive["forgetting_note"] == naive["ap_note"]
    assert naive["ft"] != ""  # its curves still give forward transfer


def test_ft_is_over_the_tasks_done_by_the_run_and_its_reference(root):
    runs = report.load_runs([root])
    keyed = by_key(runs)
    ft = report.forward_transfer_by_run(runs, "own")
    cut, ref = keyed[("dgcrl", 14)], keyed[("reference", 14)]
    assert ft[cut.key].shape == (1,)  # the reference has done 1 task, the run 2
    expected = metrics.forward_transfer_per_task(cut.curves[:1], ref.curves[:1])
    np.testing.assert_array_equal(ft[cut.key], expected)
    assert ft[keyed[("naive", 6)].key].shape == (2,)  # a finished reference: the run's 2 tasks
    # shared: the ceiling takes every finished task of every run of the seed.
    shared = report.forward_transfer_by_run(runs, "shared")
    compared = [r.curves for r in runs if r.seed == 14]
    np.testing.assert_array_equal(shared[cut.key], metrics.forward_transfer_per_task(
        cut.curves[:1], ref.curves[:1], compared=compared))


def test_unit_task_keeps_the_tasks_every_run_finished(root):
    code, text = table(root, "--format", "csv", "--unit", "task", "--ft-ceiling", "peak-return")
    dgcrl = csv_by_label(text)[("IQM", "dgcrl", "")]
    assert dgcrl["ft_note"] == "(task 1 of 3: those every compared run finished)"
    runs = by_key(report.load_runs([root]))
    ft = report.forward_transfer_by_run(list(runs.values()), "peak-return")
    assert ft[runs[("dgcrl", 6)].key].shape == (3,) and ft[runs[("dgcrl", 14)].key].shape == (1,)
    first = [ft[runs[("dgcrl", s)].key][0] for s in (6, 14)]
    assert float(dgcrl["ft"]) == pytest.approx(np.mean(first), rel=1e-12)  # the IQM of 2 values


def test_plots_cut_each_line_to_the_tasks_all_its_runs_finished(root, tmp_path):
    runs = report.load_runs([root])
    group = [r for r in runs if r.method == "dgcrl"]
    curves, note = plots._sequence(group)
    assert curves.shape == (2, 2 * 3) and note == " (tasks 1-2 of 3)"
    pytest.importorskip("matplotlib")
    assert report.main([str(root), "--reps", "20", "--plot-dir", str(tmp_path)]) == 0
    assert (tmp_path / "returns.png").stat().st_size > 1000


def test_all_tasks_done_but_no_final_evaluation(root, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(root / "dgcrl" / "seed_6", folder)
    (folder / "results.npz").unlink()  # as if stopped while evaluating p_i(T)
    code, text = table(folder)
    assert code == 0
    assert (f"unfinished: {ENV} {DGCRL} seed 6: 3 of 3 tasks done, the final evaluation p_i(T) "
            "missing") in text.splitlines()


@pytest.fixture
def cut_copy(root, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(root / "dgcrl" / "seed_14", folder)
    return folder, folder / "checkpoint" / "task-2"


def _flip_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage, message", [
    (lambda folder: _flip_byte(folder / "arrays.npz"), "arrays.npz: damaged"),
    (lambda folder: (folder / "learner.npz").unlink(), "learner.npz: missing"),
    (lambda folder: (folder.parent / "latest.json").write_text("{"), "latest.json: unreadable"),
])
def test_a_damaged_checkpoint_is_refused(cut_copy, capsys, damage, message):
    folder, task = cut_copy
    damage(task)
    code = report.main([str(folder), "--reps", "10"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert f"{folder}: no results.npz, and its checkpoint is unusable: " in err and message in err


def test_an_unfinished_run_needs_its_task_count(cut_copy, capsys):
    folder, _ = cut_copy
    config = load_json(folder / "config.json")
    save_json(folder / "config.json", {**config, "tasks": "3"})
    assert report.main([str(folder)]) == 2
    assert "config.json: tasks must be a positive integer, got '3'" in capsys.readouterr().err


def test_a_config_without_results_or_checkpoint_is_no_run(cut_copy, capsys):
    folder, _ = cut_copy
    shutil.rmtree(folder / "checkpoint")
    assert report.main([str(folder)]) == 2
    assert "no run directories (config.json with results.npz or a checkpoint)" in capsys.readouterr().err
