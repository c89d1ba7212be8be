"""Runs of the policy-gradient baselines from a run directory (dgcrl_ref/pg/runner.py,
dgcrl_ref/pg/config.py, dgcrl_ref/pg/task_loop.py): the files, resume equal to an
uninterrupted run for every method, and refusals (damaged checkpoint, other configuration)."""
import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from dgcrl_ref import checkpoint
from dgcrl_ref.config import RunError
from dgcrl_ref.io import load_npz
from dgcrl_ref.pg import runner
from dgcrl_ref.pg.config import PG_METHODS, PGConfig, resolve_pg_config
from dgcrl_ref.pg.task_loop import TaskLoop


def tiny(method, seed=3, **changes):
    """3 tasks of navigation-v1, 2 iterations of 4 rollouts, small networks."""
    config = resolve_pg_config("navigation-v1", method, seed, tasks=3, iterations=2,
                               hidden=(6, 6) if method == "adaptive" else (8, 8))
    return dataclasses.replace(config, batch_size=4, **changes)


def stop_before_task(monkeypatch, k):
    """Make the run raise KeyboardInterrupt as task k (0-based) would start, once."""
    real = TaskLoop.learn

    def learn(self, i):
        if i == k:
            monkeypatch.setattr(TaskLoop, "learn", real)
            raise KeyboardInterrupt
        real(self, i)

    monkeypatch.setattr(TaskLoop, "learn", learn)


def same_files(a, b):
    ra, rb = load_npz(a / "results.npz"), load_npz(b / "results.npz")
    assert sorted(ra) == sorted(rb)
    for name in ra:
        assert ra[name].dtype == rb[name].dtype and ra[name].tobytes() == rb[name].tobytes(), name
    assert (a / "progress.csv").read_bytes() == (b / "progress.csv").read_bytes()


@pytest.mark.parametrize("method", PG_METHODS)
def test_resume_equals_an_uninterrupted_run(method, tmp_path, monkeypatch):
    config = tiny(method)
    summary = runner.run(config, tmp_path / "whole")
    stop_before_task(monkeypatch, 2)
    with pytest.raises(KeyboardInterrupt):
        runner.run(config, tmp_path / "cut")
    assert checkpoint.tasks_done(tmp_path / "cut" / "checkpoint") == 2
    resumed = runner.run(config, tmp_path / "cut", resume=True)
    same_files(tmp_path / "whole", tmp_path / "cut")
    assert resumed["average_performance"] == summary["average_performance"]
    results = load_npz(tmp_path / "whole" / "results.npz")
    assert results["learning_curves"].shape == (3, 2)
    assert results["p_final"].shape == results["p_end_of_task"].shape == (3,)
    assert summary["average_performance"] == pytest.approx(results["p_final"].mean())


def test_a_finished_runs_loop_loads_from_its_checkpoint(tmp_path):
    """load_loop gives the policies the run ended with: their p_i(T) are the run's, bit for bit
    (evaluation draws its own per-task streams)."""
    config = tiny("llirl")
    runner.run(config, tmp_path / "run")
    loop = runner.load_loop(tmp_path / "run")
    assert loop.tasks_done == config.tasks
    stored = load_npz(tmp_path / "run" / "results.npz")["p_final"]
    assert loop.result().p_final.tobytes() == stored.tobytes()
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "config.json").write_text(json.dumps(config.to_json()))
    with pytest.raises(checkpoint.CheckpointError, match="no checkpoint"):
        runner.load_loop(tmp_path / "empty")


def test_the_run_directory(tmp_path):
    config = tiny("robust")
    runner.run(config, tmp_path / "run")
    stored = json.loads((tmp_path / "run" / "config.json").read_text())
    assert PGConfig.from_json(stored) == config
    rows = (tmp_path / "run" / "progress.csv").read_text().splitlines()
    assert rows[0] == "task,iteration,value"
    assert [r.split(",")[0] for r in rows[1:]] == ["-1"] * 2 + ["0"] * 2 + ["1"] * 2 + ["2"] * 2
    results = load_npz(tmp_path / "run" / "results.npz")
    values = [float(r.split(",")[2]) for r in rows[1:]]
    assert values[:2] == list(results["pretrain_curve"])
    assert values[2:] == list(results["learning_curves"].ravel())
    tasks = load_npz(tmp_path / "run" / "tasks.npz")["tasks"]
    assert tasks.shape == (3, 2)


