"""The per-episode trace: in results.npz, in every checkpoint, in progress.csv as the run goes,
and in TensorBoard on request."""
import csv
import importlib.util

import numpy as np
import pytest

from dgcrl_ref import cli, runner, trace
from dgcrl_ref.config import resolve_config
from dgcrl_ref.io import load_npz

TASKS, EPISODES = 3, 4


def config_for(demos, **extra):
    extra = {"curriculum": "per-episode", **extra}
    return resolve_config("navigation-v3", "dgcrl", 6, tasks=TASKS, episodes=EPISODES, hidden=(8,),
                          batch_size=32, demos=str(demos / "v3"), **extra)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def traced(tmp_path_factory, demos):
    run_dir = tmp_path_factory.mktemp("traced") / "run"
    runner.run(config_for(demos), run_dir)
    return run_dir


def test_results_hold_every_trace_field(traced):
    results = load_npz(traced / "results.npz")
    for name, field in trace.FIELDS.items():
        assert results[name].shape == (TASKS, EPISODES) and results[name].dtype == field.dtype, name
    assert np.isfinite(results["thresholds"]).all() and (results["guide_index"] >= 0).all()
    # One update per step once the (per-task cleared) buffer holds a batch of 32: after C
    # transitions, max(0, C - 31) updates in all.
    made = np.maximum(np.cumsum(results["train_lengths"], axis=1) - 31, 0)
    np.testing.assert_array_equal(results["updates"], np.diff(made, axis=1, prepend=0))


def test_progress_csv_has_one_row_per_episode_equal_to_the_results(traced):
    rows, results = read_csv(traced / "progress.csv"), load_npz(traced / "results.npz")
    assert len(rows) == TASKS * EPISODES
    for row in rows:
        i, e = int(row["task"]), int(row["episode"])
        for name in trace.FIELDS:
            assert np.float64(row[name]) == results[name][i, e] or (
                np.isnan(float(row[name])) and np.isnan(results[name][i, e])), (name, i, e)


def test_checkpoint_holds_the_trace(traced):
    latest = traced / "checkpoint" / f"task-{TASKS}" / "arrays.npz"
    arrays, results = load_npz(latest), load_npz(traced / "results.npz")
    for name in trace.FIELDS:
        np.testing.assert_array_equal(arrays[name], results[name])


def test_paper_reading_keeps_its_guide_and_starts_at_h(tmp_path, demos):
    runner.run(config_for(demos, curriculum="paper"), tmp_path / "paper")
    results = load_npz(tmp_path / "paper" / "results.npz")
    assert (results["horizons"][:, 0] == 100).all()  # h = H at the start of every task
    for i in range(TASKS):
        assert len(set(results["guide_index"][i])) == 1 and len(set(results["thresholds"][i])) == 1


def test_a_resumed_run_rewrites_progress_csv_without_duplicates(monkeypatch, tmp_path, demos, traced):
    original, calls = runner._Run.save_checkpoint, []

    def stop_after_two(self):
        original(self)
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner._Run, "save_checkpoint", stop_after_two)
    with pytest.raises(KeyboardInterrupt):
        runner.run(config_for(demos), tmp_path / "run")
    monkeypatch.setattr(runner._Run, "save_checkpoint", original)
    runner.run(config_for(demos), tmp_path / "run", resume=True)
    assert read_csv(tmp_path / "run" / "progress.csv") == read_csv(traced / "progress.csv")


def test_the_released_codes_loop_resumes_to_the_same_bits(monkeypatch, tmp_path, demos):
    """--curriculum released-code on navigation: every field in results.npz, tests counted,
    gated tasks without a guide; an interrupted run resumed equals the uninterrupted one."""
    config = config_for(demos, curriculum="released-code")
    assert (config.beta_schedule, config.noise_schedule) == ("fixed", "schedule")
    runner.run(config, tmp_path / "whole")
    original, calls = runner._Run.save_checkpoint, []

    def stop_after_one(self):
        original(self)
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner._Run, "save_checkpoint", stop_after_one)
    with pytest.raises(KeyboardInterrupt):
        runner.run(config, tmp_path / "run")
    monkeypatch.setattr(runner._Run, "save_checkpoint", original)
    runner.run(config, tmp_path / "run", resume=True)
    whole, resumed = load_npz(tmp_path / "whole" / "results.npz"), load_npz(tmp_path / "run" / "results.npz")
    assert whole.keys() == resumed.keys() >= set(trace.FIELDS)
    for name in whole:
        np.testing.assert_array_equal(whole[name], resumed[name])
    guided = whole["guide_index"] >= 0
    assert np.isfinite(whole["thresholds"][guided]).all() and np.isnan(whole["thresholds"][~guided]).all()
    assert (whole["tests"][~guided] == 0).all()
    # One test per 100 environment steps of each guided task.
    steps = np.where(guided, whole["train_lengths"], 0).sum(axis=1)
    assert (whole["tests"].sum(axis=1) == steps // 100).all()


def test_tensorboard_without_the_extra_is_refused(monkeypatch, capsys, tmp_path, demos):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "tensorboardX" else real(name, *a))
    code = cli.main(["navigation-v3", "--demos", str(demos / "v3"), "--tasks", "1", "--episodes", "1",
                     "--tensorboard", str(tmp_path / "tb"), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "tensorboard extra" in err and not (tmp_path / "out").exists()


def test_tensorboard_gets_the_trace_scalars(tmp_path, demos):
    pytest.importorskip("tensorboardX")
    from tensorboardX.proto import event_pb2

    board = tmp_path / "tb"
    runner.run(config_for(demos), tmp_path / "run", tensorboard=board)
    (events,) = board.glob("events.out.tfevents.*")
    data, tags, offset = events.read_bytes(), set(), 0
    while offset < len(data):  # TFRecord: length (8), its CRC (4), the record, its CRC (4)
        length = int.from_bytes(data[offset:offset + 8], "little")
        event = event_pb2.Event.FromString(data[offset + 12:offset + 12 + length])
        tags |= {value.tag for value in event.summary.value}
        offset += 16 + length
    assert {f"trace/{name}" for name in ("learning_curves", "horizons", "critic_loss")} <= tags


def test_a_task_is_guided_when_any_episode_followed_a_guide():
    guide_index = np.full((3, 4), -1)
    guide_index[1, 3] = 0          # a guide in the task's last episode only
    guide_index[2] = [5, 5, -1, -1]
    assert trace.tasks_guided(guide_index).tolist() == [False, True, True]
    assert trace.tasks_guided(guide_index[:0]).shape == (0,)
