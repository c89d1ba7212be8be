"""Bad input for ``dgcrl_ref report``: one line on stderr, exit code 2, nothing written."""
import json
import zipfile

import numpy as np
import pytest
from run_dirs import write_arrays, write_run

from dgcrl_ref import report
from dgcrl_ref.report import cli

PREFIX = "python -m dgcrl_ref report: error: "


def refused(capsys, *args):
    """Run the report and return its one stderr line, checking the error contract."""
    code = report.main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == "" and err.startswith(PREFIX) and err.count("\n") == 1, err
    for leak in ("Traceback", "allow_pickle", "invalid _", "_integer", "ArgumentTypeError"):
        assert leak not in err
    return err


@pytest.fixture
def run_dir(tmp_path):
    return write_run(tmp_path / "runs", "navigation-v1", "dgcrl", 6)


# ----------------------------------------------------------------- paths


def test_no_run_directories(tmp_path, capsys):
    assert "no run directories" in refused(capsys, tmp_path)


def test_missing_path(tmp_path, capsys):
    assert f"{tmp_path / 'nope'}: no such directory" in refused(capsys, tmp_path / "nope")


def test_a_file_is_not_a_run_directory(run_dir, capsys):
    err = refused(capsys, run_dir / "config.json")
    assert "config.json: is a file, not a directory" in err


# ----------------------------------------------------------------- results.npz


def test_non_zip_results(run_dir, capsys):
    (run_dir / "results.npz").write_bytes(b"not a zip file")
    err = refused(capsys, run_dir)
    assert f"{run_dir / 'results.npz'}: not an .npz array file (it is not a zip archive)" in err


