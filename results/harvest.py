"""python results/harvest.py SWEEP DEST: copy a sweep's finished runs into results/.

Copies the sweep's index (sweep.json) and, for every run directory holding a summary.json (a
finished run), its config.json, summary.json, results.npz and tasks.npz, and the grown
repository of dgcrl runs (etr executes it). Never checkpoints, replay buffers or logs.
Prints the size of DEST.
"""
import shutil
import sys
from pathlib import Path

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


if __name__ == "__main__":
    source, target = Path(sys.argv[1]), Path(sys.argv[2])
    harvest(source, target)
    size = sum(f.stat().st_size for f in target.rglob("*") if f.is_file())
    print(f"{target}: {size / 2**20:.1f} MiB")
