"""Sweeps: a tiny grid on local workers (and on Ray) gives exactly the runs made one by one; the
driver respects dependencies and failures; a killed sweep resumes to the same results; and a
sweep loses nothing: a worker killed from outside, a point past its --timeout, a run directory
that cannot be written, a damaged checkpoint each fail (or restart) their point alone, with the
reason in sweep.json and the point's run.log, and failed points exit with code 3."""
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from dgcrl_ref import runner
from dgcrl_ref.config import RunError, resolve_config
from dgcrl_ref.errors import EXIT_FAILED_POINTS
from dgcrl_ref.io import load_npz
from dgcrl_ref.methods import ALL_METHODS
from dgcrl_ref.presets import PRESETS
from dgcrl_ref.sweep import cli as sweep_cli
from dgcrl_ref.sweep import cost
from dgcrl_ref.sweep.drive import POLL_S, drive
from dgcrl_ref.sweep.engines import LocalEngine, run_point
from dgcrl_ref.sweep.index import SweepIndex, SweepLock, driver_alive
from dgcrl_ref.sweep.points import Grid, Point, expand

TINY = ["--envs", "navigation-v3", "--tasks", "2", "--episodes", "3", "--hidden", "8"]
NAIVE = [*TINY, "--methods", "naive", "--no-reference", "--quiet"]
"""Tiny points that need no demonstrations (the demos fixture takes a while to build)."""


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


def test_each_dgcrl_variant_gets_its_etr(tmp_path):
    """etr takes no reset, but the grown repository it executes depends on it: etr+reset=actor
    executes dgcrl+reset=actor's repository, and nothing runs the plain dgcrl."""
    points = expand(Grid(("navigation-v3",), ("etr",), (6,), {"reset": ("actor", "critic")},
                         with_reference=False))
    assert [p.label for p in points] == ["dgcrl+reset=actor", "etr+reset=actor",
                                         "dgcrl+reset=critic", "etr+reset=critic"]
    etr = points[1]
    assert etr.needs == ("navigation-v3/dgcrl+reset=actor/seed_6",)
    settings = etr.settings(tmp_path)
    assert settings["demos"] == str((tmp_path / "navigation-v3/dgcrl+reset=actor/seed_6").resolve())
    assert "reset" not in settings


def test_variants_apply_only_where_a_method_takes_them():
    points = expand(Grid(("navigation-v3",), ("dgcrl", "naive"), (6,), {"reset": ("actor", "critic")}))
    assert [p.label for p in points] == ["dgcrl+reset=actor", "dgcrl+reset=critic", "naive", "reference"]


def test_each_swept_noise_scale_gets_its_reference():
    """The reference is TD3 under the run's noise: two scales swept, two references per seed;
    itr has no learner and so no noise-scale variant."""
    points = expand(Grid(("navigation-v1",), ("dgcrl", "itr"), (6,), {"noise_scale": ("bound", "absolute")}))
    assert [p.label for p in points] == ["dgcrl+noise_scale=absolute", "dgcrl+noise_scale=bound", "itr",
                                         "reference+noise_scale=absolute", "reference+noise_scale=bound"]
    reference = points[3]
    assert resolve_config(reference.env, "reference", 6, **reference.settings(Path("."))).noise_scale == "absolute"


@pytest.mark.parametrize("flag, one, two, setting, plain, labels", [
    ("--navigation-gate", ["off"], ["on", "off"], "navigation_gate", True,
     ["dgcrl+navigation_gate=False", "dgcrl+navigation_gate=True"]),
    ("--gated-noise", ["initial"], ["carried", "initial"], "gated_noise", "carried",
     ["dgcrl+gated_noise=carried", "dgcrl+gated_noise=initial"]),
])
def test_the_gated_loops_diagnostics_are_swept(flag, one, two, setting, plain, labels):
    """One value of --navigation-gate / --gated-noise sets every dgcrl point (not the reference,
    which has no curriculum); two values make two variants."""
    args = sweep_cli._parser().parse_args(["--envs", "navigation-v1", "--methods", "dgcrl", "reference",
                                           flag, *one, "--out", "x"])
    points = [p for grid in sweep_cli.grids(args) for p in expand(grid)]
    configs = {p.method: resolve_config(p.env, p.method, 6, **p.settings(Path("."))) for p in points}
    assert getattr(configs["dgcrl"], setting) != plain and getattr(configs["reference"], setting) == plain
    args = sweep_cli._parser().parse_args(["--envs", "navigation-v1", flag, *two, "--no-reference", "--out", "x"])
    points = [p for grid in sweep_cli.grids(args) for p in expand(grid)]
    assert [p.label for p in points] == labels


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


