"""The cost-quality table and figure of initial sets, from sets that build-demos made."""
import pytest

from dgcrl_ref import initial_demos
from dgcrl_ref.report import sets


@pytest.fixture(scope="module")
def two_sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("sets")
    for k in (1, 2):
        assert initial_demos.main(["navigation-v1", "--tasks", str(k), "--episodes", "1", "--quiet",
                                   "--out", str(root / f"k{k}")]) == 0
    assert initial_demos.main(["navigation-v1", "--tasks", "1", "--episodes", "1", "--quiet",
                               "--action-bound", "0.05", "--out", str(root / "bound")]) == 0
    assert initial_demos.main(["navigation-v1", "--tasks", "1", "--episodes", "1", "--quiet",
                               "--noise-scale", "bound", "--out", str(root / "fractions")]) == 0
    return root


def test_table_has_each_set_its_budget_quality_and_the_papers_itr(two_sets, tmp_path):
    assert sets.main([str(two_sets / "k1"), str(two_sets / "k2"), "--out", str(tmp_path / "q")]) == 0
    lines = (tmp_path / "q.md").read_text().splitlines()[2:]
    assert [line.split(" | ")[1:6] for line in lines] == [["1", "1", "", "absolute", "1"], ["2", "1", "", "absolute", "2"]]
    rows = sets.set_rows([two_sets / "k1", two_sets / "k2"])
    assert all(f"{r['itr_ap']:.2f}" in line and "-30.20" in line for r, line in zip(rows, lines))
    assert (tmp_path / "q.png").stat().st_size > 0 and (tmp_path / "q.pdf").is_file()


def test_a_set_without_its_measurements_is_refused(capsys, tmp_path):
    from dgcrl_ref.repository import Repository

    Repository(2, 100).save(tmp_path / "bare")
    assert sets.main([str(tmp_path / "bare")]) == 2
    assert "no provenance" in capsys.readouterr().err


def test_the_saved_rows_regenerate_the_table(two_sets, tmp_path):
    assert sets.main([str(two_sets / "k1"), str(two_sets / "k2"), "--out", str(tmp_path / "q")]) == 0
    assert sets.main([str(tmp_path / "q.json"), "--out", str(tmp_path / "again")]) == 0
    assert (tmp_path / "again.md").read_text() == (tmp_path / "q.md").read_text()
    for suffix in (".png", ".pdf"):  # the figure too, byte for byte (no creation date)
        assert (tmp_path / f"again{suffix}").read_bytes() == (tmp_path / f"q{suffix}").read_bytes()


def test_each_row_says_which_set_it_is(two_sets):
    from dgcrl_ref.initial_demos import shipped_demos_dir

    rows = sets.set_rows([two_sets / "k1", shipped_demos_dir("navigation-v1", "paper-level")])
    assert [r["set"] for r in rows] == ["shipped: paper-level", "built"]  # bound-noise sets first


def test_a_demonstrator_with_a_smaller_action_bound(two_sets, capsys, tmp_path):
    """--action-bound B: every stored action within B, the bound recorded and shown; a bound
    above the env's own is refused."""
    from dgcrl_ref.repository import Repository

    repo = Repository.load(two_sets / "bound")
    assert repo.provenance["action_bound"] == 0.05 and "action_bound" not in Repository.load(
        two_sets / "k1").provenance
    assert max(abs(d.actions).max() for d in repo) <= 0.05
    assert [r["bound"] for r in sets.set_rows([two_sets / "k1", two_sets / "bound"])] == [None, 0.05]
    assert sets.markdown(sets.set_rows([two_sets / "bound"])).splitlines()[2].split(" | ")[3] == "0.05"
    assert initial_demos.main(["navigation-v1", "--tasks", "1", "--episodes", "1", "--quiet",
                               "--action-bound", "0.2", "--out", str(tmp_path / "no")]) == 2
    assert "--action-bound must lie in (0, 0.1]" in capsys.readouterr().err


def test_the_noise_column_shows_each_builds_scale(two_sets):
    """--noise-scale: recorded in the provenance and shown in the noise column; a set whose
    provenance names none (built before the option) was built with bound."""
    from dgcrl_ref.repository import Repository

    rows = sets.set_rows([two_sets / "k1", two_sets / "fractions"])
    assert [r["noise"] for r in rows] == ["bound", "absolute"]  # bound rows first
    assert [line.split(" | ")[4] for line in sets.markdown(rows).splitlines()[2:]] == ["bound", "absolute"]
    old = Repository.load(two_sets / "fractions")
    assert old.provenance.pop("noise_scale") == "bound"
    assert sets.set_noise_scale(old.provenance) == "bound"


@pytest.mark.parametrize("missing", [("bound",), ("noise",), ("bound", "noise")])
def test_rows_saved_before_the_bound_and_noise_columns_read_back(two_sets, tmp_path, missing):
    import json

    # a set built as every set was before --noise-scale existed: fractions of the bound
    assert sets.main([str(two_sets / "fractions"), "--out", str(tmp_path / "q")]) == 0
    rows = json.loads((tmp_path / "q.json").read_text())
    (tmp_path / "old.json").write_text(json.dumps([{k: v for k, v in r.items() if k not in missing} for r in rows]))
    assert sets.set_rows([tmp_path / "old.json"]) == rows
