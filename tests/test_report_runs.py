"""The report on real run directories made by the runner during the test run."""
import csv
import io
import math

import pytest

from dgcrl_ref import report, runner
from dgcrl_ref.config import options_for, resolve_config


@pytest.fixture(scope="module")
def run_root(tmp_path_factory, demos):
    root = tmp_path_factory.mktemp("runs")
    for method in ("dgcrl", "naive", "reference", "itr"):
        for seed in (6, 14):
            demos_dir = str(demos / "v3") if method in ("dgcrl", "itr") else None
            config = resolve_config("navigation-v3", method, seed, tasks=3, episodes=3, **options_for(
                method, hidden=(16, 16), batch_size=32, demos=demos_dir))
            runner.run(config, root / method / f"seed_{seed}")
    return root


def test_report_table_on_real_runs(run_root, tmp_path, capsys):
    out = tmp_path / "table.md"
    assert report.main([str(run_root), "--format", "markdown", "--out", str(out), "--reps", "200",
                        "--ft-ceiling", "peak-return"]) == 0
    table = out.read_text()
    for method in ("dgcrl", "naive", "reference", "itr"):
        assert method in table
    assert "navigation-v3" in table
    assert "**" in table  # best value per column in bold
    # Every run shares the session's small networks and demonstration set: said once, and
    # those runs are the env's plain ones, so the comparison table is there.
    assert ("All navigation-v3 runs that take these settings have demos=v3, hidden=16x16, tasks=3, "
            "episodes=3.") in table
    assert "P(dgcrl > method)" in table and "dgcrl [" not in table
    assert (tmp_path / "table_returns.png").is_file() and (tmp_path / "table_returns.pdf").is_file()


def test_report_says_when_the_reference_is_missing(run_root, tmp_path, capsys):
    out = tmp_path / "t.csv"
    assert report.main([str(run_root / "dgcrl"), str(run_root / "naive"), "--format", "csv",
                        "--out", str(out), "--reps", "100"]) == 0
    assert "no reference run" in out.read_text()


def test_every_option_works_on_real_runs(run_root, tmp_path):
    out = tmp_path / "t.csv"
    for options in (["--unit", "task", "--ft-ceiling", "own"],
                    ["--ft-ceiling", "shared", "--forgetting", "last-episode"]):
        assert report.main([str(run_root), "--format", "csv", "--out", str(out), "--reps", "20",
                            "--plot-dir", str(tmp_path / "figs"), *options]) == 0
        rows = list(csv.DictReader(io.StringIO(out.read_text())))
        # Small networks and the session's demonstration set are shared by every run: no variants.
        iqm = [(r["section"], r["method"], r["variant"]) for r in rows if r["section"] == "IQM"]
        assert iqm == [("IQM", m, "") for m in ("dgcrl", "itr", "naive", "reference")]
        numbers = [r[f"{m}{part}"] for r in rows for m in ("ap", "ft", "forgetting")
                   for part in ("", "_lower", "_upper")]
        assert all(math.isfinite(float(v)) for v in numbers if v != "")
