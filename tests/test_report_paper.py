"""The paper's published values: dgcrl_ref/data/paper_results.json and ``--paper``."""
import csv
import io
import json

import pytest
from run_dirs import SEEDS, write_run

from dgcrl_ref import report
from dgcrl_ref.config import METHODS
from dgcrl_ref.presets import PRESETS
from dgcrl_ref.report import captions, layouts, paper

#: Methods of the paper's main table that dgcrl_ref does not implement.
PAPER_ONLY = {"robust-policy", "adaptive", "maml", "llirl"}


@pytest.fixture(scope="module")
def published():
    return report.load_published()


def test_the_file_covers_the_papers_tables(published):
    experiments = {(e, env) for e, env, _ in published.values}
    assert {e for e, _ in experiments} == set(paper.EXPERIMENTS)
    assert {env for _, env in experiments} == set(PRESETS)  # our six envs, by our names
    main = {label for e, _, label in published.values if e == "main"}
    assert main == {"dgcrl", "naive"} | PAPER_ONLY
    assert len([k for k in published.values if k[0] == "main"]) == 6 * 6
    assert published.seeds == 5 and published.decimals == 2
    assert set(published.tables) == set(paper.EXPERIMENTS)
    assert all(text.startswith("Yang et al., table of the ") for text in published.tables.values())


def test_every_label_is_one_the_report_gives(published):
    """Variant keys are spelt as the report labels rows, so --paper finds them."""
    columns = {c.label for cols in layouts.COLUMNS.values() for c in cols}
    for _, _, label in published.values:
        assert label in PAPER_ONLY or label in set(METHODS) | columns, label


def test_the_tables_agree_on_dgcrl(published):
    """The paper prints DGCRL's values in all four tables: the transcriptions must agree."""
    for env in PRESETS:
        main = published.values[("main", env, "dgcrl")]
        for experiment in ("sensitivity", "ablation-reset", "replay"):
            for metric, value in published.values[(experiment, env, "dgcrl")].items():
                assert value.value == main[metric].value, (experiment, env, metric)


def test_intervals_where_printed(published):
    values = published.values
    assert all(v.low is not None for k, row in values.items() if k[0] == "main" for v in row.values())
    replay = values[("replay", "hopper", "itr")]["ap"]
    assert (replay.value, replay.low, replay.high) == (62.90, None, None)
    etr = values[("replay", "hopper", "etr")]["ap"]
    assert (etr.low, etr.value, etr.high) == (66.84, 67.48, 67.91)
    assert set(values[("replay", "ant", "etr")]) == {"ap"}
    assert set(values[("sensitivity", "ant", "dgcrl [demos=0.2]")]) == {"ap", "ft", "forgetting"}


def test_lookup_prefers_the_layouts_experiment(published):
    both = published.of("navigation-v1", "dgcrl")
    assert both["ap"].experiment == "main" and both["ap"].low == -6.87
    replay = published.of("navigation-v1", "dgcrl", prefer="replay")
    assert replay["ap"].experiment == "replay" and replay["ap"].low is None
    assert replay["ft"].experiment == "main"  # the replay table has AP only
    assert published.of("navigation-v1", "reference") == {}


def write_file(path, experiments=None, **metadata):
    meta = {"seeds": 5, "decimals": 2, "tables": {"main": "Yang et al., table of the main experiment"},
            **metadata}
    path.write_text(json.dumps({"metadata": meta, "experiments": experiments or {}}))
    return path


@pytest.mark.parametrize("entry, message", [
    ({"value": -1.0, "low": -0.5, "high": 0.0}, "main.hopper.dgcrl.ap must have both bounds, low <= value <= high"),
    ({"value": -1.0, "low": -2.0}, "must have both bounds"),
    ({"value": "1.0"}, "main.hopper.dgcrl.ap.value must be a finite number, got '1.0'"),
    ({"value": 1.0, "sd": 0.1}, "holds keys other than value, low, high: ['sd', 'value']"),
    ([1.0], "main.hopper.dgcrl.ap must be a JSON object, got list"),
])
def test_bad_values_are_refused(tmp_path, entry, message):
    path = write_file(tmp_path / "p.json", {"main": {"hopper": {"dgcrl": {"ap": entry}}}})
    with pytest.raises(report.ReportError, match="^" + str(path)) as info:
        report.load_published(path)
    assert message in str(info.value)


