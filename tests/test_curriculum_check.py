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
