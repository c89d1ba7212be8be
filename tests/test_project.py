"""The project's own promises: CI runs the README's test command; no pickle, no global RNG."""
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_exactly_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci_lines = [line for line in (ROOT / ".ci" / "run").read_text().splitlines()
                if line and not line.startswith("#")]
    command = ci_lines[-1]
    assert "pytest" in command
    assert f"\n{command}\n" in readme, "README must show .ci/run's test command verbatim"


def test_package_never_unpickles_or_uses_the_global_rng():
    sources = list((ROOT / "dgcrl_ref").rglob("*.py")) + list((ROOT / "backends").rglob("*.py"))
    forbidden = re.compile(r"pickle\.load|allow_pickle=True|np\.random\.(seed|rand|randn|randint|"
                           r"normal|uniform|choice|shuffle|permutation)\(")
    offenders = [f"{path.relative_to(ROOT)}:{n}" for path in sources
                 for n, line in enumerate(path.read_text().splitlines(), 1) if forbidden.search(line)]
    assert offenders == []


def _requirement_names(text: str) -> set[str]:
    return {re.split(r"[\[<>=!~ ;]", req.strip().strip('"'))[0].lower().replace("_", "-")
            for req in re.findall(r'"([A-Za-z][^"]*)"', text)}


def test_every_install_goes_through_the_lock_file():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    installs = [line for text in (readme, ci) for line in text.splitlines()
                if "pip install" in line and not line.lstrip().startswith("#") and "-e" in line]
    assert len(installs) >= 3 and all("-c lock.txt" in line for line in installs), installs
    lock = [line for line in (ROOT / "lock.txt").read_text().splitlines()
            if line and not line.startswith("#")]
    assert all(re.fullmatch(r"[A-Za-z0-9_.\-]+==[A-Za-z0-9_.+\-]+", line) for line in lock)
    locked = {line.split("==")[0].lower().replace("_", "-") for line in lock}
    pyproject = (ROOT / "pyproject.toml").read_text()
    deps = pyproject[pyproject.index("dependencies"):pyproject.index("[project.scripts]")]
    assert _requirement_names(deps) - {"dgcrl-ref"} <= locked


def test_the_project_stands_alone():
    """Users get the repository only: no file points to material outside it."""
    forbidden = re.compile(r"method page|\.\./shared|dgcrl-method\.md|shared/fixtures")
    files = [*(ROOT / "dgcrl_ref").rglob("*.py"), *(ROOT / "backends").rglob("*.py"),
             *(ROOT / "notebooks").glob("*.ipynb"), *(ROOT / "tests").glob("*.py"),
             ROOT / "SPEC.md", ROOT / "README.md"]
    offenders = [f"{path.relative_to(ROOT)}:{n}" for path in files if path.name != "test_project.py"
                 for n, line in enumerate(path.read_text().splitlines(), 1) if forbidden.search(line)]
    assert offenders == []


MACHINE_PATH = re.compile(r"(?<![\w.~-])/(?:tmp|work|root|home|Users)/")
"""An absolute path into a machine's own folders (not a relative one such as runs/tmp/)."""


def test_no_committed_file_names_a_machine_path():
    """Every committed result reruns from the repository alone: no tracked file of results/,
    dgcrl_ref/, notebooks/, README.md or SPEC.md names an absolute path under /tmp, /work,
    /root, /home or /Users (text and binary files alike, read as they are in the checkout)."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    top = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--show-toplevel"],
                         capture_output=True, text=True)
    if top.returncode != 0 or Path(top.stdout.strip()).resolve() != ROOT.resolve():
        pytest.skip(f"{ROOT} is not the top of a git checkout")
    listed = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z", "--", "results", "dgcrl_ref",
                             "notebooks", "README.md", "SPEC.md"], capture_output=True, check=True)
    names = [name for name in listed.stdout.decode().split("\0") if name]
    assert names, "git lists no tracked file under results/, dgcrl_ref/, notebooks/"
    offenders = []
    for name in names:
        path = ROOT / name
        if not path.is_file():  # deleted in the checkout, not yet in the index
            continue
        text = path.read_bytes().decode("utf-8", errors="replace")
        offenders += [f"{name}:{n}: {line.strip()[:160]}"
                      for n, line in enumerate(text.splitlines(), 1) if MACHINE_PATH.search(line)]
    assert offenders == [], "machine paths in committed files:\n" + "\n".join(offenders)
