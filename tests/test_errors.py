"""The error contract (dgcrl_ref.errors): every bad input gets one line and exit code 2, before
any work; nothing internal (function names, NumPy's pickle hints, tracebacks) reaches the user."""
import json

import numpy as np
import pytest

from dgcrl_ref import cli, crosscheck, errors, initial_demos
from dgcrl_ref.bench import main as bench_main
from dgcrl_ref.io import save_npz
from dgcrl_ref.repository import Repository

FORBIDDEN = ("Traceback", "allow_pickle", "_positive_int", "invalid int value", "invalid seed value")


def call(capsys, main, *args):
    """Exit code and stderr of a command's main; argparse's refusals exit through SystemExit."""
    try:
        code = main([str(a) for a in args])
    except SystemExit as exit_info:
        code = exit_info.code
    return code, capsys.readouterr().err


def assert_refused(capsys, main, *args, message, out=None):
    code, err = call(capsys, main, *args)
    assert code == errors.EXIT_USAGE, err
    assert message in err
    assert len(err.strip().splitlines()) == 1, err
    assert not any(word in err for word in FORBIDDEN), err
    if out is not None:
        assert not out.exists() or not any(out.rglob("*"))


def run_args(tmp_path, *args):
    return ["navigation-v3", *args, "--out", tmp_path / "out", "--quiet"]


@pytest.mark.parametrize("args,message", [
    (["--seeds", "6", "-1"], "'-1' is not a seed"),
    (["--seeds", "six"], "'six' is not a seed"),
    (["--hidden", "abc"], "'abc' is not a positive integer"),
    (["--hidden", "0"], "'0' is not a positive integer"),
    (["--episodes", "1e3"], "'1e3' is not a positive integer"),
    (["--hidden", "200000", "200000"], "would need about"),
    (["--episodes", "100000000000"], "would need about"),
    (["--device", "cuda"], "computes on the CPU only"),
    (["--backend", "torch", "--device", "not-a-device"], "is not a torch device"),
    (["--method", "naive", "--demos", "0.2"], "does not apply to --method naive"),
    (["--method", "reference", "--beta", "fixed"], "--beta does not apply to --method reference"),
    (["--method", "itr", "--hidden", "8"], "--hidden does not apply to --method itr"),
    (["--method", "itr", "--noise", "schedule"], "--noise does not apply"),
    (["--method", "naive", "--reset", "actor"], "--reset does not apply"),
    (["--resume"], "nothing to resume"),
])
def test_bad_run_arguments(capsys, tmp_path, args, message):
    assert_refused(capsys, cli.main, *run_args(tmp_path, *args), message=message, out=tmp_path / "out")


def test_cuda_that_is_not_there(capsys, tmp_path):
    torch = pytest.importorskip("torch")
    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA")
    assert_refused(capsys, cli.main, *run_args(tmp_path, "--backend", "torch", "--device", "cuda"),
                   message="CUDA is not available")


def test_etr_takes_a_directory_not_a_fraction(capsys, tmp_path):
    assert_refused(capsys, cli.main, *run_args(tmp_path, "--method", "etr", "--demos", "0.5"),
                   message="--demos (a fraction) does not apply to --method etr")


# --------------------------------------------------------------------------- --demos files


def demo_repo(tmp_path, act_dim=2, horizon=100, actions=None):
    repo = Repository(act_dim, horizon)
    repo.add(np.full((5, act_dim), 0.05) if actions is None else actions, "initial", 0, 0, -1.0)
    path = tmp_path / "repo"
    repo.save(path)
    return path


