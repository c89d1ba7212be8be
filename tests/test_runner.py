"""End-to-end runs of every method, determinism, resume and the CLI's refusals."""
import json

import numpy as np
import pytest

from dgcrl_ref import cli, runner
from dgcrl_ref.config import RunError, options_for, resolve_config
from dgcrl_ref.io import load_npz
from dgcrl_ref.repository import Repository

TINY = dict(tasks=3, episodes=3, hidden=(16, 16), batch_size=32)


def tiny_config(env="navigation-v3", method="dgcrl", seed=6, demos_dir=None, **extra):
    return resolve_config(env, method, seed, **options_for(method, **{**TINY, "demos": demos_dir, **extra}))


def results(run_dir):
    return load_npz(run_dir / "results.npz")


@pytest.mark.parametrize("version", [1, 2, 3])
@pytest.mark.parametrize("method", ["dgcrl", "naive", "reference", "itr"])
def test_every_method_runs_on_every_version(tmp_path, demos, version, method):
    demos_dir = str(demos / f"v{version}") if method in ("dgcrl", "itr") else None
    config = tiny_config(f"navigation-v{version}", method, demos_dir=demos_dir)
    summary = runner.run(config, tmp_path / "run")
    res = results(tmp_path / "run")
    assert res["learning_curves"].shape == (3, 3) and np.isfinite(res["learning_curves"]).all()
    assert res["p_final"].shape == (3,) and np.isfinite(res["p_end_of_task"]).all()
    assert summary["average_performance"] == pytest.approx(res["p_final"].mean())
    assert summary["forgetting"] == pytest.approx((res["p_end_of_task"] - res["p_final"]).mean())
    assert summary["versions"]["numpy"] == np.__version__ and "gymnasium" in summary["versions"]
    if method == "itr":  # no learning: a flat curve and nothing forgotten
        assert np.all(res["learning_curves"] == res["learning_curves"][:, :1])
        assert summary["forgetting"] == 0
    if method == "dgcrl":
        repo = Repository.load(tmp_path / "run" / "repository")
        assert len(repo) == len(Repository.load(demos / f"v{version}")) + res["added"].sum()


@pytest.mark.parametrize("version", [1, 2, 3])
def test_etr_executes_the_grown_repository(tmp_path, demos, version):
    env = f"navigation-v{version}"
    runner.run(tiny_config(env, demos_dir=str(demos / f"v{version}")), tmp_path / "dgcrl")
    summary = runner.run(tiny_config(env, "etr", demos_dir=str(tmp_path / "dgcrl")), tmp_path / "etr")
    grown = len(Repository.load(tmp_path / "dgcrl" / "repository"))
    assert summary["repository_size"] == grown


def test_same_seed_same_run(tmp_path, demos):
    for name in ("a", "b"):
        runner.run(tiny_config(demos_dir=str(demos / "v3")), tmp_path / name)
    ra, rb = results(tmp_path / "a"), results(tmp_path / "b")
    for key in ra:
        np.testing.assert_array_equal(ra[key], rb[key])
    repo_a, repo_b = (Repository.load(tmp_path / n / "repository") for n in "ab")
    assert len(repo_a) == len(repo_b)
    for x, y in zip(repo_a, repo_b):
        np.testing.assert_array_equal(x.actions, y.actions)


def test_other_seed_other_run(tmp_path, demos):
    runner.run(tiny_config(demos_dir=str(demos / "v3")), tmp_path / "a")
    runner.run(tiny_config(seed=7, demos_dir=str(demos / "v3")), tmp_path / "b")
    assert not np.array_equal(results(tmp_path / "a")["learning_curves"],
                              results(tmp_path / "b")["learning_curves"])


class Interrupted(Exception):
    pass


@pytest.mark.parametrize("method", ["dgcrl", "naive"])
def test_resume_equals_uninterrupted(tmp_path, demos, monkeypatch, method):
    demos_dir = str(demos / "v3") if method == "dgcrl" else None
    config = tiny_config(method=method, demos_dir=demos_dir)
    runner.run(config, tmp_path / "whole")

    original = runner._Run.save_checkpoint
    calls = []

    def save_then_die(self):
        original(self)
        calls.append(1)
        if len(calls) == 2:  # killed right after task 2's checkpoint
            raise Interrupted

    monkeypatch.setattr(runner._Run, "save_checkpoint", save_then_die)
    with pytest.raises(Interrupted):
        runner.run(config, tmp_path / "cut")
    monkeypatch.setattr(runner._Run, "save_checkpoint", original)
    assert not (tmp_path / "cut" / "summary.json").exists()
    with pytest.raises(RunError, match="--resume"):
        runner.run(config, tmp_path / "cut")
    runner.run(config, tmp_path / "cut", resume=True)
    whole, cut = results(tmp_path / "whole"), results(tmp_path / "cut")
    for key in whole:
        np.testing.assert_array_equal(whole[key], cut[key], err_msg=key)


