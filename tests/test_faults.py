"""Faults: Ctrl-C, a full disk and damaged checkpoints lose nothing and are never silently wrong."""
import hashlib
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from dgcrl_ref import cli, errors, initial_demos, runner
from dgcrl_ref.config import resolve_config
from dgcrl_ref.io import load_npz, save_json, save_npz
from dgcrl_ref.progress import Progress


def args_for(out, demos):
    return ["navigation-v3", "--demos", str(demos / "v3"), "--tasks", "3", "--episodes", "2",
            "--hidden", "8", "--out", str(out), "--quiet"]


def interrupt_after(monkeypatch, checkpoints: int, exception=KeyboardInterrupt):
    """Make the run raise ``exception`` right after its ``checkpoints``-th checkpoint."""
    original, calls = runner._Run.save_checkpoint, []

    def save_then_stop(self):
        original(self)
        calls.append(1)
        if len(calls) == checkpoints:
            raise exception

    monkeypatch.setattr(runner._Run, "save_checkpoint", save_then_stop)
    return original


@pytest.fixture(scope="module")
def finished(tmp_path_factory, demos):
    out = tmp_path_factory.mktemp("whole") / "out"
    assert cli.main(args_for(out, demos)) == 0
    return out / "seed_6"


def test_ctrl_c_says_where_and_how_to_resume(monkeypatch, capsys, tmp_path, demos, finished):
    out = tmp_path / "out"
    original = interrupt_after(monkeypatch, 2)
    assert cli.main(args_for(out, demos)) == errors.EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "stopped in task 3/3" in err and "checkpoint after task 2" in err
    resume = err.split("Resume with: ")[1].strip()
    assert resume.endswith("--resume")
    monkeypatch.setattr(runner._Run, "save_checkpoint", original)
    assert cli.main(resume.split()[3:]) == 0  # the printed command, less "python -m dgcrl_ref"
    whole, cut = load_npz(finished / "results.npz"), load_npz(out / "seed_6" / "results.npz")
    for key in whole:
        np.testing.assert_array_equal(whole[key], cut[key], err_msg=key)


def test_ctrl_c_in_a_task_says_how_many_episodes_are_lost(monkeypatch, capsys, tmp_path, demos):
    original, logged = runner.EpisodeLog.episode, []

    def log_then_stop(self, task, episode, row):  # Ctrl-C after episode 1 of task 3
        original(self, task, episode, row)
        logged.append(1)
        if len(logged) == 5:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner.EpisodeLog, "episode", log_then_stop)
    assert cli.main(args_for(tmp_path / "out", demos)) == errors.EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "stopped in task 3/3 with 1 of its 2 episodes done, which are lost" in err
    assert "checkpoint after task 2" in err and "a resume restarts at task 3, episode 1" in err


def test_a_stop_in_the_final_evaluation_loses_no_task(tmp_path):
    config = resolve_config("navigation-v3", tasks=3, episodes=2, hidden=(8,))
    save_json(tmp_path / "checkpoint" / "latest.json", {"tasks_done": 3})
    message = cli._stopped(config, tmp_path, "interrupted")
    assert "stopped in its final evaluation" in message and "redoes only the evaluation" in message


def test_a_real_sigint(tmp_path, demos):
    out = tmp_path / "out"
    args = args_for(out, demos)
    args[args.index("3")] = "50"  # long enough to be interrupted
    # SIGINT at its default in the child, however the suite was started: a shell starts a
    # background job with SIGINT ignored, the ignored disposition survives exec, and Python then
    # installs no KeyboardInterrupt handler, so the run would go on to the end and exit 0.
    proc = subprocess.Popen([sys.executable, "-m", "dgcrl_ref", *args], stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    latest = out / "seed_6" / "checkpoint" / "latest.json"
    deadline = time.monotonic() + 120
    while not latest.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    err = proc.communicate(timeout=120)[1]
    assert proc.returncode == errors.EXIT_INTERRUPTED, err
    assert "Traceback" not in err and "--resume" in err and "interrupted" in err
    assert not list(out.rglob("*.tmp")) and not list(out.rglob(".*partial"))


def test_full_disk(tmp_path, demos):
    """A file-size limit makes the first big checkpoint file fail to write, as a full disk does."""
    limit = 16 * 1024

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    out = tmp_path / "out"
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    done = subprocess.run([sys.executable, "-m", "dgcrl_ref", *args_for(out, demos)], env=env,
                          preexec_fn=small_files, capture_output=True, text=True, timeout=300)
    assert done.returncode == errors.EXIT_USAGE, done.stderr
    assert "File too large" in done.stderr and "file-size limit" in done.stderr
    assert "Traceback" not in done.stderr and "--resume" in done.stderr
    assert not list(out.rglob("*.tmp")) and not list(out.rglob(".*partial"))


# --------------------------------------------------------------------------- damaged checkpoints


@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory, demos):
    """A run stopped after task 2 of 3 by an unexpected exception (a bug: exit code 1)."""
    out = tmp_path_factory.mktemp("stopped") / "out"
    with pytest.MonkeyPatch.context() as monkeypatch:
        interrupt_after(monkeypatch, 2, exception=RuntimeError)
        assert cli.main(args_for(out, demos)) == errors.EXIT_BUG
    return out


@pytest.fixture
def cut_run(stopped_run, tmp_path, demos):
    """A fresh copy of the stopped run: its folder and the arguments that resume it."""
    out = tmp_path / "out"
    shutil.copytree(stopped_run, out)
    return out / "seed_6", args_for(out, demos) + ["--resume"]


