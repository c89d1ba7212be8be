"""``--layout``: the paper's tables, built from the same cells as the methods table."""
import csv
import io

import pytest
from run_dirs import SEEDS, write_run, write_unfinished

from dgcrl_ref import report
from dgcrl_ref.report import layouts
from dgcrl_ref.report.variants import variant_text

V1, V3 = "navigation-v1", "navigation-v3"
#: (settings, final return level) of the navigation-v1 dgcrl runs; plain dgcrl is the best.
DGCRL_V1 = [({}, -2.0), ({"reset": "actor"}, -3.0), ({"reset": "critic"}, -3.5), ({"reset": "none"}, -2.8),
            ({"demo_fraction": 0.2}, -4.0), ({"demo_fraction": 0.6}, -2.5),
            ({"curriculum": "per-episode"}, -2.1), ({"curriculum": "paper"}, -2.2)]


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """navigation-v1: dgcrl and its variants, itr, etr (seed 20 unfinished), reference;
    navigation-v3: plain dgcrl and naive only."""
    root = tmp_path_factory.mktemp("layouts")
    for seed in SEEDS:
        for settings, level in DGCRL_V1:
            write_run(root, V1, "dgcrl", seed, settings=settings, level=level)
        write_run(root, V1, "itr", seed)
        write_run(root, V1, "reference", seed)
        write_run(root, V3, "dgcrl", seed)
        write_run(root, V3, "naive", seed)
    for seed in SEEDS[:2]:
        write_run(root, V1, "etr", seed, settings={"demos": f"/runs/dgcrl/seed_{seed}"})
    write_unfinished(root, V1, "etr", 20, done=1, settings={"demos": "/runs/dgcrl/seed_20"})
    return root


def run(root, *args, reps=50):
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setattr("sys.stdout", out)
        assert report.main([str(root), *args, "--reps", str(reps)]) == 0
    return out.getvalue()


def table_lines(text):
    """The markdown table's lines as lists of cells, the header first."""
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in text.splitlines()
            if line.startswith("|")]
    return [rows[0], *rows[2:]]


def methods_cells(root, *options):
    """(env, method, variant) -> the methods layout's CSV row."""
    text = run(root, "--format", "csv", *options)
    return {(r["env"], r["method"], r["variant"]): r for r in csv.DictReader(io.StringIO(text))
            if r["section"] == "IQM"}


@pytest.mark.parametrize("layout", [*layouts.COLUMNS, "curriculum"])
def test_layout_cells_are_the_methods_tables(root, layout):
    """Every number of a layout's CSV is the methods table's cell of its (method, variant)."""
    ours = methods_cells(root)
    lines = {r["env"]: r for r in csv.DictReader(io.StringIO(run(root, "--format", "csv", "--layout", layout)))}
    assert sorted(lines) == [V1, V3] and {r["layout"] for r in lines.values()} == {layout}
    filled = 0
    for env, line in lines.items():
        for column in layouts.columns(layout):
            key = (env, column.method, variant_text(column.variant))
            for metric in layouts.SHOWN[layout]:
                name = f"{column.title}_{metric}"
                if key in ours:
                    filled += 1
                    for part in ("", "_lower", "_upper", "_note"):
                        assert line[name + part] == ours[key][metric + part], (name, part)
                else:
                    assert line[name] == "" and line[name + "_note"] == layouts.NO_RUNS
            seeds = line[f"{column.title}_seeds"]
            assert seeds == (ours[key]["seeds"] if key in ours else "0")
    assert filled >= len(layouts.columns(layout))  # navigation-v1 fills every column


def test_sensitivity_markdown(root):
    text = run(root, "--layout", "sensitivity")
    header, *lines = table_lines(text)
    assert header[:2] == ["Env", "Seeds (demos=0.2 / demos=0.6 / demos=1.0)"]
    assert header[2:5] == ["demos=0.2 AP", "demos=0.2 FT", "demos=0.2 Forgetting"]
    assert len(header) == 2 + 3 * 3
    v1, v3 = lines
    assert v1[:2] == [V1, "3 / 3 / 3"] and v3[:2] == [V3, "0 / 0 / 3"]
    assert v3[2:8] == [layouts.NO_RUNS] * 6
    # AP and FT: demos=1.0 (plain dgcrl) is the best of the line; forgetting is equal (1.0): all bold.
    bold = [cell.startswith("**") for cell in v1[2:]]
    assert bold == [False, False, True, False, False, True, True, True, True]
    assert "Layout sensitivity: per env, dgcrl with --demos 0.2, 0.6 and 1.0" in text
    left_out = next(line for line in text.splitlines() if line.startswith("Not in this layout:"))
    for row in (f"{V1} dgcrl [reset=actor]", f"{V1} itr", f"{V1} reference", f"{V3} naive"):
        assert row in left_out
    assert f"{V1} dgcrl [demos=0.2]" not in left_out


def test_replay_shows_ap_only_and_names_unfinished_runs(root):
    text = run(root, "--layout", "replay")
    header, v1, v3 = table_lines(text)
    assert header == ["Env", "Seeds (itr / etr / dgcrl)", "itr AP", "etr AP", "dgcrl AP"]
    assert v1[1] == "3 / 3 / 3" and v3[2:4] == [layouts.NO_RUNS] * 2
    assert "(2/3 seeds finished)" in v1[3]  # etr seed 20 has no p_i(T)
    assert f"unfinished: {V1} etr seed 20: 1 of 4 tasks done, tasks 2-4 missing" in text.splitlines()
    assert "FT ceiling of" not in text  # no FT in this layout


