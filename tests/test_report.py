"""``dgcrl_ref report`` on synthetic run directories: tables, units, options, comparisons."""
import csv
import io
import sys

import numpy as np
import pytest
from run_dirs import SEEDS, make_curves, write_run

from dgcrl_ref import metrics, report, stats
from dgcrl_ref.report.cells import Cell
from dgcrl_ref.report.text import cell_text, decimals


@pytest.fixture(scope="module")
def runs_root(tmp_path_factory):
    """navigation-v1: dgcrl, itr, naive, reference; navigation-v3: dgcrl and naive only."""
    root = tmp_path_factory.mktemp("runs")
    for seed in SEEDS:
        write_run(root, "navigation-v1", "dgcrl", seed, forgetting=-0.5)
        write_run(root, "navigation-v1", "itr", seed, forgetting=-0.6 - seed / 1000)
        write_run(root, "navigation-v1", "naive", seed, forgetting=3.0)
        write_run(root, "navigation-v1", "reference", seed, forgetting=1.0)
        write_run(root, "navigation-v3", "dgcrl", seed)
        write_run(root, "navigation-v3", "naive", seed, forgetting=2.0)
    return root


def run_report(tmp_path, *args, reps=200):
    out = tmp_path / "table.txt"
    code = report.main([*map(str, args), "--reps", str(reps), "--out", str(out)])
    return code, out.read_text() if code == 0 else ""


def markdown_tables(text):
    """Each markdown table as {(env, method): [seeds, AP, FT, Forgetting]}, in order."""
    tables, current = [], None
    for line in text.splitlines():
        if not line.startswith("|"):
            current = None
            continue
        if current is None:
            current = {}
            tables.append(current)
            continue  # the header
        cells = [c.strip() for c in line.strip("|").split("|")]
        if not set(cells[0]) <= {"-", ":"}:
            current[(cells[0], cells[1])] = cells[2:]
    return tables


def csv_rows(text, section="IQM"):
    return {(r["env"], r["method"]): r for r in csv.DictReader(io.StringIO(text))
            if r["section"] == section}


def load(root, *parts):
    return report.load_runs([root.joinpath(*parts)])


def by_method(runs, method):
    return sorted((r for r in runs if r.method == method), key=lambda r: r.seed)


def iqm_interval(matrix, reps=200, seed=0):
    return stats.stratified_bootstrap_ci(matrix, {"iqm": stats.iqm}, reps,
                                         rng=np.random.default_rng(seed))["iqm"]


# ----------------------------------------------------------------- tables and units


def test_markdown_table(runs_root, tmp_path):
    code, text = run_report(tmp_path, runs_root)
    assert code == 0
    main, improvement = markdown_tables(text)
    assert list(main) == [("navigation-v1", "dgcrl"), ("navigation-v1", "itr"),
                          ("navigation-v1", "naive"), ("navigation-v1", "reference"),
                          ("navigation-v3", "dgcrl"), ("navigation-v3", "naive")]
    seeds, ap, ft, forgetting = main[("navigation-v1", "dgcrl")]
    assert seeds == "3" and "[" in ap
    assert ft.startswith("**")  # best FT in its env, bold
    assert not forgetting.startswith("**")  # itr forgets less (more negative)
    assert main[("navigation-v1", "itr")][3].startswith("**")
    v1_ap = {method: cells[1] for (env, method), cells in main.items() if env == "navigation-v1"}
    bold = [method for method, text in v1_ap.items() if text.startswith("**")]
    assert bold == [max(v1_ap, key=lambda m: float(v1_ap[m].strip("*").split()[0]))]
    assert main[("navigation-v1", "reference")][2] == report.IS_REFERENCE
    assert main[("navigation-v3", "dgcrl")][2] == report.NO_REFERENCE
    assert list(improvement) == [("navigation-v1", "itr"), ("navigation-v1", "naive"),
                                 ("navigation-v1", "reference"), ("navigation-v3", "naive")]


@pytest.mark.parametrize("fmt, first", [("markdown", "Unit: "), ("latex", "% Unit: ")])
def test_every_table_starts_with_its_unit(runs_root, tmp_path, fmt, first):
    for unit, words in (("run", "one value per run (mean over its 4 tasks); IQM over 3 seeds"),
                        ("task", "one value per (seed, task), 4 tasks per run")):
        code, text = run_report(tmp_path, runs_root, "--format", fmt, "--unit", unit, reps=20)
        assert code == 0
        assert text.splitlines()[0].startswith(first + words)
        assert "95% stratified bootstrap CI" in text.splitlines()[0] and "20 reps, seed 0" in text