def test_a_damaged_checkpoint_is_refused(tmp_path, monkeypatch):
    config = tiny("pg-naive")
    stop_before_task(monkeypatch, 2)
    with pytest.raises(KeyboardInterrupt):
        runner.run(config, tmp_path / "run")
    learner = tmp_path / "run" / "checkpoint" / "task-2" / "learner.npz"
    learner.write_bytes(learner.read_bytes()[:-3])
    with pytest.raises(checkpoint.CheckpointError, match="damaged"):
        runner.run(config, tmp_path / "run", resume=True)


def test_another_configuration_or_no_resume_is_refused(tmp_path, monkeypatch):
    stop_before_task(monkeypatch, 1)
    with pytest.raises(KeyboardInterrupt):
        runner.run(tiny("maml"), tmp_path / "run")
    with pytest.raises(RunError, match="--resume"):
        runner.run(tiny("maml"), tmp_path / "run")
    with pytest.raises(RunError, match="differs in: seed"):
        runner.run(tiny("maml", seed=4), tmp_path / "run", resume=True)


def test_bad_settings_are_refused():
    with pytest.raises(RunError, match="unknown policy-gradient method"):
        resolve_pg_config("navigation-v1", "naive")
    with pytest.raises(RunError, match="iterations must be a positive"):
        resolve_pg_config("navigation-v1", "robust", iterations=0)
    with pytest.raises(RunError, match="two widths"):
        resolve_pg_config("navigation-v1", "adaptive", hidden=(8, 8, 8))
    assert resolve_pg_config("hopper", "llirl").iterations == 200  # hopper_llirl.sh: num_iter 200
    with pytest.raises(RunError, match="float32 or float64"):
        resolve_pg_config("navigation-v1", "adaptive", dtype="float16")
    with pytest.raises(RunError, match="float64 only"):
        resolve_pg_config("navigation-v1", "pg-naive", dtype="float32")


def test_adaptive_runs_in_float32_by_default_and_float64_on_request(tmp_path):
    """Adaptive's policy, its checkpoint and its stored config hold the arithmetic it ran in; the
    Gaussian MLP methods stay float64; a config.json of before the field reads as float64."""
    assert resolve_pg_config("navigation-v1", "pg-naive").dtype == "float64"
    for dtype in ("float32", "float64"):
        config = tiny("adaptive", dtype=dtype)
        loop = config.make_loop()
        loop.prepare()
        assert {p.params.dtype for p in loop.policies.values()} == {np.dtype(dtype)}
        runner.run(config, tmp_path / dtype)
        stored = json.loads((tmp_path / dtype / "config.json").read_text())
        assert PGConfig.from_json(stored) == config
    assert resolve_pg_config("navigation-v1", "adaptive").dtype == "float32"
    results = [load_npz(tmp_path / d / "results.npz") for d in ("float32", "float64")]
    assert not np.array_equal(results[0]["learning_curves"], results[1]["learning_curves"])
    older = {key: value for key, value in tiny("robust").to_json().items() if key != "dtype"}
    assert PGConfig.from_json(older).dtype == "float64"


