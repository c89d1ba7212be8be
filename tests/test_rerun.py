"""Runs name their inputs portably: config.json's demos relative to the run, the demonstrations'
content hash, and ``python -m dgcrl_ref rerun`` that runs a stored configuration again."""
import json
import shlex
import shutil
from pathlib import Path

import numpy as np
import pytest

from dgcrl_ref import cli, runner
from dgcrl_ref.config import RunConfig, portable_path
from dgcrl_ref.io import load_json, load_npz
from dgcrl_ref.repository import Repository
from test_runner import tiny_config

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "results" / "navigation-v3" / "campaign" / "nav3-main" / "navigation-v3"


#: Trace fields added on 2026-12-19 (the released code's loop): a committed run made before
#: lacks them, and its rerun holds them at their fill values.
NEWER_FIELDS = {"tests", "passes", "additions", "repeats", "test_returns"}


def same_results(a: Path, b: Path) -> bool:
    ra, rb = load_npz(a / "results.npz"), load_npz(b / "results.npz")
    return (ra.keys() <= rb.keys() and rb.keys() - ra.keys() <= NEWER_FIELDS
            and all(np.array_equal(ra[k], rb[k], equal_nan=True) for k in ra))


def test_portable_path_is_relative_within_one_tree_and_absolute_across_trees(tmp_path):
    run_dir = tmp_path / "sweep" / "env" / "etr" / "seed_6"
    assert portable_path(tmp_path / "sweep" / "env" / "dgcrl" / "seed_6", run_dir) == "../../dgcrl/seed_6"
    assert portable_path("/", run_dir) == "/"


def test_config_json_names_the_replayed_run_relative_to_itself_and_hashes_its_demos(tmp_path, demos):
    sweep = tmp_path / "sweep"
    runner.run(tiny_config(demos_dir=str(demos / "v3")), sweep / "dgcrl")
    runner.run(tiny_config(method="etr", demos_dir=str(sweep / "dgcrl")), sweep / "etr")
    stored = load_json(sweep / "etr" / "config.json")
    assert stored["demos"] == "../dgcrl"
    assert stored["demos_sha256"] == Repository.load(sweep / "dgcrl" / "repository").content_sha256()
    moved = tmp_path / "elsewhere"
    shutil.move(sweep, moved)  # as a commit or a copy to another machine moves it
    config = RunConfig.from_json(load_json(moved / "etr" / "config.json"), moved / "etr")
    assert config.demos == str((moved / "dgcrl").resolve())


def test_rerun_of_a_moved_run_gives_its_results_bit_for_bit(tmp_path, demos):
    sweep = tmp_path / "sweep"
    runner.run(tiny_config(method="itr", demos_dir=str(demos / "v3")), sweep / "itr")
    shutil.move(sweep, tmp_path / "moved")
    assert cli.main(["rerun", str(tmp_path / "moved" / "itr"), "--out", str(tmp_path / "again"),
                     "--quiet"]) == 0
    assert same_results(tmp_path / "moved" / "itr", tmp_path / "again")


def test_rerun_refuses_demonstrations_that_changed(tmp_path, demos, capsys):
    shutil.copytree(demos / "v3", tmp_path / "set")
    runner.run(tiny_config(method="itr", demos_dir=str(tmp_path / "set")), tmp_path / "itr")
    repo = Repository.load(tmp_path / "set")
    shutil.rmtree(tmp_path / "set")
    repo.subsample(0.5, np.random.default_rng(0)).save(tmp_path / "set")
    assert cli.main(["rerun", str(tmp_path / "itr"), "--out", str(tmp_path / "again")]) == 2
    assert "not the ones the run started from" in capsys.readouterr().err
    assert not (tmp_path / "again").exists()


def test_resume_refuses_demonstrations_that_changed(tmp_path, demos):
    shutil.copytree(demos / "v3", tmp_path / "set")
    config = tiny_config(method="itr", demos_dir=str(tmp_path / "set"))
    runner.run(config, tmp_path / "itr")
    (tmp_path / "itr" / "summary.json").unlink()  # as if stopped in its final evaluation
    repo = Repository.load(tmp_path / "set")
    shutil.rmtree(tmp_path / "set")
    repo.subsample(0.5, np.random.default_rng(0)).save(tmp_path / "set")
    with pytest.raises(runner.RunError, match="starting repository changed"):
        runner.run(config, tmp_path / "itr", resume=True)


def test_rerun_of_a_directory_without_a_run_is_refused(tmp_path, capsys):
    assert cli.main(["rerun", str(tmp_path), "--out", str(tmp_path / "x")]) == 2
    assert "not a run directory" in capsys.readouterr().err


@pytest.mark.parametrize("method", ["itr", "etr"])
def test_a_committed_run_reruns_from_a_clone_with_its_recorded_command(tmp_path, monkeypatch, method):
    """The committed campaign's seed-6 itr and etr runs, rerun with the command their
    summary.json records, from the repository's root: the same results.npz, bit for bit (no
    learner, so no BLAS kernel is involved)."""
    committed = COMMITTED / method / "seed_6"
    if not committed.is_dir():
        pytest.skip("the committed campaign is not in this checkout")
    command = shlex.split(load_json(committed / "summary.json")["rerun"])
    assert command[:4] == ["python", "-m", "dgcrl_ref", "rerun"]
    command[command.index("--out") + 1] = str(tmp_path / "again")
    monkeypatch.chdir(ROOT)
    assert cli.main([*command[3:], "--quiet"]) == 0
    assert same_results(committed, tmp_path / "again")
    assert json.loads((committed / "config.json").read_text())["demos_sha256"]
