"""``python -m dgcrl_ref rerun RUN_DIR --out NEW_DIR``: run again what a run directory records.

A run directory's ``config.json`` is the whole configuration (:class:`dgcrl_ref.config.RunConfig`;
a policy-gradient run's :class:`dgcrl_ref.pg.config.PGConfig`), with its starting repository named portably (relative to the run directory when both lie in
one tree) and identified by content (``demos_sha256``). This command reads it, checks it as a
new run's configuration is checked, refuses demonstrations whose content differs from the
recorded ones, and runs it into ``--out``. Same configuration, same seed: the same results,
bit for bit under the same library versions, BLAS kernel and NumPy SIMD targets (SPEC.md
section 3, "Bit for bit"); when the run's ``summary.json`` records another kernel or other
targets than this machine runs, a note on stderr says so before the run starts.
"""
from __future__ import annotations

import shlex
import sys
from pathlib import Path

from dgcrl_ref import commandline
from dgcrl_ref.config import RunConfig, RunError, load_initial_repository, make_env, validate
from dgcrl_ref.errors import EXIT_OK
from dgcrl_ref.io import load_json
from dgcrl_ref.pg.config import PGConfig, is_pg_config
from dgcrl_ref.pg.config import validate as validate_pg
from dgcrl_ref.provenance import differing_machine

PROG = "python -m dgcrl_ref rerun"


def _parser() -> commandline.ArgumentParser:
    p = commandline.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0].split(": ", 1)[1])
    p.add_argument("run_dir", type=Path, help="a run directory (holding config.json)")
    p.add_argument("--out", type=Path, required=True,
                   help="where the new run goes (a new directory; results are never overwritten)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted rerun in --out")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    return p


def stored_config(run_dir: Path) -> tuple[RunConfig | PGConfig, str | None]:
    """The configuration ``run_dir/config.json`` holds, checked, and its recorded demos hash."""
    path = Path(run_dir) / "config.json"
    try:
        data = load_json(path)
        if is_pg_config(data):
            config = PGConfig.from_json(data)
            validate_pg(config)
            return config, None
        config = RunConfig.from_json(data, run_dir)
    except FileNotFoundError as err:
        raise RunError(f"{run_dir} is not a run directory ({path.name} is missing)") from err
    except (TypeError, KeyError, ValueError) as err:
        raise RunError(f"{path}: unreadable run configuration ({err})") from err
    validate(config)
    return config, data.get("demos_sha256")


def check_demos(config: RunConfig | PGConfig, recorded: str | None) -> None:
    """The starting repository must hold what the run recorded (when it recorded it)."""
    if recorded is None:
        return
    found = load_initial_repository(config, make_env(config.env)).content_sha256()
    if found != recorded:
        raise RunError(f"the demonstrations at {config.demos or 'the shipped set'} are not the ones "
                       f"the run started from (SHA-256 {found[:12]}... against {recorded[:12]}...)")


def machine_note(run_dir: Path) -> str | None:
    """What will keep the rerun from the recorded bits on this machine (None: nothing known),
    from the run's summary.json (an unfinished run has none, and no note)."""
    path = Path(run_dir) / "summary.json"
    if not path.is_file():
        return None
    differ = differing_machine(load_json(path).get("machine"))
    if not differ:
        return None
    return (f"note: {'; '.join(differ)}: the rerun's results need not match the recorded ones bit for "
            "bit (OPENBLAS_CORETYPE picks the kernel, NPY_DISABLE_CPU_FEATURES turns SIMD targets "
            "off; SPEC.md section 3, \"Bit for bit\")")


def _main(argv: list[str]) -> int:
    from dgcrl_ref.methods import check_run_dir, per_task, run
    from dgcrl_ref.progress import Progress

    args = _parser().parse_args(argv)
    config, recorded = stored_config(args.run_dir)
    check_demos(config, recorded)
    check_run_dir(config, args.out, args.resume)
    note = machine_note(args.run_dir)
    if note:
        print(note, file=sys.stderr)
    progress = Progress(config.tasks * per_task(config), enabled=not args.quiet)
    summary = run(config, args.out, resume=args.resume, progress=progress,
                  command=f"{PROG} {shlex.join(argv)}")
    progress.message(f"[{config.method} seed {config.seed}] done: AP "
                     f"{summary['average_performance']:.3f} -> {args.out}", always=True)
    return EXIT_OK


def main(argv: list[str]) -> int:
    return commandline.run_command(PROG, lambda: _main(argv))