def _edit_latest(run_dir, **changes):
    path = run_dir / "checkpoint" / "latest.json"
    save_json(path, {**json.loads(path.read_text()), **changes})


def _rehash(run_dir, name):
    """Record the current SHA-256 of a file changed on purpose: only the content checks remain."""
    latest = json.loads((run_dir / "checkpoint" / "latest.json").read_text())
    data = (run_dir / "checkpoint" / latest["folder"] / name).read_bytes()
    latest["files"][name] = hashlib.sha256(data).hexdigest()
    save_json(run_dir / "checkpoint" / "latest.json", latest)


def _folder(run_dir):
    return run_dir / "checkpoint" / "task-2"


def truncate(run_dir):
    path = _folder(run_dir) / "arrays.npz"
    path.write_bytes(path.read_bytes()[:100])


def flip(run_dir):
    path = _folder(run_dir) / "learner.npz"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def delete_buffer(run_dir):
    (_folder(run_dir) / "buffer.npz").unlink()


def delete_repository(run_dir):
    shutil.rmtree(_folder(run_dir) / "repository")


def extra_rows(run_dir):
    path = _folder(run_dir) / "arrays.npz"
    arrays = load_npz(path)
    arrays["learning_curves"] = np.vstack([arrays["learning_curves"], np.zeros((1, 2))])
    save_npz(path, arrays)
    _rehash(run_dir, "arrays.npz")


def bad_rng_state(run_dir):
    path = _folder(run_dir) / "state.json"
    state = json.loads(path.read_text())
    state["batch_rng"] = {"bit_generator": "MT19937"}
    save_json(path, state)
    _rehash(run_dir, "state.json")


def wrong_learner_shapes(run_dir):
    path = _folder(run_dir) / "learner.npz"
    state = load_npz(path)
    state["actor.0.weight"] = np.zeros((3, 3))
    save_npz(path, state)
    _rehash(run_dir, "learner.npz")


@pytest.mark.parametrize("damage,message", [
    (truncate, "arrays.npz: damaged"),
    (flip, "learner.npz: damaged"),
    (delete_buffer, "buffer.npz: missing"),
    (delete_repository, "repository/demonstrations.npz: missing"),
    (lambda d: _edit_latest(d, tasks_done=-1), "tasks_done must be an integer in 1..3, got -1"),
    (lambda d: _edit_latest(d, tasks_done=7), "tasks_done must be an integer in 1..3, got 7"),
    (lambda d: _edit_latest(d, tasks_done="2"), "tasks_done must be an integer"),
    (lambda d: _edit_latest(d, folder="../../elsewhere"), "folder must be 'task-2'"),
    (lambda d: _edit_latest(d, folder="task-1"), "folder must be 'task-2'"),
    (lambda d: _edit_latest(d, files={}), "lists files []"),
    (lambda d: (d / "checkpoint" / "latest.json").write_text("{"), "latest.json: unreadable"),
    (extra_rows, "learning_curves has float64 (4, 2), expected (3, 2)"),
    (bad_rng_state, "damaged random-generator state"),
    (wrong_learner_shapes, "actor.0.weight"),
])
def test_damaged_checkpoint_is_refused(capsys, cut_run, damage, message):
    run_dir, resume_args = cut_run
    damage(run_dir)
    capsys.readouterr()
    code = cli.main(resume_args)
    err = capsys.readouterr().err
    assert code == errors.EXIT_USAGE, err
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (run_dir / "summary.json").exists()


def test_undamaged_checkpoint_resumes(cut_run, finished):
    run_dir, resume_args = cut_run
    assert cli.main(resume_args) == 0
    whole, cut = load_npz(finished / "results.npz"), load_npz(run_dir / "results.npz")
    for key in whole:
        np.testing.assert_array_equal(whole[key], cut[key], err_msg=key)


# --------------------------------------------------------------------------- build-demos and progress


def _tree_digest(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_build_demos_leaves_the_shipped_set_alone(monkeypatch, tmp_path):
    shipped = initial_demos.shipped_demos_dir("navigation-v1")
    before = _tree_digest(shipped)
    monkeypatch.chdir(tmp_path)
    assert initial_demos.main(["navigation-v1", "--tasks", "1", "--episodes", "1", "--quiet"]) == 0
    assert (tmp_path / "demos" / "navigation-v1" / "repository.json").is_file()
    assert _tree_digest(shipped) == before


def test_overwrite_shipped_is_explicit(monkeypatch, tmp_path):
    monkeypatch.setattr(initial_demos, "shipped_demos_dir", lambda env, name: tmp_path / name / env)
    assert initial_demos.main(["navigation-v1", "--tasks", "1", "--episodes", "1", "--quiet",
                               "--overwrite-shipped"]) == 0
    meta = json.loads((tmp_path / "default" / "navigation-v1" / "repository.json").read_text())
    assert meta["provenance"]["command"].endswith("--overwrite-shipped")
    assert meta["provenance"]["versions"]["numpy"] == np.__version__


class FakeTTY:
    def __init__(self):
        self.text = ""

    def isatty(self):
        return True

    def write(self, text):
        self.text += text

    def flush(self):
        pass


def test_progress_after_a_resume_counts_from_the_run_start(monkeypatch):
    clock = iter([0.0, 10.0])
    monkeypatch.setattr(time, "monotonic", lambda: next(clock))
    stream = FakeTTY()
    progress = Progress(100, stream=stream)
    progress.skip(60)  # 60 of 100 episodes were done before the resume
    progress.episode(6, 6, 10, 9, 10, 0, -1.0)  # one episode in 10 s: 39 left at 10 s each
    assert "61.0%" in stream.text and "ETA 0:06:30" in stream.text
