"""Sweeps: a tiny grid on the local pool (and on Ray) gives exactly the runs made one by one; the
driver respects dependencies and failures; a killed sweep resumes to the same results."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dgcrl_ref import runner
from dgcrl_ref.config import resolve_config
from dgcrl_ref.io import load_npz
from dgcrl_ref.sweep import cli as sweep_cli
from dgcrl_ref.sweep.drive import drive
from dgcrl_ref.sweep.engines import run_point
from dgcrl_ref.sweep.index import SweepIndex, SweepLock
from dgcrl_ref.sweep.points import Grid, Point, expand

TINY = ["--envs", "navigation-v3", "--tasks", "2", "--episodes", "3", "--hidden", "8"]


def sweep(*args):
    return sweep_cli.main([str(a) for a in args])


def demos_args(demos):
    return ["--demos", str(demos / "v3")]


def all_results(root: Path) -> dict:
    return {p.parent.relative_to(root).as_posix(): load_npz(p) for p in sorted(root.rglob("results.npz"))}


def assert_same_results(a: dict, b: dict):
    assert a.keys() == b.keys() and a
    for point in a:
        for key in a[point]:
            np.testing.assert_array_equal(a[point][key], b[point][key], err_msg=f"{point} {key}")


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory, demos):
    out = tmp_path_factory.mktemp("local") / "sweep"
    assert sweep(*TINY, "--methods", "dgcrl", "naive", "itr", "etr", "--seeds", "6", "14",
                 *demos_args(demos), "--out", out, "--jobs", "2", "--quiet") == 0
    return out


def test_the_grid_holds_references_and_etr_needs_dgcrl():
    points = expand(Grid(("navigation-v3",), ("etr", "naive"), (6,)))
    ids = [p.id for p in points]
    assert ids == ["navigation-v3/dgcrl/seed_6", "navigation-v3/etr/seed_6",
                   "navigation-v3/naive/seed_6", "navigation-v3/reference/seed_6"]
    assert points[1].needs == ("navigation-v3/dgcrl/seed_6",)


def test_variants_apply_only_where_a_method_takes_them():
    points = expand(Grid(("navigation-v3",), ("dgcrl", "naive"), (6,), {"reset": ("actor", "critic")}))
    assert [p.label for p in points] == ["dgcrl+reset=actor", "dgcrl+reset=critic", "naive", "reference"]


def test_local_sweep_equals_the_runs_made_one_by_one(local_sweep, demos, tmp_path):
    index = SweepIndex.load(local_sweep)
    assert set(index.status.values()) == {"done"} and len(index.points) == 10
    for point in index.points:
        settings = point.settings(local_sweep)
        if point.method == "etr":  # executes the grown repository of this comparison's dgcrl run
            settings["demos"] = str(tmp_path / "navigation-v3/dgcrl" / f"seed_{point.seed}")
        runner.run(resolve_config(point.env, point.method, point.seed, **settings), tmp_path / point.id)
    assert_same_results(all_results(local_sweep), all_results(tmp_path))


def test_rerunning_a_finished_sweep_changes_nothing(local_sweep, demos):
    before = {p: p.stat().st_mtime_ns for p in local_sweep.rglob("results.npz")}
    assert sweep(*TINY, "--methods", "dgcrl", "naive", "itr", "etr", "--seeds", "6", "14",
                 *demos_args(demos), "--out", local_sweep, "--jobs", "2", "--quiet") == 0
    assert {p: p.stat().st_mtime_ns for p in local_sweep.rglob("results.npz")} == before


def test_ray_engine_gives_the_same_results(local_sweep, demos, tmp_path):
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    assert sweep(*TINY, "--methods", "dgcrl", "naive", "itr", "etr", "--seeds", "6", "14",
                 *demos_args(demos), "--out", out, "--jobs", "2", "--engine", "ray", "--quiet") == 0
    assert_same_results(all_results(local_sweep), all_results(out))


def test_status_reads_a_finished_sweep(local_sweep, capsys):
    assert sweep("status", local_sweep) == 0
    out = capsys.readouterr().out
    assert "10/10 done, 0 running, 0 failed" in out and "navigation-v3/etr/seed_14" in out


# --------------------------------------------------------------------------- the driver alone


class FakeEngine:
    """Runs each submitted point at once, failing the ids in ``fail``; records the order."""

    def __init__(self, fail=()):
        self.fail, self.order, self.pending = set(fail), [], []

    def submit(self, sweep_dir, point):
        self.order.append(point["id"])
        handle = object()
        self.pending.append((handle, point["id"]))
        return handle

    def finished(self, handles, timeout):
        handle, point_id = self.pending.pop(0)
        failed = point_id in self.fail
        return [(handle, {"status": "failed" if failed else "done",
                          "error": "RuntimeError: boom" if failed else None, "wall_time_s": 0.0})]


def fake_index(tmp_path, grid):
    return SweepIndex(tmp_path, {}, expand(grid))


def test_a_point_never_starts_before_what_it_needs(tmp_path):
    index = fake_index(tmp_path, Grid(("navigation-v3",), ("etr",), (6, 14)))
    engine = FakeEngine()
    drive(index, engine, jobs=4)
    for point in index.points:
        for need in point.needs:
            assert engine.order.index(need) < engine.order.index(point.id)
    assert set(index.status.values()) == {"done"}


def test_the_grid_order_is_the_same_in_every_process():
    code = ("from dgcrl_ref.sweep.points import Grid, expand; print([p.id for p in expand("
            "Grid(('navigation-v3', 'navigation-v1'), ('naive',), (6, 14, 20)))])")
    orders = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                             env={**os.environ, "PYTHONHASHSEED": str(h)}).stdout for h in range(4)}
    assert len(orders) == 1


def test_points_that_do_not_learn_start_first_once_ready(tmp_path):
    index = fake_index(tmp_path, Grid(("navigation-v3",), ("dgcrl", "itr", "etr"), (6, 14)))
    engine = FakeEngine()
    drive(index, engine, jobs=1)
    assert engine.order == ["navigation-v3/itr/seed_6", "navigation-v3/itr/seed_14",
                            "navigation-v3/dgcrl/seed_6", "navigation-v3/etr/seed_6",
                            "navigation-v3/dgcrl/seed_14", "navigation-v3/etr/seed_14",
                            "navigation-v3/reference/seed_6", "navigation-v3/reference/seed_14"]


def test_a_failure_skips_its_dependants_and_stops_nothing_else(tmp_path):
    index = fake_index(tmp_path, Grid(("navigation-v3",), ("etr", "naive"), (6, 14)))
    drive(index, FakeEngine(fail={"navigation-v3/dgcrl/seed_6"}), jobs=2)
    assert index.status["navigation-v3/dgcrl/seed_6"] == "failed"
    assert index.status["navigation-v3/etr/seed_6"] == "skipped"
    assert "needs navigation-v3/dgcrl/seed_6, which failed" in index.error["navigation-v3/etr/seed_6"]
    assert [s for pid, s in index.status.items() if "seed_6" not in pid or "naive" in pid or
            "reference" in pid] == ["done"] * 6
    saved = json.loads((tmp_path / "sweep.json").read_text())
    assert {p["id"]: p["status"] for p in saved["points"]} == index.status


def test_a_failing_point_records_its_error_in_its_log(tmp_path):
    point = Point("navigation-v3", "naive", 6, common=(("hidden", [0]),))
    result = run_point(str(tmp_path), point.to_json())
    assert result["status"] == "failed" and "hidden widths must be positive" in result["error"]
    assert "Traceback" in (tmp_path / point.id / "run.log").read_text()


# --------------------------------------------------------------------------- kill and resume


def test_a_killed_sweep_resumes_to_the_uninterrupted_results(tmp_path, demos):
    args = [sys.executable, "-m", "dgcrl_ref", "sweep", "--envs", "navigation-v3", "--methods", "dgcrl",
            "naive", "--seeds", "6", "14", "--tasks", "3", "--episodes", "4", "--hidden", "32",
            *demos_args(demos), "--jobs", "2", "--quiet"]
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    subprocess.run(args + ["--out", str(whole)], check=True, timeout=600)
    proc = subprocess.Popen(args + ["--out", str(cut)])
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:  # kill once a point is mid-run
        rows = [p for p in cut.rglob("progress.csv") if len(p.read_text().splitlines()) > 3]
        if rows:
            break
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(0.5)  # the workers die with the driver (PR_SET_PDEATHSIG)
    unfinished = [p for p in SweepIndex.load(cut).points if not runner.is_complete(cut / p.id)]
    assert unfinished, "the sweep was killed too late to test a resume"
    subprocess.run(args + ["--out", str(cut)], check=True, timeout=600)
    assert_same_results(all_results(whole), all_results(cut))


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("args,message", [
    (["no-such-campaign", "--out", "{tmp}/s"], "unknown campaign 'no-such-campaign'"),
    (["--envs", "navigation-v3", "--reset", "sideways", "--out", "{tmp}/s"], "invalid choice: 'sideways'"),
    (["--envs", "navigation-v3", "--seeds", "-2", "--out", "{tmp}/s"], "is not a seed"),
    (["--envs", "navigation-v3", "--methods", "naive", "--hidden", "0", "--out", "{tmp}/s"], "is not a positive integer"),
    (["--envs", "navigation-v3"], "--out DIR is required"),
    (["status", "{tmp}"], "holds no sweep"),
])
def test_bad_sweep_input(capsys, tmp_path, args, message):
    code = sweep(*(a.format(tmp=tmp_path) for a in args))
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err


def test_a_directory_holding_another_sweep_is_refused(capsys, local_sweep, demos):
    code = sweep(*TINY, "--methods", "naive", "--seeds", "6", "--out", local_sweep, "--quiet")
    assert code == 2 and "holds another sweep" in capsys.readouterr().err


def test_a_directory_holding_other_files_is_refused(capsys, tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    code = sweep(*TINY, "--methods", "naive", "--seeds", "6", "--out", tmp_path, "--quiet")
    assert code == 2 and "not a sweep" in capsys.readouterr().err


def test_a_running_sweep_holds_its_directory(capsys, tmp_path, demos):
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / "s").mkdir()
        (tmp_path / "s" / "sweep.lock").write_text(str(sleeper.pid))
        with pytest.raises(Exception, match=f"another sweep \\(pid {sleeper.pid}\\)"):
            with SweepLock(tmp_path / "s"):
                pass
    finally:
        sleeper.kill()
        sleeper.wait()
    with SweepLock(tmp_path / "s"):  # a dead driver's lock is taken over
        assert (tmp_path / "s" / "sweep.lock").read_text().strip() == str(os.getpid())


def test_a_fraction_variant_applies_to_the_common_set():
    point = Point("navigation-v3", "dgcrl", 6, variant=(("demos", 0.2),), common=(("demos", "paper-level"),))
    assert point.settings(Path(".")) == {"demo_fraction": 0.2, "demos": "paper-level"}
    plain = Point("navigation-v3", "itr", 6, common=(("demos", "paper-level"), ("hidden", [8])))
    assert plain.settings(Path(".")) == {"demos": "paper-level"}  # itr has no network


def test_the_report_of_a_partly_finished_sweep_lists_what_is_missing(local_sweep, tmp_path, capsys):
    import shutil

    from dgcrl_ref import report

    partial = tmp_path / "partial"
    shutil.copytree(local_sweep, partial)
    shutil.rmtree(partial / "navigation-v3" / "naive" / "seed_14")  # a point not started yet
    assert report.main([str(partial), "--reps", "20"]) == 0
    out = capsys.readouterr().out
    assert f"Sweep {partial}: 1 of 10 points have no run here yet: navigation-v3/naive/seed_14" in out
    # --seeds: only the points of those seeds count
    assert report.main([str(partial), "--reps", "20", "--seeds", "6"]) == 0
    assert "have no run here yet" not in capsys.readouterr().out