def test_the_command_line_runs_a_method(tmp_path):
    out = tmp_path / "out"
    args = [sys.executable, "-m", "dgcrl_ref", "navigation-v1", "--method", "pg-naive", "--tasks", "2",
            "--iterations", "1", "--hidden", "4", "--out", str(out), "--quiet"]
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "seed_6" / "summary.json").read_text())
    assert summary["method"] == "pg-naive" and summary["iterations"] == 1
    assert np.isfinite(summary["average_performance"])
    refused = subprocess.run([*args[:-1], "--reset", "actor"], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "--reset" in refused.stderr
    refused = subprocess.run([*args[:-1], "--dtype", "float32"], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "float64 only" in refused.stderr


def test_sweep_points_of_the_policy_gradient_methods(tmp_path):
    from dgcrl_ref.methods import resolve
    from dgcrl_ref.sweep.points import Grid, expand

    grid = Grid(("navigation-v1",), ("robust", "dgcrl"), (6,), {"reset": ("actor", "critic")},
                {"demos": "paper-level", "tasks": 2, "iterations": 3, "episodes": 4})
    points = expand(grid)
    assert [p.label for p in points] == ["robust", "dgcrl+reset=actor", "dgcrl+reset=critic", "reference"]
    robust = points[0]
    assert robust.settings(tmp_path) == {"tasks": 2, "iterations": 3}  # no demos, reset or episodes
    config = resolve(robust.env, robust.method, robust.seed, **robust.settings(tmp_path))
    assert isinstance(config, PGConfig) and (config.tasks, config.iterations) == (2, 3)
    assert "iterations" not in points[-1].settings(tmp_path)  # the TD3 reference takes episodes
    assert expand(Grid(("navigation-v1",), ("llirl",), (6,)))[-1].method == "reference"  # FT needs it
    with pytest.raises(RunError, match="takes no demos"):
        resolve("navigation-v1", "maml", 6, demos="paper-level")
    with pytest.raises(RunError, match="iterations is a setting of the policy-gradient methods"):
        resolve("navigation-v1", "dgcrl", 6, iterations=3)


def test_a_sweep_runs_a_policy_gradient_point_like_a_run(tmp_path):
    out = tmp_path / "sweep"
    args = [sys.executable, "-m", "dgcrl_ref", "sweep", "--envs", "navigation-v1", "--methods", "pg-naive",
            "--tasks", "2", "--iterations", "1", "--hidden", "4", "--no-reference", "--out", str(out),
            "--jobs", "1", "--quiet"]
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    config = resolve_pg_config("navigation-v1", "pg-naive", 6, tasks=2, iterations=1, hidden=(4,))
    runner.run(config, tmp_path / "alone")
    same_files(out / "navigation-v1" / "pg-naive" / "seed_6", tmp_path / "alone")


def test_rerun_of_a_policy_gradient_run_gives_its_results(tmp_path):
    from dgcrl_ref import rerun

    runner.run(tiny("llirl"), tmp_path / "run")
    assert rerun.main([str(tmp_path / "run"), "--out", str(tmp_path / "again"), "--quiet"]) == 0
    same_files(tmp_path / "run", tmp_path / "again")
    config = json.loads((tmp_path / "run" / "config.json").read_text())
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "config.json").write_text(json.dumps({**config, "iterations": 0}))
    assert rerun.main([str(tmp_path / "bad"), "--out", str(tmp_path / "never")]) == 2


def test_the_cost_benchmark_splits_a_task(capsys):
    from dgcrl_ref.pg import bench

    m = bench.measure("navigation-v1", "robust", 1)
    assert m["prepare_s"] > 0 and m["iteration_s"] > 0 and 0 < m["rollout_share"] < 1
    assert bench.main(["--env", "navigation-v1", "--methods", "pg-naive", "--iterations", "1"]) == 0
    assert "| pg-naive |" in capsys.readouterr().out


def test_the_report_reads_an_unfinished_policy_gradient_run(tmp_path, monkeypatch, capsys):
    from dgcrl_ref import report

    stop_before_task(monkeypatch, 2)
    with pytest.raises(KeyboardInterrupt):
        runner.run(tiny("robust"), tmp_path / "runs" / "robust")
    assert report.main([str(tmp_path / "runs")]) == 0
    out = capsys.readouterr().out
    assert "| navigation-v1 | robust |" in out and "unfinished" in out


def test_the_reward_variant_reaches_the_environments(tmp_path):
    """v1's reward is the same in every variant (SPEC.md section 2): same bits; v3's is not."""
    for env, same in (("navigation-v1", True), ("navigation-v3", False)):
        runs = {}
        for reward in ("authors", "llirl"):
            config = dataclasses.replace(tiny("robust"), env=env, reward=reward)
            runner.run(config, tmp_path / env / reward)
            runs[reward] = load_npz(tmp_path / env / reward / "results.npz")["learning_curves"]
        assert np.array_equal(runs["authors"], runs["llirl"]) == same, env
    with pytest.raises(RunError, match="navigation reward"):
        resolve_pg_config("hopper", "robust", reward="llirl")
    from dgcrl_ref.methods import resolve

    with pytest.raises(RunError, match="not of dgcrl"):
        resolve("navigation-v3", "dgcrl", 6, reward="llirl")
