"""``python -m dgcrl_ref.crosscheck curriculum``: another implementation's curriculum trace
replayed through our rules (our own trace agrees; one flipped decision is found)."""
import csv

import pytest

from dgcrl_ref import crosscheck, runner
from test_runner import tiny_config


@pytest.fixture(scope="module")
def traces(tmp_path_factory, demos):
    """progress.csv of a tiny dgcrl run under each reading (3 tasks x 3 episodes)."""
    root = tmp_path_factory.mktemp("traces")
    for curriculum in ("per-episode", "paper"):
        config = tiny_config(demos_dir=str(demos / "v3"), curriculum=curriculum, episodes=6)
        runner.run(config, root / curriculum)
    return root


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write(path, table):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)
    return path


@pytest.mark.parametrize("curriculum", ["per-episode", "paper"])
def test_our_own_trace_agrees(traces, curriculum, capsys):
    trace = traces / curriculum / "progress.csv"
    assert crosscheck.main(["curriculum", str(trace), "--curriculum", curriculum, "--delta-h", "5"]) == 0
    assert "every decision agrees" in capsys.readouterr().out


def test_the_other_reading_is_told_apart(traces, capsys):
    trace = traces / "paper" / "progress.csv"
    assert crosscheck.main(["curriculum", str(trace), "--curriculum", "per-episode",
                            "--delta-h", "5"]) == 1
    assert "first difference" in capsys.readouterr().out


@pytest.mark.parametrize("column", ["added", "rolled_back"])
def test_one_flipped_decision_is_found_at_its_row(traces, tmp_path, capsys, column):
    table = rows(traces / "per-episode" / "progress.csv")
    k = len(table) // 2
    table[k][column] = "0" if table[k][column] in ("1", "True", "true") else "1"
    trace = write(tmp_path / "flipped.csv", table)
    assert crosscheck.main(["curriculum", str(trace), "--curriculum", "per-episode",
                            "--delta-h", "5"]) == 1
    out = capsys.readouterr().out
    assert f"line {k + 2} (task {table[k]['task']}, episode {table[k]['episode']})" in out
    assert "we decide" in out


def test_a_changed_horizon_is_found_after_the_row_that_set_it(traces, tmp_path, capsys):
    table = rows(traces / "per-episode" / "progress.csv")
    k = next(i for i in range(1, len(table)) if table[i]["task"] == table[i - 1]["task"])
    table[k]["horizons"] = str(int(table[k]["horizons"]) + 1)
    trace = write(tmp_path / "h.csv", table)
    assert crosscheck.main(["curriculum", str(trace), "--curriculum", "per-episode",
                            "--delta-h", "5"]) == 1
    assert f"line {k + 1} " in capsys.readouterr().out


@pytest.mark.parametrize("mangle,message", [
    (lambda t: [{k: v for k, v in r.items() if k != "betas"} for r in t], "missing column(s) betas"),
    (lambda t: [{**t[0], "learning_curves": "abc"}, *t[1:]], "line 2: not a trace row"),
    (lambda t: [{**t[0], "added": "maybe"}, *t[1:]], "line 2: not a trace row"),
    (lambda t: [t[1], t[0], *t[2:]], "task, then episode order"),
])
def test_a_malformed_trace_is_bad_input(traces, tmp_path, capsys, mangle, message):
    trace = write(tmp_path / "bad.csv", mangle(rows(traces / "paper" / "progress.csv")))
    assert crosscheck.main(["curriculum", str(trace), "--curriculum", "paper", "--delta-h", "5"]) == 2
    assert message in capsys.readouterr().err


# --------------------------------------------------------------------------- released-code: tests


@pytest.fixture(scope="module", params=["navigation", "locomotion"])
def test_trace(request, tmp_path_factory):
    """(branch, path): one row per test of the released code's loop on 2 tasks of a point env
    (horizon 15, a test every 4 steps, Delta_h = 2; seed 3 makes tests that pass, fail and
    join under both branches), written from released_loop's ``on_test``."""
    import numpy as np
    from fakes import LinearLearner, make_point_env
    from test_released_loop import H, task_repository

    from dgcrl_ref import released_loop
    from dgcrl_ref.curriculum import CurriculumConfig
    from dgcrl_ref.replay import ReplayBuffer

    branch, rows_ = request.param, []
    rng = np.random.default_rng(3)
    goal = rng.uniform(-1, 1, 2)
    repo = task_repository(rng, goal)
    learner = LinearLearner(2, 2, 1.0, rng=np.random.default_rng(4))
    buffer = ReplayBuffer(2, 2, 10_000)
    config = CurriculumConfig(episodes=10, delta_h=2, batch_size=8, exploration_noise=0.3,
                              reset="none", curriculum="released-code", branch=branch)
    original, released_loop.TEST_EVERY = released_loop.TEST_EVERY, 4
    try:
        for i, task in enumerate([goal, 0.9 * goal]):
            env, eval_env = make_point_env(H), make_point_env(H)
            env.unwrapped.set_task(task)
            eval_env.unwrapped.set_task(task)
            released_loop.learn_task(i, env, eval_env, learner, buffer, repo, config,
                                     np.random.default_rng(8 + i), on_test=rows_.append)
    finally:
        released_loop.TEST_EVERY = original
    assert any(r["passed"] for r in rows_) and any(r["joined"] for r in rows_)
    assert any(not r["passed"] for r in rows_)
    table = [{k: (int(v) if isinstance(v, (bool, np.bool_)) else v) for k, v in r.items()} for r in rows_]
    return branch, write(tmp_path_factory.mktemp("tests") / f"{branch}.csv", table)


def released(trace, branch, *extra):
    return crosscheck.main(["curriculum", str(trace), "--curriculum", "released-code",
                            "--delta-h", "2", "--branch", branch, "--horizon", str(15), *extra])


def test_our_own_test_rows_agree(test_trace, capsys):
    branch, trace = test_trace
    assert released(trace, branch) == 0
    assert "every decision agrees with --curriculum released-code" in capsys.readouterr().out


def test_the_other_branch_is_told_apart(test_trace, capsys):
    branch, trace = test_trace
    other = "locomotion" if branch == "navigation" else "navigation"
    assert released(trace, other) == 1
    assert "first difference" in capsys.readouterr().out


@pytest.mark.parametrize("column", ["passed", "joined"])
def test_one_flipped_test_is_found_at_its_row(test_trace, tmp_path, capsys, column):
    branch, trace = test_trace
    table = rows(trace)
    k = next(i for i, r in enumerate(table) if r[column] == "1")
    table[k][column] = "0"
    assert released(write(tmp_path / "flipped.csv", table), branch) == 1
    out = capsys.readouterr().out
    assert f"line {k + 2} (task {table[k]['task']}, episode {table[k]['episode']})" in out
    assert "we decide" in out


def test_a_changed_threshold_is_found_after_the_test_that_set_it(test_trace, tmp_path, capsys):
    branch, trace = test_trace
    table = rows(trace)
    k = next(i for i in range(1, len(table)) if table[i]["task"] == table[i - 1]["task"])
    table[k]["thresholds"] = repr(float(table[k]["thresholds"]) - 1.0)
    assert released(write(tmp_path / "thr.csv", table), branch) == 1
    assert f"line {k + 1} " in capsys.readouterr().out


def test_a_malformed_test_row_is_bad_input(test_trace, tmp_path, capsys):
    branch, trace = test_trace
    table = [{k: v for k, v in r.items() if k != "test_lengths"} for r in rows(trace)]
    assert released(write(tmp_path / "bad.csv", table), branch) == 2
    assert "missing column(s) test_lengths" in capsys.readouterr().err
