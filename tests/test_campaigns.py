"""The campaign scripts under results/ (what a later session runs to resume a reproduction):
every sweep they start is a valid sweep, checked with ``--dry-run`` (which lists the points and
runs none)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted(ROOT.glob("results/**/campaign.sh"))


def test_there_are_campaign_scripts():
    assert {p.parent.name for p in SCRIPTS} >= {"navigation-v1", "navigation-v2", "navigation-v3", "hopper"}


def sweeps_started(script: Path) -> int:
    """How many sweep commands ``script`` runs, counting those of a script it hands over to."""
    text = "\n".join(line for line in script.read_text().splitlines() if not line.lstrip().startswith("#"))
    handed = [part.split('"')[0] for part in text.split('$(dirname "$0")/')[1:]]
    return text.count("-m dgcrl_ref sweep") + sum(sweeps_started((script.parent / h).resolve()) for h in handed)


def path_with_shim(tmp_path, command: str, script: str, environ: dict) -> str:
    """A PATH whose first folder holds an executable ``command`` running ``script`` (sh)."""
    shim = tmp_path / "bin"
    shim.mkdir()
    (shim / command).write_text(f"#!/bin/sh\n{script}\n")
    (shim / command).chmod(0o755)
    return f"{shim}{os.pathsep}{environ['PATH']}"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.parent.relative_to(ROOT / "results").as_posix())
def test_every_sweep_of_a_campaign_is_valid(script, tmp_path):
    env = {**os.environ, "SWEEPS": str(tmp_path / "sweeps"),
           "PATH": path_with_shim(tmp_path, "python", f'exec "{sys.executable}" "$@" --dry-run', os.environ)}
    done = subprocess.run(["bash", str(script)], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0 and not done.stderr.strip(), done.stderr
    # a dry run ends with "N points, about X core-hours": one line per sweep that was valid
    assert done.stdout.count(" core-hours (one BLAS thread each") == sweeps_started(script) >= 1, done.stdout
    assert not list((tmp_path / "sweeps").rglob("config.json"))  # nothing ran


@pytest.mark.parametrize("machine, pinned", [("x86_64", True), ("aarch64", False)])
def test_the_avx2_pin_is_set_on_x86_64_only(machine, pinned, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    env["PATH"] = path_with_shim(tmp_path, "uname", f"echo {machine}", env)
    done = subprocess.run(["bash", "-c", '. results/avx2-bits.sh; echo "[$OPENBLAS_CORETYPE]"'],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=30)
    assert done.returncode == 0
    assert done.stdout.strip() == ("[Haswell]" if pinned else "[]")
    assert ("cannot have the committed runs' bits" in done.stderr) is not pinned