def test_resume_refuses_a_different_configuration(tmp_path, demos):
    runner.run(tiny_config(demos_dir=str(demos / "v3")), tmp_path / "run")
    with pytest.raises(RunError, match="different configuration"):
        runner.run(tiny_config(demos_dir=str(demos / "v3"), episodes=4), tmp_path / "run", resume=True)


def cli_run(capsys, *args):
    """Exit code and stderr of the CLI; argparse's own refusals exit through SystemExit."""
    try:
        code = cli.main(list(args))
    except SystemExit as exit_info:
        code = exit_info.code
    return code, capsys.readouterr().err


@pytest.mark.parametrize("args,message", [
    (["navigation-v9"], "invalid choice"),
    (["navigation-v3", "--method", "magic"], "invalid choice"),
    (["navigation-v3", "--episodes", "-3"], "positive"),
    (["navigation-v3", "--tasks", "0"], "positive"),
    (["navigation-v3", "--demos", "/no/such/repository"], "does not exist"),
    (["navigation-v3", "--demos", "1.5"], "fraction"),
    (["navigation-v3", "--method", "etr"], "--demos"),
    (["navigation-v3", "--method", "naive", "--reset", "actor"], "does not apply"),
    (["navigation-v3", "--backend", "jax"], "unknown backend"),
    (["navigation-v3", "--seeds", "6", "6"], "twice"),
])
def test_cli_refuses_bad_arguments(capsys, tmp_path, args, message):
    code, err = cli_run(capsys, *args, "--out", str(tmp_path / "out"))
    assert code == 2
    assert message in err
    assert not (tmp_path / "out").exists()


def test_cli_never_overwrites_a_run(capsys, tmp_path, demos):
    out = tmp_path / "out"
    args = ["navigation-v1", "--demos", str(demos / "v1"), "--tasks", "2", "--episodes", "2",
            "--hidden", "8", "--out", str(out), "--quiet"]
    assert cli.main(args) == 0
    before = (out / "seed_6" / "results.npz").read_bytes()
    code, err = cli_run(capsys, *args)
    assert code == 2 and "already holds files" in err
    assert (out / "seed_6" / "results.npz").read_bytes() == before
    assert cli.main(args + ["--resume"]) == 0  # a finished run resumes to itself
    assert (out / "seed_6" / "results.npz").read_bytes() == before


def test_a_run_killed_while_writing_its_first_config_starts_afresh(tmp_path, demos):
    """A kill between an atomic write and its rename leaves ``.config.json.XXXX.tmp`` (and the
    sweep's run.log) in the run folder: that is no run, so the next attempt starts afresh and
    removes the leftover; any other file still makes the folder someone else's."""
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / runner.RUN_LOG).write_text("started\n")
    (run_dir / ".config.json.k2j4x9_q.tmp").write_text('{"env": "navig')
    runner.run(tiny_config(demos_dir=demos / "v3", tasks=1), run_dir)
    assert runner.is_complete(run_dir)
    assert not list(run_dir.glob(".*.tmp"))
    assert (run_dir / runner.RUN_LOG).read_text() == "started\n"
    other = tmp_path / "other"
    other.mkdir()
    (other / ".config.json.k2j4x9_q.tmp").write_text("")
    (other / "notes.txt").write_text("mine")
    with pytest.raises(RunError, match="already holds files"):
        runner.run(tiny_config(demos_dir=demos / "v3", tasks=1), other)
    assert (other / ".config.json.k2j4x9_q.tmp").exists()


def test_cli_writes_one_folder_per_seed(tmp_path, demos):
    out = tmp_path / "out"
    assert cli.main(["navigation-v2", "--demos", str(demos / "v2"), "--tasks", "1", "--episodes", "2",
                     "--hidden", "8", "--seeds", "6", "14", "--out", str(out), "--quiet"]) == 0
    for seed in (6, 14):
        config = json.loads((out / f"seed_{seed}" / "config.json").read_text())
        assert config["seed"] == seed and config["td3"]["hidden"] == [8]
        assert (out / f"seed_{seed}" / "summary.json").is_file()


def test_the_released_loop_is_told_whether_a_task_was_guided_before(tmp_path, monkeypatch):
    """A gated task's noise depends on the sequence so far (released_loop._plain_td3_task): the
    runner tells task i whether any task before it had a guide, as the trace records."""
    from dgcrl_ref import released_loop

    told, original = [], released_loop.learn_task

    def spy(*args, guided_before, **kwargs):
        told.append(guided_before)
        return original(*args, guided_before=guided_before, **kwargs)

    monkeypatch.setattr(released_loop, "learn_task", spy)
    runner.run(tiny_config("navigation-v3", tasks=4), tmp_path / "run")  # the shipped set guides
    guided = (results(tmp_path / "run")["guide_index"] >= 0).any(axis=1)
    assert told == [bool(guided[:i].any()) for i in range(4)]
    assert told[0] is False and any(told)