def test_bad_structure_is_refused(tmp_path):
    with pytest.raises(report.ReportError, match="experiments must be among main, replay"):
        report.load_published(write_file(tmp_path / "a.json", {"mine": {}}))
    with pytest.raises(report.ReportError, match="main.hopper.dgcrl must map some of ap, ft, forgetting"):
        report.load_published(write_file(tmp_path / "b.json", {"main": {"hopper": {"dgcrl": {"auc": {}}}}}))
    (tmp_path / "c.json").write_text(json.dumps({"experiments": {}}))
    with pytest.raises(report.ReportError, match="expected metadata"):
        report.load_published(tmp_path / "c.json")


# ----------------------------------------------------------------- --paper in the methods table


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    root = tmp_path_factory.mktemp("paper")
    for seed in SEEDS:
        for method in ("dgcrl", "itr", "naive", "reference"):
            write_run(root, "navigation-v1", method, seed)
        write_run(root, "navigation-v1", "dgcrl", seed, settings={"reset": "critic"}, level=-3.0)
    return root


def run(*args):
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setattr("sys.stdout", out)
        assert report.main([*map(str, args), "--reps", "20"]) == 0
    return out.getvalue()


def test_paper_lines_under_the_rows_that_have_one(root):
    lines = [line for line in run(root, "--paper").splitlines() if line.startswith("|")]
    second = next(i for i in range(2, len(lines)) if lines[i].startswith("| Env"))
    iqm = lines[2:second]
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in iqm]
    labels = [row[1] for row in cells]
    assert labels == ["dgcrl", "paper (Yang et al.)", "dgcrl [reset=critic]", "paper (Yang et al.)",
                      "itr", "paper (Yang et al.)", "naive", "paper (Yang et al.)", "reference"]
    # Yang et al., table of the main experiment (navigation-v1 DGCRL and Naive), the reset
    # ablation (reset critic) and the replay baselines (ITR, AP only).
    assert cells[1] == ["", "paper (Yang et al.)", "5", "-6.74 [-6.87, -6.64]", "0.82 [0.77, 0.85]",
                        "-1.31 [-2.25, -0.99]"]
    assert cells[3][3:] == ["-19.98", "0.59", "-3.65"]
    assert cells[5][3:] == ["-30.20", "not published", "not published"]
    assert cells[7][3] == "-45.93 [-52.24, -40.57]"


def test_the_naive_caveat_comes_with_a_naive_row(root):
    assert captions.NAIVE_LINE in run(root, "--paper").splitlines()
    plain = run(root / "navigation-v1" / "dgcrl_seed6", root / "navigation-v1" / "naive_seed6")
    assert "paper (Yang et al.)" not in plain and captions.NAIVE_LINE not in plain
    without = run(*(root / "navigation-v1" / f"{m}_seed6" for m in ("dgcrl", "itr")), "--paper")
    assert "paper (Yang et al.)" in without and captions.NAIVE_LINE not in without


def test_paper_columns_in_csv(root):
    rows = list(csv.DictReader(io.StringIO(run(root, "--paper", "--format", "csv"))))
    by = {(r["section"], r["method"], r["variant"]): r for r in rows}
    dgcrl = by[("IQM", "dgcrl", "")]
    assert [dgcrl[f"paper_ft{p}"] for p in ("", "_low", "_high")] == ["0.82", "0.77", "0.85"]
    assert dgcrl["paper_source"] == published_table("main")
    critic = by[("IQM", "dgcrl", "reset=critic")]
    assert (critic["paper_ap"], critic["paper_ap_low"]) == ("-19.98", "")
    assert critic["paper_source"] == published_table("ablation-reset")
    assert by[("IQM", "reference", "")]["paper_ap"] == ""
    assert by[("P(dgcrl > method)", "naive", "")]["paper_ap"] == ""  # the paper has no P table
    assert "paper_ap" not in next(csv.DictReader(io.StringIO(run(root, "--format", "csv"))))


def published_table(experiment):
    return report.load_published().tables[experiment]


def test_latex_paper_lines(root):
    text = run(root, "--paper", "--format", "latex")
    assert r" & paper (Yang et al.) & 5 & -6.74 [-6.87, -6.64] & 0.82 [0.77, 0.85] & -1.31 [-2.25, -0.99] \\" in text