def test_csv_rows_carry_their_unit_and_options(runs_root, tmp_path):
    code, text = run_report(tmp_path, runs_root, "--format", "csv", "--unit", "task",
                            "--forgetting", "last-episode", reps=20)
    rows = list(csv.DictReader(io.StringIO(text)))
    assert {r["unit"] for r in rows} == {rows[0]["unit"]} and "(seed, task)" in rows[0]["unit"]
    assert all("(last-episode)" in r["forgetting_reading"] for r in rows)
    assert all(r["ft_ceiling"].startswith("FT ceiling max(A, AUC^b) (shared)") for r in rows)
    assert {r["section"] for r in rows} == {"IQM", "P(dgcrl > method)"}
    assert "**" not in text and "textbf" not in text


def test_default_unit_is_the_iqm_over_seeds_of_run_means(runs_root, tmp_path):
    code, text = run_report(tmp_path, runs_root / "navigation-v1", "--format", "csv")
    row = csv_rows(text)[("navigation-v1", "naive")]
    naive = by_method(load(runs_root, "navigation-v1"), "naive")
    expected = iqm_interval(np.array([[metrics.average_performance(r.p_final)] for r in naive]))
    assert float(row["ap"]) == expected.point
    assert (float(row["ap_lower"]), float(row["ap_upper"])) == (expected.lower, expected.upper)
    assert float(row["forgetting"]) == pytest.approx(3.0)


def test_unit_task_pools_the_per_task_values(runs_root, tmp_path):
    code, text = run_report(tmp_path, runs_root / "navigation-v1", "--format", "csv", "--unit", "task")
    table = csv_rows(text)
    runs = load(runs_root, "navigation-v1")
    ref = {r.seed: r for r in by_method(runs, "reference")}
    same_seed = lambda seed: [r.curves for r in runs if r.seed == seed]
    ft = np.stack([metrics.forward_transfer_per_task(r.curves, ref[r.seed].curves,
                                                     compared=same_seed(r.seed))
                   for r in by_method(runs, "dgcrl")])
    row = table[("navigation-v1", "dgcrl")]
    expected = iqm_interval(ft)
    assert float(row["ft"]) == expected.point and float(row["ft_upper"]) == expected.upper
    assert row["ft_note"] == ""
    assert table[("navigation-v1", "reference")]["ft"] == ""


def test_latex_table(runs_root, tmp_path):
    code, text = run_report(tmp_path, runs_root, "--format", "latex")
    assert code == 0
    assert text.count(r"\begin{tabular}") == 2 and text.count(r"\end{tabular}") == 2
    assert r"n/a (no reference run)" in text
    # The same cells are bold as in markdown.
    _, markdown = run_report(tmp_path, runs_root)
    for (env, method), cells in markdown_tables(markdown)[0].items():
        line = next(line for line in text.splitlines() if line.startswith(f"{env} & {method} &"))
        latex_bold = [cell.startswith(r"\textbf{") for cell in line.rstrip(" \\").split(" & ")[3:]]
        assert latex_bold == [cell.startswith("**") for cell in cells[1:]]


def test_a_single_seed_has_no_interval(runs_root, capsys, tmp_path):
    code = report.main([str(runs_root / "navigation-v1" / "dgcrl_seed6"), "--reps", "20"])
    assert code == 0
    row = markdown_tables(capsys.readouterr().out)[0][("navigation-v1", "dgcrl")]
    assert row[0] == "1" and row[1].strip("*").endswith(f"[{report.SINGLE_SEED}]")
    code, text = run_report(tmp_path, runs_root / "navigation-v1" / "dgcrl_seed6", "--format", "csv")
    row = csv_rows(text)[("navigation-v1", "dgcrl")]
    assert row["ap"] != "" and row["ap_lower"] == row["ap_upper"] == ""
    assert row["ap_note"] == f"interval {report.SINGLE_SEED}"


# ----------------------------------------------------------------- options


