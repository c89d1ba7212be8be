"""``python -m dgcrl_ref sweep``: many runs, in parallel on this machine or on a Ray cluster.

    python -m dgcrl_ref sweep [CAMPAIGN ...] [--envs ...] [--methods ...] [--seeds ...]
        [--reset ...] [--demos ...] [--curriculum ...] [--navigation-gate on|off ...]
        [--gated-noise carried|initial ...] [--beta ...] [--noise ...]
        [--tasks N] [--episodes E] [--hidden ...] [--backend B] [--device D]
        --out DIR [--jobs N] [--engine local|ray] [--address ADDR] [--dry-run] [--retry-failed]
        [--max-failures N] [--timeout SECONDS]
    python -m dgcrl_ref sweep status DIR

Every point is an ordinary run directory under DIR (``DIR/<env>/<method[+variant]>/seed_<s>``),
with ``DIR/sweep.json`` as the index. A point that fails (its worker killed, its time up, an
error) fails alone, and runs again from its checkpoint up to ``--max-failures`` times. Running
the same command again skips finished points, resumes interrupted ones from their checkpoints
and retries failed ones only with ``--retry-failed`` (from scratch where the checkpoint is
damaged, the old run moved aside). Exit codes as every command's (dgcrl_ref.errors), and 3 when
points failed or were skipped.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from dgcrl_ref import commandline
from dgcrl_ref.config import RunError
from dgcrl_ref.envs.navigation import REWARD_TERMS
from dgcrl_ref.methods import ALL_METHODS
from dgcrl_ref.curriculum import CURRICULA, GATED_NOISES, RESETS
from dgcrl_ref.errors import EXIT_FAILED_POINTS, EXIT_INTERRUPTED, EXIT_OK
from dgcrl_ref.presets import PRESETS
from dgcrl_ref.learner import NOISE_SCALES
from dgcrl_ref.schedule import BETA_SCHEDULES, NOISE_SCHEDULES
from dgcrl_ref.sweep import cost
from dgcrl_ref.sweep.display import Display, status_text
from dgcrl_ref.sweep.drive import drive
from dgcrl_ref.sweep.engines import make_engine
from dgcrl_ref.sweep.index import SweepIndex, SweepLock, check_sweep_dir, open_index, set_aside_damaged
from dgcrl_ref.sweep.points import CAMPAIGNS, Grid, Point, check, expand

PROG = "python -m dgcrl_ref sweep"
VARIANT_FLAGS = {"reset": "reset", "demos": "demos", "curriculum": "curriculum",
                 "navigation_gate": "navigation_gate", "gated_noise": "gated_noise",
                 "beta": "beta_schedule", "noise": "noise_schedule", "noise_scale": "noise_scale"}
"""Sweep flag -> the setting whose values it sweeps."""
GATE = {"on": True, "off": False}
"""``--navigation-gate`` values -> the setting (``off`` is the run command's ``--no-navigation-gate``)."""


def _gate(text: str) -> bool:
    """``--navigation-gate on|off`` as the setting's value."""
    if text not in GATE:
        raise argparse.ArgumentTypeError(f"{text!r} is not on or off")
    return GATE[text]


def _count(text: str) -> int:
    """A non-negative integer (``--max-failures 0``: no retry)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a non-negative integer")
    return value


def _parser() -> commandline.ArgumentParser:
    p = commandline.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    campaigns = "; ".join(f"{name}: {text}" for name, (text, _) in CAMPAIGNS.items())
    # argparse %-formats help strings: the campaigns' "20%" must reach it as "20%%".
    p.add_argument("campaigns", nargs="*", metavar="CAMPAIGN",
                   help="named experiments of the paper: " + campaigns.replace("%", "%%"))
    p.add_argument("--envs", nargs="+", choices=list(PRESETS), help="environments (a campaign's own by default)")
    p.add_argument("--methods", nargs="+", choices=ALL_METHODS,
                   help="methods (default dgcrl; the policy-gradient baselines pg-naive, robust, "
                        "adaptive, maml, llirl take only --tasks, --iterations, --hidden and --reward)")
    p.add_argument("--seeds", nargs="+", type=commandline.seed, help="seeds (default 6; a campaign: its own)")
    p.add_argument("--reset", nargs="+", choices=RESETS, help="dgcrl reset strategies to sweep")
    p.add_argument("--demos", nargs="+", type=commandline.fraction_or_path, help="initial sets to sweep: fractions or directories")
    p.add_argument("--curriculum", nargs="+", choices=CURRICULA, help="readings of Algorithm 1 to sweep")
    p.add_argument("--navigation-gate", nargs="+", type=_gate, metavar="on|off",
                   help="dgcrl under the released code's loop on navigation: with its gate (on, the "
                        "default) or every task guided (off, a diagnostic; the run command's "
                        "--no-navigation-gate)")
    p.add_argument("--gated-noise", nargs="+", choices=GATED_NOISES,
                   help="dgcrl under the released code's loop on navigation: how a gated task after "
                        "a guided one explores (carried, the default, or initial; the run command's "
                        "--gated-noise)")
    p.add_argument("--beta", nargs="+", choices=BETA_SCHEDULES, help="rollback schedules to sweep")
    p.add_argument("--noise", nargs="+", choices=NOISE_SCHEDULES, help="exploration noise schedules to sweep")
    p.add_argument("--noise-scale", nargs="+", choices=NOISE_SCALES,
                   help="noise scales to sweep (bound, absolute); a reference runs at each")
    p.add_argument("--tasks", type=commandline.positive_int, help="tasks per run (default 50)")
    p.add_argument("--episodes", type=commandline.positive_int, help="episodes per task (default: table A.1)")
    p.add_argument("--iterations", type=commandline.positive_int,
                   help="policy-gradient methods: iterations per task (default: the LLIRL scripts')")
    p.add_argument("--reward", choices=list(REWARD_TERMS),
                   help="policy-gradient methods on navigation: the reward variant (default authors)")
    p.add_argument("--hidden", nargs="+", type=commandline.positive_int, help="hidden widths (default 400 300)")
    p.add_argument("--backend", help="learner backend (default numpy)")
    p.add_argument("--device", help="device of the backend (cpu; cuda: one GPU per Ray task)")
    p.add_argument("--no-reference", action="store_true",
                   help="do not add the reference runs that forward transfer needs")
    p.add_argument("--out", type=Path, help="the sweep directory (required)")
    p.add_argument("--jobs", type=commandline.positive_int, default=os.cpu_count() or 1,
                   help="points at a time (default: the number of cores)")
    p.add_argument("--engine", choices=["local", "ray"], default="local",
                   help="local: a process per point on this machine (default); "
                        "ray: Ray tasks (the ray extra)")
    p.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--dry-run", action="store_true", help="list the points and their estimated cost, run nothing")
    p.add_argument("--retry-failed", action="store_true",
                   help="run failed and skipped points again (one whose checkpoint is damaged "
                        "starts over, its old run moved to RUN_DIR.damaged-N)")
    p.add_argument("--max-failures", type=_count, default=0, metavar="N",
                   help="run a failed point again, from its checkpoint, up to N more times (default 0)")
    p.add_argument("--timeout", type=commandline.positive_float, metavar="SECONDS",
                   help="stop a point running longer than this, as failed, counted from its "
                        "submission (on a Ray cluster with fewer free CPUs than --jobs, time "
                        "queued counts; default: no limit)")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    return p


def _common(args) -> dict:
    common = {"tasks": args.tasks, "episodes": args.episodes, "iterations": args.iterations,
              "reward": args.reward,
              "backend": args.backend,
              "device": args.device, "hidden": list(args.hidden) if args.hidden else None}
    return {k: v for k, v in common.items() if v is not None}


def grids(args) -> list[Grid]:
    """The grids the arguments describe: each campaign's, with --envs/--methods/--seeds
    replacing its own and the variant flags added to its variants; or one custom grid. A
    variant flag with one value sets it for every point instead (``--demos DIR``)."""
    unknown = [name for name in args.campaigns if name not in CAMPAIGNS]
    if unknown:
        raise RunError(f"unknown campaign {unknown[0]!r}; choose from {', '.join(CAMPAIGNS)}")
    swept = {VARIANT_FLAGS[flag]: tuple(getattr(args, flag)) for flag in VARIANT_FLAGS
             if getattr(args, flag)}
    # One value is a setting of every point that takes it; several make one variant each.
    variants = {k: v for k, v in swept.items() if len(v) > 1}
    common = {**_common(args), **{k: v[0] for k, v in swept.items() if len(v) == 1}}
    bases = [CAMPAIGNS[name][1] for name in args.campaigns] or [Grid(("navigation-v3",), ("dgcrl",), (6,))]
    if not args.campaigns and not args.envs:
        raise RunError("name a campaign or give --envs (and --methods, --seeds)")
    return [Grid(tuple(args.envs or base.envs), tuple(args.methods or base.methods),
                 tuple(args.seeds or base.seeds), {**base.variants, **variants}, {**base.common, **common},
                 base.with_reference and not args.no_reference) for base in bases]


def _definition(args, chosen: list[Grid]) -> dict:
    """What identifies the sweep (JSON as stored, so that a rerun compares equal)."""
    definition = {"campaigns": args.campaigns, "grids": [
        {"envs": g.envs, "methods": g.methods, "seeds": g.seeds, "variants": g.variants,
         "common": g.common, "with_reference": g.with_reference} for g in chosen]}
    return json.loads(json.dumps(definition))


def points_of(chosen: list[Grid]) -> list[Point]:
    """Every grid's points in order, each point once."""
    points: dict[str, Point] = {}
    for grid in chosen:
        for point in expand(grid):
            points.setdefault(point.id, point)
    return list(points.values())


def _dry_run(points: list[Point]) -> int:
    total = 0.0
    for point in points:
        minutes = cost.point_minutes(point.env, point.method, dict(point.common))
        total += minutes
        needs = f"  (after {', '.join(point.needs)})" if point.needs else ""
        print(f"{point.id:55s} {minutes / 60:6.2f} core-h{needs}")
    print(f"{len(points)} points, about {total / 60:.1f} core-hours (one BLAS thread each; "
          "figures: dgcrl_ref.sweep.cost)")
    return 0


def _status(argv: list[str]) -> int:
    """``sweep status DIR``."""
    p = commandline.ArgumentParser(prog=f"{PROG} status", description="What a sweep has done and "
                                   "has left, read from its files (its driver may be running elsewhere).")
    p.add_argument("dir", type=Path, metavar="DIR", help="the sweep directory (--out of the sweep)")
    print(status_text(SweepIndex.load(p.parse_args(argv).dir)), end="")
    return EXIT_OK


def _run(argv: list[str]) -> int:
    if argv[:1] == ["status"]:
        return _status(argv[1:])
    args = _parser().parse_args(argv)
    chosen = grids(args)
    points = points_of(chosen)
    if args.dry_run:
        return _dry_run(points)
    if args.out is None:
        raise RunError("--out DIR is required: the sweep directory")
    check(points, args.out)
    check_sweep_dir(args.out)  # before sweep.lock is made in a directory that is not a sweep's
    with SweepLock(args.out):
        index = open_index(args.out, _definition(args, chosen), points)
        for line in set_aside_damaged(index, index.refresh_from_runs(args.retry_failed)):
            print(f"{PROG}: {line}", file=sys.stderr)
        engine = make_engine(args.engine, args.jobs, args.address, gpu=args.device == "cuda")
        try:
            counts = drive(index, engine, args.jobs, Display(index, args.jobs, enabled=not args.quiet),
                           max_failures=args.max_failures, timeout=args.timeout)
        except KeyboardInterrupt:
            print(f"\n{PROG}: interrupted; finished points are kept and running ones resume from "
                  "their checkpoints: run the same command again to go on", file=sys.stderr)
            return EXIT_INTERRUPTED
        finally:
            engine.close()
    print(f"sweep {args.out}: {counts['done']} done, {counts['failed']} failed, "
          f"{counts['skipped']} skipped" + (" (see each failed point's run.log; "
                                            "--retry-failed runs them again)" if counts["failed"] else ""))
    return EXIT_OK if counts["failed"] == counts["skipped"] == 0 else EXIT_FAILED_POINTS


def main(argv: list[str]) -> int:
    return commandline.run_command(PROG, lambda: _run(argv))
