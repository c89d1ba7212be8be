"""results/harvest.py, the script that copies finished runs into results/: what it copies from a
sweep folder and from one run directory (never checkpoints or logs), the rerun command it adds,
and the sources and destinations it refuses."""
import importlib.util
from pathlib import Path

import pytest

from dgcrl_ref.io import load_json
from dgcrl_ref.sweep import cli as sweep_cli
from dgcrl_ref.sweep.index import SweepIndex

from run_dirs import make_curves, write_arrays

SCRIPT = Path(__file__).resolve().parents[1] / "results" / "harvest.py"


@pytest.fixture
def harvest(tmp_path, monkeypatch):
    """The script as a module, with tmp_path/repo standing for the repository's root."""
    spec = importlib.util.spec_from_file_location("harvest", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, "REPOSITORY_ROOT", (tmp_path / "repo").resolve())
    return module


def finished_dgcrl_run(run: Path, settings=None) -> Path:
    """A finished dgcrl run in ``run`` with what the runner leaves beside its results: a
    checkpoint, a log and the grown repository."""
    curves = make_curves("dgcrl", 6)
    write_arrays(run, "navigation-v1", "dgcrl", 6, curves, curves[:, -1], curves[:, -1], settings)
    (run / "checkpoint").mkdir()
    (run / "checkpoint" / "state.json").write_text("{}")
    (run / "run.log").write_text("log\n")
    (run / "repository").mkdir()
    (run / "repository" / "repository.json").write_text("{}")
    return run


def test_one_run_directory_is_copied_with_its_repository_and_a_rerun_command(harvest, tmp_path):
    run = finished_dgcrl_run(tmp_path / "runs" / "seed_6")
    dest = tmp_path / "repo" / "results" / "gate" / "seed_6"
    harvest.harvest(run, dest)
    assert sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file()) == [
        "config.json", "repository/repository.json", "results.npz", "summary.json"]
    assert load_json(dest / "summary.json")["rerun"] == (
        "python -m dgcrl_ref rerun results/gate/seed_6 --out runs/rerun/gate/seed_6")


def test_a_sweep_keeps_the_repository_of_its_main_dgcrl_runs_only(harvest, tmp_path):
    sweep = tmp_path / "sweep"
    assert sweep_cli.main(["--envs", "navigation-v3", "--tasks", "2", "--episodes", "3",
                           "--hidden", "8", "--methods", "naive", "--no-reference", "--seeds", "6",
                           "--out", str(sweep), "--quiet"]) == 0
    main_run = finished_dgcrl_run(sweep / "navigation-v1" / "dgcrl" / "seed_6")
    variant = finished_dgcrl_run(sweep / "navigation-v1" / "dgcrl+reset=actor" / "seed_6",
                                 settings={"reset": "actor"})
    dest = tmp_path / "repo" / "results" / "campaign"
    harvest.harvest(sweep, dest)
    assert (dest / main_run.relative_to(sweep) / "repository" / "repository.json").is_file()
    assert not (dest / variant.relative_to(sweep) / "repository").exists()
    assert not list(dest.rglob("checkpoint")) and not list(dest.rglob("run.log"))
    naive = dest / "navigation-v3" / "naive" / "seed_6"
    assert (naive / "results.npz").is_file()
    assert load_json(naive / "summary.json")["rerun"].startswith(
        "python -m dgcrl_ref rerun results/campaign/navigation-v3/naive/seed_6 ")
    assert SweepIndex.load(dest).counts()["done"] == 1


def test_unfinished_runs_other_folders_and_destinations_outside_the_repository_are_refused(
        harvest, tmp_path, capsys):
    run = finished_dgcrl_run(tmp_path / "runs" / "seed_6")
    with pytest.raises(harvest.HarvestError, match="outside the repository"):
        harvest.harvest(run, tmp_path / "elsewhere")
    (run / "summary.json").unlink()
    with pytest.raises(harvest.HarvestError, match="unfinished run"):
        harvest.harvest(run, tmp_path / "repo" / "results" / "x")
    assert harvest.main([str(tmp_path), str(tmp_path / "repo" / "results" / "x")]) == 2
    assert "neither a sweep folder" in capsys.readouterr().err
    assert not (tmp_path / "repo" / "results" / "x").exists()
    assert harvest.main([str(run)]) == 2