def test_truncated_results(run_dir, capsys):
    data = (run_dir / "results.npz").read_bytes()
    (run_dir / "results.npz").write_bytes(data[: len(data) // 2])
    assert "results.npz: damaged or truncated .npz array file" in refused(capsys, run_dir)


def test_corrupt_member_of_results(run_dir, capsys):
    # A valid zip directory whose member's bytes do not match its CRC.
    path = run_dir / "results.npz"
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED) as archive:
        archive.writestr("p_final.npy", b"\x93NUMPY" + b"\x00" * 100)
    assert "results.npz: damaged" in refused(capsys, run_dir)


def test_object_arrays_are_refused_without_numpy_hints(run_dir, capsys):
    # An .npz holding a pickled object array, made here as the hostile input it stands for.
    np.savez(run_dir / "results.npz", learning_curves=np.array([None, 1], dtype=object),
             p_end_of_task=np.zeros(1), p_final=np.zeros(1))
    assert "holds an object array" in refused(capsys, run_dir)


def test_unreadable_results(run_dir, capsys):
    (run_dir / "results.npz").unlink()
    (run_dir / "results.npz").symlink_to(run_dir / "gone.npz")  # listed, but cannot be opened
    assert "results.npz: cannot be read (No such file or directory)" in refused(capsys, run_dir)


def test_nan_results(run_dir, capsys):
    write_arrays(run_dir, "navigation-v1", "dgcrl", 6, np.full((2, 3), np.nan), np.zeros(2), np.zeros(2))
    assert "learning_curves contains NaN or inf" in refused(capsys, run_dir)


def test_text_results(run_dir, capsys):
    write_arrays(run_dir, "navigation-v1", "dgcrl", 6, np.array([["a", "b"]]), np.zeros(1), np.zeros(1))
    assert "learning_curves must hold real numbers" in refused(capsys, run_dir)


def test_missing_arrays(run_dir, capsys):
    np.savez(run_dir / "results.npz", learning_curves=np.zeros((2, 3)))
    assert "missing p_end_of_task, p_final" in refused(capsys, run_dir)


# ----------------------------------------------------------------- config.json


def test_corrupt_config(run_dir, capsys):
    (run_dir / "config.json").write_text("{not json")
    assert "config.json: not valid JSON" in refused(capsys, run_dir)


@pytest.mark.parametrize("config, message", [
    ({"env": "navigation-v1"}, "missing method, seed"),
    ([1, 2], "expected a JSON object, got list"),
    ({"env": 3, "method": "dgcrl", "seed": 6}, "env must be a non-empty string, got 3"),
    ({"env": "navigation-v1", "method": "", "seed": 6}, "method must be a non-empty string"),
    ({"env": "navigation-v1", "method": "dgcrl", "seed": "6"}, "seed must be an integer, got '6'"),
    ({"env": "navigation-v1", "method": "dgcrl", "seed": True}, "seed must be an integer, got True"),
    ({"env": "navigation-v1", "method": "dgcrl", "seed": 6.5}, "seed must be an integer, got 6.5"),
])
def test_config_of_wrong_types(run_dir, capsys, config, message):
    (run_dir / "config.json").write_text(json.dumps(config))
    err = refused(capsys, run_dir)
    assert "config.json: " in err and message in err


def test_duplicate_runs(tmp_path, capsys):
    write_run(tmp_path / "a", "navigation-v1", "dgcrl", 6)
    write_run(tmp_path / "b", "navigation-v1", "dgcrl", 6)
    assert "two runs of env=navigation-v1 method=dgcrl seed=6" in refused(capsys, tmp_path)


def test_unit_task_needs_equal_task_counts(tmp_path, capsys):
    """Runs whose config.json names no task count (hand-made) and hold different counts."""
    write_run(tmp_path, "navigation-v1", "dgcrl", 6, tasks=4, settings={"tasks": None})
    write_run(tmp_path, "navigation-v1", "dgcrl", 14, tasks=3, settings={"tasks": None})
    err = refused(capsys, tmp_path, "--unit", "task")
    assert "navigation-v1/dgcrl AP: runs have different numbers of tasks; use --unit run" in err
    assert report.main([str(tmp_path), "--reps", "10"]) == 0  # --unit run averages each run


# ----------------------------------------------------------------- options


@pytest.mark.parametrize("args, message", [
    (["--reps", "0"], "argument --reps: '0' is not a positive integer"),
    (["--reps", "many"], "argument --reps: 'many' is not a positive integer"),
    (["--seed", "-1"], "argument --seed: '-1' is not a seed (a non-negative integer)"),
    (["--seed", "1.5"], "argument --seed: '1.5' is not a seed (a non-negative integer)"),
    (["--format", "html"], "argument --format: invalid choice: 'html'"),
    (["--ft-ceiling", "largest-area"], "argument --ft-ceiling: invalid choice: 'largest-area'"),
    (["--forgetting", "first"], "argument --forgetting: invalid choice"),
])
def test_bad_options(run_dir, capsys, args, message):
    code = report.main([str(run_dir), *args])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith(PREFIX) and err.count("\n") == 1
    assert message in err and "invalid _" not in err and "usage:" not in err


def test_reps_too_large_for_the_machine(run_dir, capsys):
    # 1e15 replicates x 8 bytes is 7.1 PiB, more than any machine this runs on.
    err = refused(capsys, run_dir, "--reps", str(10**15))
    assert "--reps 1000000000000000: the bootstrap would need about 7.11 PiB" in err


def test_reps_refused_from_the_score_sizes(tmp_path, capsys, monkeypatch):
    for seed in (6, 14):
        write_run(tmp_path, "navigation-v1", "dgcrl", seed, tasks=4)
    monkeypatch.setattr(cli.provenance, "physical_memory", lambda: 2**20)  # 1 MiB: the limit is 512 KiB
    # unit task: 2 seeds x 4 tasks = 8 scores; 10000 reps x 8 x 8 bytes = 640000 > 524288.
    err = refused(capsys, tmp_path, "--reps", "10000", "--unit", "task")
    assert "about 625 KiB (10000 replicates x 8 scores x 8 bytes)" in err
    assert report.main([str(tmp_path), "--reps", "10000"]) == 0  # unit run: 2 scores


def test_out_is_a_directory(run_dir, tmp_path, capsys):
    err = refused(capsys, run_dir, "--out", tmp_path)
    assert f"--out {tmp_path}: is a directory; give a file name" in err


def test_out_below_a_file(run_dir, capsys):
    target = run_dir / "config.json" / "table.md"
    err = refused(capsys, run_dir, "--out", target)
    assert f"--out {target}: cannot be created, {run_dir / 'config.json'} is a file" in err


def test_plot_dir_is_a_file(run_dir, capsys):
    err = refused(capsys, run_dir, "--plot-dir", run_dir / "config.json")
    assert "--plot-dir" in err and "exists and is not a directory" in err


def test_out_without_write_permission(run_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli.os, "access", lambda path, mode: False)  # root may write anywhere
    err = refused(capsys, run_dir, "--out", tmp_path / "new" / "t.md")
    assert f"--out {tmp_path / 'new' / 't.md'}: cannot be written, no write permission in {tmp_path}" in err


# ----------------------------------------------------------------- interruption and late failures


def test_ctrl_c_exits_130_with_one_line(run_dir, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_report", interrupted)
    assert report.main([str(run_dir)]) == 130
    assert capsys.readouterr().err.strip() == "python -m dgcrl_ref report: interrupted"


def test_a_failed_write_says_what_happened(run_dir, tmp_path, capsys, monkeypatch):
    def full(path, data):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(cli, "save_bytes", full)
    assert report.main([str(run_dir), "--reps", "10", "--out", str(tmp_path / "t.md")]) == 2
    err = capsys.readouterr().err
    assert err == f"{PREFIX}{tmp_path / 't.md'}: No space left on device (the disk is full or a file-size limit was reached)\n"