def test_ablation_and_curriculum_columns(root):
    header, v1, _ = table_lines(run(root, "--layout", "ablation-reset"))
    assert [h for h in header if h.endswith(" AP")] == ["reset=actor AP", "reset=critic AP",
                                                        "reset=both AP", "reset=none AP"]
    assert v1[1] == "3 / 3 / 3 / 3"
    header, v1, _ = table_lines(run(root, "--layout", "curriculum"))
    assert header[1] == "Seeds (curriculum=released-code / curriculum=per-episode / curriculum=paper)"
    assert v1[1] == "3 / 3 / 3"


def test_the_plain_reading_of_a_report(root):
    """--plain-curriculum per-episode: its runs are plain dgcrl, the default reading's are labelled;
    the curriculum layout starts with the plain reading and the unit line says which it is."""
    text = run(root, "--layout", "curriculum", "--plain-curriculum", "per-episode")
    header, v1, _ = table_lines(text)
    assert header[1] == "Seeds (curriculum=per-episode / curriculum=released-code / curriculum=paper)"
    assert "Plain dgcrl rows: --curriculum per-episode (--plain-curriculum)." in text.splitlines()[0]
    default = methods_cells(root)
    plain = methods_cells(root, "--plain-curriculum", "per-episode")
    for metric in ("ap", "ap_lower", "ap_upper", "ft", "forgetting", "seeds"):
        assert plain[V1, "dgcrl", ""][metric] == default[V1, "dgcrl", "curriculum=per-episode"][metric]
    assert plain[V1, "dgcrl", "curriculum=released-code"]["ap"] == default[V1, "dgcrl", ""]["ap"]
    assert plain[V1, "dgcrl", "reset=actor, curriculum=released-code"]["ap"] == (
        default[V1, "dgcrl", "reset=actor"]["ap"])
    assert "Plain dgcrl rows" not in run(root, "--layout", "curriculum").splitlines()[0]


def test_latex_layout(root):
    text = run(root, "--layout", "ablation-reset", "--format", "latex")
    assert text.count(r"\begin{tabular}{lr" + "l" * 12 + "}") == 1 and text.count(r"\end{tabular}") == 1
    assert "Seeds (reset=actor / reset=critic / reset=both / reset=none)" in text
    markdown = run(root, "--layout", "ablation-reset")
    assert text.count(r"\textbf{") == sum(cell.startswith("**") for line in table_lines(markdown)[1:]
                                           for cell in line)
    assert r"n/a (no runs)" in text and all(line.startswith("%") for line in text.splitlines()[:3])


@pytest.mark.parametrize("fmt", ["markdown", "latex", "csv"])
def test_paper_values_in_every_layout(root, fmt):
    for layout in layouts.COLUMNS:
        text = run(root, "--layout", layout, "--paper", "--format", fmt)
        if fmt == "csv":
            lines = {r["env"]: r for r in csv.DictReader(io.StringIO(text))}
            column = layouts.COLUMNS[layout][0]
            assert lines[V1][f"{column.title}_ap_paper"] != ""
        else:
            assert "paper (Yang et al.)" in text


def test_sensitivity_with_the_paper(root):
    text = run(root, "--layout", "sensitivity", "--paper")
    header, v1, v1_paper, v3, v3_paper = table_lines(text)
    assert header[:3] == ["Env", "Source", "Seeds (demos=0.2 / demos=0.6 / demos=1.0)"]
    assert v1[1] == "dgcrl_ref" and v1_paper[:3] == ["", "paper (Yang et al.)", "5 / 5 / 5"]
    # Yang et al., table of the sensitivity study, navigation-v1 and -v3 (AP / FT / forgetting).
    assert v1_paper[3:] == ["-23.01", "-1.00", "-119.80", "-22.97", "-1.44", "-103.99",
                            "-6.74", "0.82", "-1.31"]
    assert v3_paper[3:6] == ["-8.87", "-0.68", "-20.04"]
    assert not any(cell.startswith("**") for cell in v1_paper)


def test_replay_and_curriculum_with_the_paper(root):
    rows = {r["env"]: r for r in csv.DictReader(io.StringIO(
        run(root, "--layout", "replay", "--paper", "--format", "csv")))}
    # Yang et al., table of the replay baselines: ITR without an interval, ETR with one.
    assert (rows[V1]["itr_ap_paper"], rows[V1]["itr_ap_paper_low"]) == ("-30.2", "")
    assert [rows[V1][f"etr_ap_paper{p}"] for p in ("", "_low", "_high")] == ["-20.13", "-21.36", "-18.94"]
    _, v1, v1_paper, _, _ = table_lines(run(root, "--layout", "curriculum", "--paper"))
    # The published dgcrl stands beside plain dgcrl (released-code); the paper has no other reading.
    assert v1_paper[3:6] == ["-6.74 [-6.87, -6.64]", "0.82 [0.77, 0.85]", "-1.31 [-2.25, -0.99]"]
    assert v1_paper[6:] == ["not published"] * 6 and v1_paper[2] == "5 / 0 / 0"


def test_unknown_layout(root, capsys):
    assert report.main([str(root), "--layout", "seeds"]) == 2
    assert "argument --layout: invalid choice: 'seeds'" in capsys.readouterr().err
