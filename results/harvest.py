"""python results/harvest.py SOURCE DEST: copy finished runs into results/.

SOURCE is a sweep folder (holding sweep.json) or one finished run directory (holding
summary.json). From a sweep: its index (sweep.json) and, for every run directory holding a
summary.json (a finished run), the run files below; in the copied index a point is done if its
run was copied and pending otherwise (a point still running in the sweep is not running in
results/). From one run: its run files, into DEST itself.

The run files are config.json, summary.json, results.npz and tasks.npz, and the grown repository
of a dgcrl run (etr executes it): in a sweep, of the main dgcrl runs only (ENV/dgcrl/seed_N; the
variants' repositories would double the campaign's size); a single run always keeps its own.
Never checkpoints, replay buffers or logs. Each copied summary.json gets ``rerun``: the command
that runs it again from a fresh clone (``python -m dgcrl_ref rerun``, paths from the
repository's root, so DEST must lie inside the repository). Prints the size of DEST.
"""
import shutil
import sys
from pathlib import Path

from dgcrl_ref.io import load_json, save_json
from dgcrl_ref.sweep.index import SweepIndex

REPOSITORY_ROOT = Path(__file__).resolve().parents[1]

RUN_FILES = ("config.json", "summary.json", "results.npz", "tasks.npz")


class HarvestError(Exception):
    """A SOURCE or DEST that cannot be harvested, with the reason."""


def harvest(source: Path, dest: Path) -> None:
    """Copy the finished runs of the sweep folder or run directory ``source`` into ``dest``."""
    if not dest.resolve().is_relative_to(REPOSITORY_ROOT):
        raise HarvestError(f"{dest} lies outside the repository ({REPOSITORY_ROOT}): the rerun "
                           "commands name runs from its root")
    if (source / "sweep.json").is_file():
        harvest_sweep(source, dest)
    elif (source / "summary.json").is_file():
        method = load_json(source / "config.json").get("method")
        copy_run(source, dest, with_repository=method == "dgcrl")
    elif (source / "config.json").is_file():
        raise HarvestError(f"{source} is an unfinished run (no summary.json): let it finish or "
                           "resume it first")
    else:
        raise HarvestError(f"{source} is neither a sweep folder (sweep.json) nor a run directory "
                           "(config.json)")


def harvest_sweep(sweep: Path, dest: Path) -> None:
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(sweep / "sweep.json", dest / "sweep.json")
    for summary in sorted(sweep.rglob("summary.json")):
        run = summary.parent
        if "checkpoint" in run.parts:
            continue
        copy_run(run, dest / run.relative_to(sweep), with_repository=run.parent.name == "dgcrl")
    index = SweepIndex.load(dest)
    index.refresh_from_runs(retry_failed=False)
    index.save()


def copy_run(run: Path, out: Path, with_repository: bool) -> None:
    """The run files of the finished run ``run`` into ``out``, summary.json with its rerun command."""
    out.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:
        if (run / name).is_file():
            shutil.copy2(run / name, out / name)
    if with_repository and (run / "repository").is_dir():
        shutil.copytree(run / "repository", out / "repository", dirs_exist_ok=True)
    add_rerun_command(out)


def rerun_command(run_dir: Path) -> str:
    """The command that reruns a committed run from the repository's root into runs/rerun/."""
    where = run_dir.resolve().relative_to(REPOSITORY_ROOT)
    return (f"python -m dgcrl_ref rerun {where.as_posix()} "
            f"--out {Path('runs', 'rerun', *where.parts[1:]).as_posix()}")


def add_rerun_command(run_dir: Path) -> None:
    summary = load_json(run_dir / "summary.json")
    save_json(run_dir / "summary.json", {**summary, "rerun": rerun_command(run_dir)})


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.splitlines()[0], file=sys.stderr)
        return 2
    source, target = Path(argv[0]), Path(argv[1])
    try:
        harvest(source, target)
    except HarvestError as err:
        print(f"harvest.py: error: {err}", file=sys.stderr)
        return 2
    size = sum(f.stat().st_size for f in target.rglob("*") if f.is_file())
    print(f"{target}: {size / 2**20:.1f} MiB")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