def _truncate(path):
    data = (path / "demonstrations.npz").read_bytes()
    (path / "demonstrations.npz").write_bytes(data[: len(data) // 2])


def _not_a_zip(path):
    (path / "demonstrations.npz").write_text("these are not arrays")


def _object_array(path):
    np.savez(path / "demonstrations.npz", actions=np.array([{"a": 1}], dtype=object))


def _json_types(path):
    meta = json.loads((path / "repository.json").read_text())
    meta["count"] = "one"
    (path / "repository.json").write_text(json.dumps(meta))


def _wrong_shape(path):
    arrays = dict(np.load(path / "demonstrations.npz"))
    arrays["actions"] = arrays["actions"][:, :50]
    save_npz(path / "demonstrations.npz", arrays)


def _nan_actions(path):
    arrays = dict(np.load(path / "demonstrations.npz"))
    arrays["actions"][0, 2, 1] = np.nan
    save_npz(path / "demonstrations.npz", arrays)


def _bad_lengths(path):
    arrays = dict(np.load(path / "demonstrations.npz"))
    arrays["lengths"][0] = -1
    save_npz(path / "demonstrations.npz", arrays)


@pytest.mark.parametrize("damage,message", [
    (_truncate, "damaged or truncated .npz"),
    (_not_a_zip, "not an .npz array file"),
    (_object_array, "holds an object array"),
    (_json_types, "'count' must be a non-negative integer"),
    (_wrong_shape, "array 'actions' has"),
    (_nan_actions, "must be finite"),
    (_bad_lengths, "lengths must lie in [1, 100]"),
])
def test_damaged_demonstration_files(capsys, tmp_path, damage, message):
    path = demo_repo(tmp_path)
    damage(path)
    assert_refused(capsys, cli.main, *run_args(tmp_path, "--demos", path), message=message,
                   out=tmp_path / "out")


def test_damaged_file_is_named(capsys, tmp_path):
    path = demo_repo(tmp_path)
    _not_a_zip(path)
    code, err = call(capsys, cli.main, *run_args(tmp_path, "--demos", path))
    assert code == 2 and str(path / "demonstrations.npz") in err


@pytest.mark.parametrize("make,message", [
    (lambda p: p.mkdir(), "repository.json: missing"),
    (lambda p: p.write_text("x"), "not a directory"),
])
def test_demos_that_are_no_repository(capsys, tmp_path, make, message):
    make(tmp_path / "thing")
    assert_refused(capsys, cli.main, *run_args(tmp_path, "--demos", tmp_path / "thing"), message=message)


def test_demos_of_another_action_space(capsys, tmp_path):
    path = demo_repo(tmp_path, act_dim=3)
    assert_refused(capsys, cli.main, *run_args(tmp_path, "--demos", path), message="needs 2 and 100")


def test_demos_outside_the_action_box(capsys, tmp_path):
    path = demo_repo(tmp_path, actions=np.full((5, 2), 0.9))  # MuJoCo-sized actions, navigation box
    assert_refused(capsys, cli.main, *run_args(tmp_path, "--demos", path), message="action box")


# --------------------------------------------------------------------------- --out


def test_out_is_a_file(capsys, tmp_path):
    (tmp_path / "file").write_text("x")
    assert_refused(capsys, cli.main, "navigation-v3", "--out", tmp_path / "file", message="is a file")


def test_out_cannot_be_written(capsys):
    # /proc refuses new files even to root (a chmod-ed folder would not stop root).
    assert_refused(capsys, cli.main, "navigation-v3", "--out", "/proc/dgcrl_runs", message="cannot be written")


def test_quick_runs_have_their_own_default_folder():
    quick = cli.run_parser().parse_args(["navigation-v3", "--quick"])
    full = cli.run_parser().parse_args(["navigation-v3"])
    assert cli.default_out(quick) != cli.default_out(full)
    assert cli.default_out(quick).parts[:2] == ("runs", "quick")


def test_the_help_names_the_default_initial_set_that_single_runs_use():
    help_text = " ".join(cli.run_parser().format_help().split())
    assert "initial repository (default: the set named 'default' shipped with the package)" in help_text
    assert cli._configs(cli.run_parser().parse_args(["navigation-v3", "--hidden", "8"]))[0].demos is None


# --------------------------------------------------------------------------- the other commands


@pytest.mark.parametrize("args,message", [
    (["navigation-v3", "--seed", "-3"], "'-3' is not a seed"),
    (["navigation-v3", "--episodes", "0"], "'0' is not a positive integer"),
    (["navigation-v3", "--backend", "jax"], "unknown backend 'jax'"),
    (["navigation-v3", "--out", "/proc/demos"], "cannot be written"),
])
def test_build_demos_bad_input(capsys, args, message):
    assert_refused(capsys, initial_demos.main, *args, message=message)


@pytest.mark.parametrize("main,args", [
    (initial_demos.main, ["navigation-v3", "--tasks", "1000000000", "--out", "{out}"]),
    (initial_demos.main, ["navigation-v3", "--episodes", "1000000000", "--out", "{out}"]),
    (crosscheck.main, ["record", "{out}/x.npz", "--updates", "1000000000"]),
    (crosscheck.main, ["record", "{out}/x.npz", "--hidden", "1000000", "1000000"]),
    (bench_main, ["td3", "--hidden", "1000000", "1000000"]),
    (bench_main, ["td3", "--batch", "10000000000"]),
])
def test_budgets_too_large_for_memory_are_refused_before_any_work(capsys, tmp_path, main, args):
    out = tmp_path / "out"
    assert_refused(capsys, main, *(a.format(out=out) for a in args), message="would need about",
                   out=out)


def test_build_demos_never_overwrites(capsys, tmp_path):
    (tmp_path / "set").mkdir()
    (tmp_path / "set" / "keep").write_text("x")
    assert_refused(capsys, initial_demos.main, "navigation-v1", "--out", tmp_path / "set",
                   message="already holds files")
    assert (tmp_path / "set" / "keep").read_text() == "x"


@pytest.mark.parametrize("args,message", [
    (["replay", "/no/such/stream.npz"], "no such file"),
    (["record", "x.npz", "--updates", "0"], "'0' is not a positive integer"),
    (["record", "/proc/x.npz"], "cannot be written"),
    (["replay", "--backend", "jax", "{stream}"], "unknown backend"),
])
def test_crosscheck_bad_input(capsys, tmp_path, args, message):
    stream = tmp_path / "stream.npz"
    if any("{stream}" in a for a in args):
        crosscheck.record(stream, updates=1, batch_size=2, hidden=(4,))
    assert_refused(capsys, crosscheck.main, *(a.format(stream=stream) for a in args), message=message)


def test_crosscheck_replay_of_a_foreign_file(capsys, tmp_path):
    save_npz(tmp_path / "other.npz", {"x": np.zeros(3)})
    assert_refused(capsys, crosscheck.main, "replay", tmp_path / "other.npz", message="not a usable cross-check stream")


@pytest.mark.parametrize("args,message", [
    (["td3", "--threads", "0"], "'0' is not a positive integer"),
    (["td3", "--seconds", "-1"], "'-1' is not a positive number"),
    (["td3", "--preset", "mars"], "invalid choice"),
    (["sweep", "--threads", "1"], "unrecognized arguments: --threads 1"),
    (["sweep", "--hidden", "8"], "unrecognized arguments: --hidden 8"),
])
def test_bench_bad_input(capsys, args, message):
    assert_refused(capsys, bench_main, *args, message=message)
