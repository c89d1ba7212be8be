"""python results/harvest.py SWEEP DEST: copy a sweep's finished runs into results/.

Copies the sweep's index (sweep.json) and, for every run directory holding a summary.json (a
finished run), its config.json, summary.json, results.npz and tasks.npz, and the grown
repository of dgcrl runs (etr executes it). Never checkpoints, replay buffers or logs. In the
copied index a point is done if its run was copied and pending otherwise (a point still running
in the sweep is not running in results/). Each copied summary.json gets ``rerun``: the command
that runs it again from a fresh clone (``python -m dgcrl_ref rerun``, paths from the repository's
root). Prints the size of DEST.
"""
import shutil
import sys
from pathlib import Path

from dgcrl_ref.io import load_json, save_json
from dgcrl_ref.sweep.index import SweepIndex

REPOSITORY_ROOT = Path(__file__).resolve().parents[1]

RUN_FILES = ("config.json", "summary.json", "results.npz", "tasks.npz")


def harvest(sweep: Path, dest: Path) -> None:
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(sweep / "sweep.json", dest / "sweep.json")
    for summary in sorted(sweep.rglob("summary.json")):
        run = summary.parent
        if "checkpoint" in run.parts:
            continue
        out = dest / run.relative_to(sweep)
        out.mkdir(parents=True, exist_ok=True)
        for name in RUN_FILES:
            if (run / name).is_file():
                shutil.copy2(run / name, out / name)
        if (run / "repository").is_dir() and run.parent.name == "dgcrl":
            shutil.copytree(run / "repository", out / "repository", dirs_exist_ok=True)
        add_rerun_command(out)
    index = SweepIndex.load(dest)
    index.refresh_from_runs(retry_failed=False)
    index.save()


def rerun_command(run_dir: Path) -> str:
    """The command that reruns a committed run from the repository's root into runs/rerun/."""
    where = run_dir.resolve().relative_to(REPOSITORY_ROOT)
    return (f"python -m dgcrl_ref rerun {where.as_posix()} "
            f"--out {Path('runs', 'rerun', *where.parts[1:]).as_posix()}")


def add_rerun_command(run_dir: Path) -> None:
    summary = load_json(run_dir / "summary.json")
    save_json(run_dir / "summary.json", {**summary, "rerun": rerun_command(run_dir)})


if __name__ == "__main__":
    source, target = Path(sys.argv[1]), Path(sys.argv[2])
    harvest(source, target)
    size = sum(f.stat().st_size for f in target.rglob("*") if f.is_file())
    print(f"{target}: {size / 2**20:.1f} MiB")