def saved_points(sweep_dir: Path) -> dict:
    return {p["id"]: p for p in json.loads((sweep_dir / "sweep.json").read_text())["points"]}


STARTED = re.compile(r"sweep: point (\S+) starts in pid (\d+)")


def kill_first_started(sweep_dir: Path, killed: dict, which=lambda point_id: True) -> None:
    """SIGKILL (as an out-of-memory kill would) the worker of the first point of ``which`` whose
    run.log says it started; its id goes into ``killed``."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not killed:
        # ENV/LABEL/seed_S/run.log only: a recursive walk would race with the checkpoint
        # folders that runs create and rename meanwhile (FileNotFoundError).
        for log in sweep_dir.glob("*/*/seed_*/run.log"):
            try:
                match = STARTED.search(log.read_text())
                if match and which(match[1]):
                    os.kill(int(match[2]), signal.SIGKILL)
                    killed["id"] = match[1]
                    break
            except OSError:  # the log is being written, or the worker has just ended
                continue
        time.sleep(0.01)


def in_background(target, *args) -> threading.Thread:
    thread = threading.Thread(target=target, args=args, daemon=True)
    thread.start()
    return thread


def test_ray_engine_gives_the_same_results(local_sweep, demos, tmp_path, monkeypatch):
    """... with a local Ray of its own (RAY_ADDRESS names no cluster), and a worker killed
    mid-run: its task fails, the point runs again from its checkpoint (--max-failures 1), and the
    results are still those of the uninterrupted local sweep."""
    pytest.importorskip("ray")
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")
    out, killed = tmp_path / "ray", {}
    killer = in_background(kill_first_started, out, killed, lambda point_id: "/naive/" in point_id)
    assert sweep(*TINY, "--methods", "dgcrl", "naive", "itr", "etr", "--seeds", "6", "14",
                 *demos_args(demos), "--out", out, "--jobs", "2", "--engine", "ray", "--quiet",
                 "--max-failures", "1") == 0
    killer.join()
    assert_same_results(all_results(local_sweep), all_results(out))
    point = saved_points(out)[killed["id"]]
    assert point["status"] == "done" and point["attempts"] == 2, point
    assert "attempt 1 failed: " in (out / killed["id"] / "run.log").read_text()


def test_status_reads_a_finished_sweep(local_sweep, capsys):
    assert sweep("status", local_sweep) == 0
    out = capsys.readouterr().out
    assert "10/10 done, 0 running, 0 failed" in out and "navigation-v3/etr/seed_14" in out


# --------------------------------------------------------------------------- the driver alone


class FakeEngine:
    """Runs each submitted point at once; records the order. The ids in ``fail`` fail (given
    as a dict: the number of first attempts that fail), those in ``hang`` never end."""

    def __init__(self, fail=(), hang=(), wall_time_s=0.0):
        self.fail = fail if isinstance(fail, dict) else dict.fromkeys(fail, float("inf"))
        self.hang, self.wall_time_s = set(hang), wall_time_s
        self.order, self.pending, self.cancelled = [], [], []

    def submit(self, sweep_dir, point):
        self.order.append(point["id"])
        handle = object()
        self.pending.append((handle, point["id"]))
        return handle

    def finished(self, handles, timeout):
        ending = [(h, point_id) for h, point_id in self.pending if point_id not in self.hang]
        if not ending:
            time.sleep(timeout)
            return []
        self.pending.remove(ending[0])
        handle, point_id = ending[0]
        failed = self.order.count(point_id) <= self.fail.get(point_id, 0)
        return [(handle, {"status": "failed" if failed else "done",
                          "error": "RuntimeError: boom" if failed else None,
                          "wall_time_s": self.wall_time_s})]

    def cancel(self, handle):
        self.cancelled.append(handle)
        self.pending = [(h, point_id) for h, point_id in self.pending if h is not handle]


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


SEED_6, SEED_14 = "navigation-v3/naive/seed_6", "navigation-v3/naive/seed_14"


def naive_index(tmp_path, seeds=(6, 14)):
    return fake_index(tmp_path, Grid(("navigation-v3",), ("naive",), seeds, with_reference=False))


def test_a_failed_point_runs_again_up_to_max_failures_times(tmp_path):
    index = naive_index(tmp_path)
    drive(index, FakeEngine(fail={SEED_6: 2, SEED_14: 3}), jobs=2, max_failures=2)
    assert index.status == {SEED_6: "done", SEED_14: "failed"}
    assert {p: s["attempts"] for p, s in saved_points(tmp_path).items()} == {SEED_6: 3, SEED_14: 3}
    log = (tmp_path / SEED_6 / "run.log").read_text()
    assert "attempt 2 failed: RuntimeError: boom; retrying from its checkpoint" in log
    assert "attempt 3 failed: RuntimeError: boom\n" in (tmp_path / SEED_14 / "run.log").read_text()


def test_a_point_past_its_timeout_is_stopped_as_failed(tmp_path):
    index, engine = naive_index(tmp_path), FakeEngine(hang={SEED_6})
    started = time.monotonic()
    drive(index, engine, jobs=2, timeout=0.2)
    assert time.monotonic() - started < POLL_S  # stopped on time, not at the next redraw
    assert len(engine.cancelled) == 1 and index.status == {SEED_6: "failed", SEED_14: "done"}
    assert saved_points(tmp_path)[SEED_6]["error"] == "timed out after 0.2 s"
    assert "attempt 1 failed: timed out after 0.2 s" in (tmp_path / SEED_6 / "run.log").read_text()


def test_a_resumed_point_sums_the_wall_time_of_every_segment(tmp_path):
    index = naive_index(tmp_path, seeds=(6,))
    index.wall_time[SEED_6] = 5.0  # the segment before an interruption
    drive(index, FakeEngine(fail={SEED_6: 1}, wall_time_s=2.0), jobs=1, max_failures=1)
    assert index.status[SEED_6] == "done" and saved_points(tmp_path)[SEED_6]["wall_time_s"] == 9.0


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


# --------------------------------------------------------------------------- faults


def test_a_worker_killed_from_outside_fails_only_its_point(tmp_path):
    out, killed = tmp_path / "s", {}
    killer = in_background(kill_first_started, out, killed)
    code = sweep(*NAIVE, "--seeds", 6, 14, 20, "--jobs", 2, "--out", out)
    killer.join()
    points = saved_points(out)
    assert code == EXIT_FAILED_POINTS
    assert points.pop(killed["id"])["error"] == "worker died: killed by signal SIGKILL"
    assert [p["status"] for p in points.values()] == ["done", "done"]
    assert "worker died: killed by signal SIGKILL" in (out / killed["id"] / "run.log").read_text()


def test_a_point_past_its_timeout_is_stopped_and_a_retry_finishes_it(tmp_path):
    out = tmp_path / "s"
    assert sweep(*NAIVE, "--seeds", 6, "--out", out, "--timeout", 0.3) == EXIT_FAILED_POINTS
    point = saved_points(out)[SEED_6]
    assert point["status"] == "failed" and point["error"] == "timed out after 0.3 s"
    assert "timed out after 0.3 s" in (out / SEED_6 / "run.log").read_text()
    assert sweep(*NAIVE, "--seeds", 6, "--out", out, "--retry-failed") == 0
    assert saved_points(out)[SEED_6]["status"] == "done" and runner.is_complete(out / SEED_6)


def block_with_a_file(folder: Path) -> None:
    folder.parent.mkdir(parents=True)
    folder.write_text("in the way")


def block_with_a_read_only_folder(folder: Path) -> None:
    folder.mkdir(parents=True, mode=0o500)


@pytest.mark.parametrize("block,message", [
    (block_with_a_file, "is a file, not a directory"),
    pytest.param(block_with_a_read_only_folder, "cannot be written", marks=pytest.mark.skipif(
        os.geteuid() == 0, reason="root writes into read-only folders")),
])
def test_a_run_directory_that_cannot_be_made_fails_only_its_point(tmp_path, block, message):
    grid = Grid(("navigation-v3",), ("naive",), (6,), common={"tasks": 1, "episodes": 2, "hidden": [8]})
    index = fake_index(tmp_path, grid)  # naive and its reference
    block(tmp_path / "navigation-v3" / "naive")
    engine = LocalEngine()
    try:
        drive(index, engine, jobs=2)
    finally:
        engine.close()
    points = saved_points(tmp_path)
    assert points[SEED_6]["status"] == "failed" and message in points[SEED_6]["error"]
    assert points["navigation-v3/reference/seed_6"]["status"] == "done"


def test_retry_failed_starts_a_damaged_point_over_and_keeps_the_old_run(tmp_path, capsys):
    out = tmp_path / "s"
    args = [*NAIVE, "--seeds", 6, "--out", out]
    assert sweep(*args) == 0
    run_dir = out / SEED_6
    for name in ("summary.json", "results.npz"):  # as if stopped while finishing
        (run_dir / name).unlink()
    damaged = run_dir / "checkpoint" / "task-2" / "arrays.npz"
    damaged.write_bytes(damaged.read_bytes()[:-8])
    assert sweep(*args) == EXIT_FAILED_POINTS  # a resume refuses the damaged checkpoint
    assert "damaged" in saved_points(out)[SEED_6]["error"]
    capsys.readouterr()
    assert sweep(*args, "--retry-failed") == 0
    aside = out / (SEED_6 + ".damaged-1")
    said = [line for line in capsys.readouterr().err.splitlines() if "damaged" in line]
    assert len(said) == 1 and f"moved to {aside}" in said[0] and "starts over from scratch" in said[0]
    assert (aside / "checkpoint" / "task-2" / "arrays.npz").is_file()
    assert runner.is_complete(run_dir) and saved_points(out)[SEED_6]["status"] == "done"


def test_an_unreachable_ray_address_is_refused_at_once(capsys, tmp_path):
    pytest.importorskip("ray")
    started = time.monotonic()
    code = sweep(*NAIVE, "--seeds", 6, "--engine", "ray", "--address", "127.0.0.1:1",
                 "--out", tmp_path / "s")
    err = capsys.readouterr().err
    assert code == 2 and "--address 127.0.0.1:1: nothing answers there" in err, err
    assert len(err.strip().splitlines()) == 1 and time.monotonic() - started < 10


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("args,message", [
    (["no-such-campaign", "--out", "{tmp}/s"], "unknown campaign 'no-such-campaign'"),
    (["--envs", "navigation-v3", "--reset", "sideways", "--out", "{tmp}/s"], "invalid choice: 'sideways'"),
    (["--envs", "navigation-v3", "--seeds", "-2", "--out", "{tmp}/s"], "is not a seed"),
    (["--envs", "navigation-v3", "--methods", "naive", "--hidden", "0", "--out", "{tmp}/s"], "is not a positive integer"),
    (["--envs", "navigation-v3"], "--out DIR is required"),
    (["status", "{tmp}"], "holds no sweep"),
    (["status"], "the following arguments are required: DIR"),
    (["--envs", "navigation-v3", "--max-failures", "-1", "--out", "{tmp}/s"],
     "is not a non-negative integer"),
    (["--envs", "navigation-v3", "--timeout", "0", "--out", "{tmp}/s"], "is not a positive number"),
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


HOLD_THE_LOCK = """
import sys, time
from dgcrl_ref.config import RunError
from dgcrl_ref.sweep.index import SweepLock
time.sleep(max(0.0, float(sys.argv[2]) - time.time()))
try:
    with SweepLock(sys.argv[1]):
        print("won", flush=True)
        sys.stdin.read()  # holds the lock until the test closes stdin