def test_forgetting_readings(tmp_path):
    # p_i(i Delta) evaluated 2 above the last episode: the readings' F_i differ by exactly 2.
    for seed in SEEDS:
        write_run(tmp_path / "runs", "navigation-v1", "dgcrl", seed, forgetting=0.5, end_offset=2.0)
    values = {}
    for reading in ("evaluation", "last-episode"):
        code, text = run_report(tmp_path, tmp_path / "runs", "--format", "csv", "--forgetting", reading)
        values[reading] = float(csv_rows(text)[("navigation-v1", "dgcrl")]["forgetting"])
    assert values["evaluation"] == pytest.approx(0.5)
    assert values["last-episode"] == pytest.approx(-1.5)


def test_final_readings(tmp_path):
    # p_i(T) evaluated 0.5 below p_i(i Delta), the curves' last point: under --final
    # first-episode, AP is the runs' mean first point and F_i the gain within the task.
    for seed in SEEDS:
        write_run(tmp_path / "runs", "navigation-v1", "dgcrl", seed, forgetting=0.5)
        write_run(tmp_path / "runs", "navigation-v1", "reference", seed)
    runs = by_method(load(tmp_path, "runs"), "dgcrl")
    first = [r.curves[:, 0].mean() for r in runs]
    gain = [(r.curves[:, -1] - r.curves[:, 0]).mean() for r in runs]
    values = {}
    for reading in ("evaluation", "first-episode"):
        code, text = run_report(tmp_path, tmp_path / "runs", "--format", "csv", "--final", reading)
        values[reading] = csv_rows(text)[("navigation-v1", "dgcrl")]
    assert float(values["evaluation"]["forgetting"]) == pytest.approx(0.5)
    assert float(values["first-episode"]["ap"]) == pytest.approx(stats.iqm(np.array(first)[:, None]))
    assert float(values["first-episode"]["forgetting"]) == pytest.approx(stats.iqm(np.array(gain)[:, None]))
    assert values["first-episode"]["ft"] == values["evaluation"]["ft"] != ""  # FT reads no p_i(T)
    assert "--final" in values["first-episode"]["unit"] and "--final" not in values["evaluation"]["unit"]


def expected_ft(runs, method, ceiling):
    """IQM over seeds of the runs' mean FT_i, straight from dgcrl_ref.metrics."""
    ref = {r.seed: r for r in by_method(runs, "reference")}
    per_run = [[metrics.forward_transfer(r.curves, ref[r.seed].curves, **CEILING_KWARGS[ceiling](r, runs))]
               for r in by_method(runs, method)]
    return stats.iqm(np.array(per_run))


#: --ft-ceiling -> the keyword arguments of metrics.forward_transfer for a run among ``runs``.
CEILING_KWARGS = {
    "shared": lambda run, runs: {"compared": [r.curves for r in runs if r.seed == run.seed]},
    "own": lambda run, runs: {},
    "peak-return": lambda run, runs: {"ceiling": "peak-return"},
}


@pytest.mark.parametrize("ceiling", list(CEILING_KWARGS))
def test_ft_ceilings(runs_root, tmp_path, ceiling):
    runs = load(runs_root, "navigation-v1")
    code, text = run_report(tmp_path, runs_root / "navigation-v1", "--format", "csv", "--ft-ceiling", ceiling)
    row = csv_rows(text)[("navigation-v1", "itr")]
    assert float(row["ft"]) == pytest.approx(expected_ft(runs, "itr", ceiling), rel=1e-12)
    assert f"({ceiling})" in row["ft_ceiling"]


def test_ceilings_give_different_values(runs_root, tmp_path):
    values = set()
    for ceiling in ("shared", "own", "peak-return"):
        code, text = run_report(tmp_path, runs_root / "navigation-v1", "--format", "csv",
                                "--ft-ceiling", ceiling, reps=5)
        values.add(csv_rows(text)[("navigation-v1", "itr")]["ft"])
    assert len(values) == 3


def test_shared_ceiling_names_its_runs(runs_root, tmp_path):
    folders = [runs_root / "navigation-v1" / f"{m}_seed{s}" for m in ("dgcrl", "reference") for s in SEEDS]
    folders += [runs_root / "navigation-v1" / f"naive_seed{s}" for s in SEEDS[:2]]
    code, text = run_report(tmp_path, *folders)
    assert ("FT ceiling of navigation-v1 shared by: dgcrl, naive, reference (seeds 6, 14); "
            "dgcrl, reference (seed 20).") in text.splitlines()
    code, text = run_report(tmp_path, *folders, "--ft-ceiling", "own")
    assert "shared by" not in text


# ----------------------------------------------------------------- undefined forward transfer


def test_minus_infinite_forward_transfer_is_reported_not_invented(runs_root, tmp_path):
    # naive against the reference alone is below it everywhere: on the task where the reference
    # has the largest area the denominator is 0 and the numerator negative. peak-return avoids it.
    folders = [runs_root / "navigation-v1" / f"{m}_seed{s}" for m in ("naive", "reference") for s in SEEDS]
    for unit in ("run", "task"):
        code, text = run_report(tmp_path, *folders, "--unit", unit)
        assert code == 0
        cell = markdown_tables(text)[0][("navigation-v1", "naive")][2]
        assert cell == "n/a (FT_i = -inf on 3 tasks: a reference at the ceiling, the method below it)"
    code, text = run_report(tmp_path, *folders, "--ft-ceiling", "peak-return")
    assert "-0." in markdown_tables(text)[0][("navigation-v1", "naive")][2]


@pytest.fixture(scope="module")
def copies_root(tmp_path_factory):
    """'itr' runs whose curves are the reference's: FT_i = 0, or 0/0 on the largest-area task."""
    root = tmp_path_factory.mktemp("copies")
    for seed in SEEDS:
        write_run(root, "navigation-v1", "reference", seed)
        write_run(root, "navigation-v1", "itr", seed, curves=make_curves("reference", seed))
    return root


def test_undefined_ft_is_left_out_of_the_run_means(copies_root, tmp_path):
    code, text = run_report(tmp_path, copies_root, "--ft-ceiling", "own", "--format", "csv")
    row = csv_rows(text)[("navigation-v1", "itr")]
    assert float(row["ft"]) == 0.0
    assert row["ft_note"] == "(3 undefined FT_i (0/0) left out of the run means)"


def test_undefined_ft_tasks_are_left_out_of_the_task_matrix(copies_root, tmp_path):
    runs = report.load_runs([copies_root])
    largest = {int(np.argmax(metrics.area_under_curve(r.curves))) for r in by_method(runs, "itr")}
    code, text = run_report(tmp_path, copies_root, "--ft-ceiling", "own", "--unit", "task")
    assert 1 < len(largest) < 4  # the fixture's seeds differ in their largest-area task
    cell = markdown_tables(text)[0][("navigation-v1", "itr")][2].strip("*")
    assert cell == f"0.00 [0.00, 0.00] ({len(largest)} of 4 tasks left out: FT_i undefined (0/0))"


# ----------------------------------------------------------------- probability of improvement


def test_probability_of_improvement_section(runs_root, tmp_path):
    code, text = run_report(tmp_path, runs_root / "navigation-v1", "--format", "csv", "--unit", "task")
    rows = csv_rows(text, "P(dgcrl > method)")
    runs = load(runs_root, "navigation-v1")
    dgcrl, itr = by_method(runs, "dgcrl"), by_method(runs, "itr")
    x, y = np.stack([r.p_final for r in dgcrl]), np.stack([r.p_final for r in itr])
    expected = stats.probability_of_improvement_ci(x, y, 200, rng=np.random.default_rng(0))
    assert 0.0 < expected.point < 1.0  # the fixture's dgcrl and itr overlap
    assert float(rows[("navigation-v1", "itr")]["ap"]) == expected.point
    assert float(rows[("navigation-v1", "itr")]["ap_lower"]) == expected.lower
    # Forgetting: lower is better. itr forgets less than dgcrl, naive more.
    assert float(rows[("navigation-v1", "itr")]["forgetting"]) == 0.0
    assert float(rows[("navigation-v1", "naive")]["forgetting"]) == 1.0
    assert rows[("navigation-v1", "reference")]["ft_note"] == report.IS_REFERENCE
    assert ("navigation-v1", "dgcrl") not in rows


def test_no_comparison_without_dgcrl(runs_root, tmp_path):
    code, text = run_report(tmp_path, *(runs_root / "navigation-v3" / f"naive_seed{s}" for s in SEEDS))
    assert code == 0 and len(markdown_tables(text)) == 1 and "P(dgcrl > method)" not in text