except RunError:
    print("lost", flush=True)
"""


def lock_holder(sweep_dir: Path, at: float = 0.0) -> subprocess.Popen:
    """A process that takes the sweep's lock at time ``at`` and says whether it won."""
    return subprocess.Popen([sys.executable, "-c", HOLD_THE_LOCK, str(sweep_dir), str(at)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)


def test_a_running_sweep_holds_its_directory(tmp_path):
    lock = tmp_path / "s" / "sweep.lock"
    holder = lock_holder(tmp_path / "s")
    try:
        assert holder.stdout.readline() == "won\n"
        with pytest.raises(RunError, match=f"another sweep \\(pid {holder.pid}\\)"):
            with SweepLock(tmp_path / "s"):
                pass
        assert driver_alive(tmp_path / "s")
    finally:
        holder.kill()
        holder.wait()
    assert lock.read_text().strip() == str(holder.pid) and not driver_alive(tmp_path / "s")
    with SweepLock(tmp_path / "s"):  # a dead driver's stale lock file is taken over
        assert lock.read_text().strip() == str(os.getpid())
    assert not driver_alive(tmp_path / "s")


def test_of_two_drivers_started_at_once_exactly_one_wins(tmp_path):
    at = time.time() + 2.0  # both have imported dgcrl_ref by then
    racers = [lock_holder(tmp_path / "s", at) for _ in range(2)]
    try:
        said = sorted(racer.stdout.readline().strip() for racer in racers)
    finally:
        for racer in racers:
            racer.communicate(timeout=60)
    assert said == ["lost", "won"]


@pytest.mark.parametrize("env", sorted(PRESETS))
def test_every_env_and_method_has_a_cost_and_learners_scale_with_the_tasks(env):
    for method in ALL_METHODS:
        full = cost.point_minutes(env, method, {})
        assert 0 < full < 1e4, (env, method)
        if method not in ("itr", "etr"):  # a replay's few seconds are one flat figure
            assert cost.point_minutes(env, method, {"tasks": 5}) == pytest.approx(full / 10)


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
    assert f"Sweep {partial}: 1 of 10 points have no run here yet: navigation-v3/naive seed 14 (not here)." in out
    # --seeds: only the points of those seeds count
    assert report.main([str(partial), "--reps", "20", "--seeds", "6"]) == 0
    assert "have no run here yet" not in capsys.readouterr().out
    shutil.rmtree(partial / "navigation-v3" / "naive" / "seed_6")  # the seeds of one row, listed once
    assert report.main([str(partial), "--reps", "20"]) == 0
    assert "2 of 10 points have no run here yet: navigation-v3/naive seeds 6, 14 (not here)." in capsys.readouterr().out


@pytest.mark.parametrize("argv,set_name", [
    (["main-navigation"], "paper-level"),
    (["ablation-reset", "sensitivity-demos", "curriculum"], "paper-level"),
    (["main-navigation", "--demos", "default"], None),
])
def test_campaigns_start_from_the_paper_level_set_unless_told(tmp_path, argv, set_name):
    """The published tables use the paper-level sets, so the campaigns that regenerate them do."""
    args = sweep_cli._parser().parse_args([*argv, "--envs", "navigation-v1", "--seeds", "6",
                                           "--out", str(tmp_path)])
    for point in sweep_cli.points_of(sweep_cli.grids(args)):
        settings = point.settings(tmp_path)
        if point.method in ("dgcrl", "itr"):
            assert settings.get("demos") == set_name, point.id