# ----------------------------------------------------------------- plots


def test_plots_are_written_beside_the_table(runs_root, tmp_path):
    pytest.importorskip("matplotlib")
    code, _ = run_report(tmp_path, runs_root)
    assert code == 0
    for suffix in ("png", "pdf"):
        path = tmp_path / f"table_returns.{suffix}"
        assert path.is_file() and path.stat().st_size > 1000


def test_plot_dir_option(runs_root, tmp_path):
    pytest.importorskip("matplotlib")
    code = report.main([str(runs_root / "navigation-v3"), "--reps", "50", "--plot-dir", str(tmp_path / "figs")])
    assert code == 0
    assert (tmp_path / "figs" / "returns.png").is_file() and (tmp_path / "figs" / "returns.pdf").is_file()


def test_missing_matplotlib_is_a_note(runs_root, tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)  # import fails
    code, text = run_report(tmp_path, runs_root / "navigation-v3", reps=20)
    assert code == 0 and text.startswith("Unit: ")
    assert "note: matplotlib is not installed, plots skipped" in capsys.readouterr().err
    assert not (tmp_path / "table_returns.png").exists()


def test_python_api(runs_root):
    runs = report.load_runs([runs_root / "navigation-v3"])
    settings = report.Settings(unit="task", reps=20, seed=3)
    rows = report.build_rows(runs, settings)
    assert [(r.env, r.method, r.seeds) for r in rows] == [("navigation-v3", "dgcrl", 3),
                                                          ("navigation-v3", "naive", 3)]
    built = report.build_report(runs, settings)
    assert built.rows == rows and [r.method for r in built.improvements] == ["naive"]
    assert report.format_markdown(built).startswith("Unit: one value per (seed, task)")
    with pytest.raises(ValueError, match="unit must be one of run, task"):
        report.Settings(unit="seed")


def test_a_column_keeps_3_significant_digits_of_its_largest_value_and_at_least_2_decimals():
    assert decimals([Cell(-0.0123, (-0.02, -0.01))]) == 4
    # the reference's AP (-327.7) in the same column must not round dgcrl's -0.85 to -0.8
    column = [Cell(-0.85, (-1.13, -0.69)), Cell(-327.7)]
    assert cell_text(column[0], decimals(column)) == "-0.85 [-1.13, -0.69]"
    assert decimals([Cell(None, None, "n/a")]) == 2


# ----------------------------------------------------------------- --seeds


def test_seeds_option_keeps_only_those_runs(runs_root, tmp_path):
    """--seeds 6 14: the IQM over those two runs, and the caption says so."""
    code, text = run_report(tmp_path, runs_root / "navigation-v1", "--format", "csv", "--seeds", 6, 14)
    assert code == 0
    row = csv_rows(text)[("navigation-v1", "naive")]
    naive = [r for r in by_method(load(runs_root, "navigation-v1"), "naive") if r.seed in (6, 14)]
    assert row["seeds"] == "2"
    assert float(row["ap"]) == iqm_interval(np.array([[metrics.average_performance(r.p_final)]
                                                      for r in naive])).point
    code, text = run_report(tmp_path, runs_root / "navigation-v1", "--seeds", 6, 14)
    assert "Runs of seeds 6, 14 only (--seeds)." in text.splitlines()[0]


def test_seeds_that_no_run_has_are_refused(runs_root, tmp_path, capsys):
    code, _ = run_report(tmp_path, runs_root, "--seeds", 7)
    err = capsys.readouterr().err
    assert code == 2 and "--seeds 7: no run under" in err and "(its seeds: 6, 14, 20)" in err


def test_discovery_skips_runs_a_sweep_set_aside_as_damaged(tmp_path):
    """A sweep moves a run whose checkpoint is damaged to ``<run>.damaged-<n>``: no result."""
    from dgcrl_ref.report.runs import find_run_dirs

    kept = write_run(tmp_path, "navigation-v1", "dgcrl", 6)
    damaged = write_run(tmp_path / "x", "navigation-v1", "dgcrl", 14)
    damaged.rename(damaged.with_name(f"{damaged.name}.damaged-1"))
    assert find_run_dirs([tmp_path]) == [kept.resolve()]
