"""Command line: ``python -m dgcrl_ref ENV [options]``, ``... report``, ``... sweep``,
``... build-demos``, ``... rerun``.

Exit codes (:mod:`dgcrl_ref.errors`): 0 done; 2 bad input, with one message, before any work
starts; 3 (``sweep`` only) some points failed; 130 Ctrl-C, with the command that resumes the run;
1 a bug, with its traceback.
"""
from __future__ import annotations

import shlex
import sys
from pathlib import Path

from dgcrl_ref import checkpoint
from dgcrl_ref.commandline import (ArgumentParser, fraction_or_path, os_error_message, positive_int,
                                   run_command, seed)
from dgcrl_ref.config import DEFAULTS, METHODS, RunConfig, RunError, flag, resolve_config
from dgcrl_ref.curriculum import CURRICULA, GATED_NOISES, RESETS
from dgcrl_ref.learner import DTYPES, NOISE_SCALES, available_backends
from dgcrl_ref.schedule import BETA_SCHEDULES, NOISE_SCHEDULES
from dgcrl_ref.envs.navigation import REWARD_TERMS
from dgcrl_ref.episode_log import check_tensorboard, episodes_logged
from dgcrl_ref.initial_demos import SHIPPED_SETS
from dgcrl_ref.errors import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE
from dgcrl_ref.methods import per_task
from dgcrl_ref.pg.config import PG_METHODS, PGConfig, resolve_pg_config
from dgcrl_ref.presets import PRESETS

PROG = "python -m dgcrl_ref"
QUICK = {"tasks": 3, "episodes": 10}
"""``--quick``: 3 tasks of 10 episodes, a smoke run of about a minute on 2 CPU cores."""


def run_parser() -> ArgumentParser:
    p = ArgumentParser(
        prog=PROG,
        description="Run the paper's continual-learning protocol on one environment "
                    "(50 tasks, table A.1 hyperparameters). Other commands: "
                    "'report RUN_DIR...' (tables and plots), 'sweep ...' (many runs in parallel), "
                    "'build-demos ENV' (initial demonstrations), "
                    "'rerun RUN_DIR --out DIR' (run again what a run directory records).")
    p.add_argument("env", choices=list(PRESETS), help="environment of the task sequence")
    p.add_argument("--method", default="dgcrl", choices=METHODS + PG_METHODS,
                   help="dgcrl (default); naive: one TD3 through all tasks; reference: TD3 from "
                        "scratch per task (FT baseline); itr/etr: execute the best demonstration "
                        "of the initial / a DGCRL-grown repository, no learning; the paper's "
                        "policy-gradient baselines (LLIRL code): pg-naive, robust, adaptive, "
                        "maml, llirl")
    p.add_argument("--seeds", type=seed, nargs="+", default=[6],
                   help="run seeds, non-negative integers, one run each (paper: 6 14 20 202 405); default 6")
    p.add_argument("--tasks", type=positive_int, help=f"number of tasks N (default {DEFAULTS['tasks']})")
    p.add_argument("--episodes", type=positive_int, help="episodes per task E (default: table A.1)")
    p.add_argument("--iterations", type=positive_int,
                   help="policy-gradient methods: iterations of 16 rollouts per task, and of "
                        "pre-/meta-training (default: the LLIRL scripts', 100 navigation, 200 "
                        "hopper, 500 half-cheetah and ant)")
    p.add_argument("--reward", choices=list(REWARD_TERMS),
                   help="policy-gradient methods on navigation: the reward variant (default "
                        "authors, the environment of every other method; llirl: LLIRL's, which "
                        "the paper's baseline numbers came from; SPEC.md section 2)")
    p.add_argument("--reset", choices=RESETS,
                   help=f"dgcrl's learner reset at each task (default {DEFAULTS['reset']})")
    p.add_argument("--demos", type=fraction_or_path,
                   help="initial repository (default: the set named 'default' shipped with "
                        "the package): a shipped set by name "
                        f"({', '.join(repr(name) for name in SHIPPED_SETS)}), a directory (a "
                        "repository or a run directory holding repository/), or a fraction in "
                        "(0,1] of the 'default' set; for etr: the DGCRL run directory whose grown "
                        "repository to execute")
    p.add_argument("--beta", dest="beta_schedule", choices=BETA_SCHEDULES,
                   help="rollback threshold schedule: paper (the paper's text: 1.3/0.7 to 1 at "
                        "75%%), fixed (1.2, released navigation code) or one (beta = 1: with "
                        "--curriculum paper, Algorithm 1's line 11 as printed); default fixed "
                        "for the released code's loop on navigation, else "
                        f"{DEFAULTS['beta_schedule']}")
    p.add_argument("--curriculum", choices=CURRICULA,
                   help="reading of Algorithm 1: released-code (the released code's loop: a test "
                        "every 100 steps, better rollouts become the guide), per-episode (the "
                        "released code's two tests once per episode; runs before 2026-12-19) or "
                        "paper (Algorithm 1 with the text's beta: one test r > beta r_thr, h "
                        "from H, the guide fixed per task; add --beta one for the printed "
                        f"r > r_thr); default {DEFAULTS['curriculum']}; SPEC.md section 3")
    p.add_argument("--no-navigation-gate", dest="navigation_gate", action="store_false", default=None,
                   help="guide every navigation task: the released code's loop without its gate "
                        "(a task whose best demonstration returns -25 or less otherwise trains "
                        "plain TD3); a diagnostic, --curriculum released-code only; SPEC.md section 3")
    p.add_argument("--gated-noise", choices=GATED_NOISES,
                   help="how a gated navigation task after a guided one explores: carried (the "
                        "noise the released code's agent keeps from the guided task, its "
                        "schedule's last value 0.01; the default) or initial (table A.1's 0.05, as "
                        "the reference); a diagnostic, --curriculum released-code on navigation "
                        "with the gate only; SPEC.md section 3")
    p.add_argument("--noise", dest="noise_schedule", choices=NOISE_SCHEDULES,
                   help="exploration noise: constant (table A.1) or schedule (0.08 - 0.07 e/E, "
                        "released navigation code); default schedule for the released code's "
                        f"loop on navigation, else {DEFAULTS['noise_schedule']}")
    p.add_argument("--noise-scale", choices=NOISE_SCALES,
                   help="how the noise values are read: bound (fractions of the action bound) or "
                        "absolute (action units, as the released code adds them; on navigation, "
                        f"whose bound is 0.1, ten times more noise); default {DEFAULTS['noise_scale']}; "
                        "SPEC.md, deviations")
    p.add_argument("--backend", help=f"learner backend: {', '.join(available_backends())} "
                                    f"(default {DEFAULTS['backend']})")
    p.add_argument("--device", help=f"device for backends that have one (default {DEFAULTS['device']}; cuda)")
    p.add_argument("--dtype", choices=DTYPES, help="network arithmetic (default float32; the policy-gradient "
                   "baselines float64, adaptive float32)")
    p.add_argument("--hidden", type=positive_int, nargs="+",
                   help="hidden widths (default 400 300, table A.1)")
    p.add_argument("--out", type=Path,
                   help="output directory (default runs/ENV/METHOD, with --quick runs/quick/ENV/METHOD); "
                        "one seed_<s>/ folder per seed")
    p.add_argument("--resume", action="store_true",
                   help="continue the runs in --out from their last checkpoint")
    p.add_argument("--quick", action="store_true",
                   help="smoke test: 3 tasks x 10 episodes (about a minute)")
    p.add_argument("--tensorboard", type=Path, metavar="DIR",
                   help="also write the per-episode trace as TensorBoard scalars under DIR/seed_<s> "
                        "(needs the tensorboard extra)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


TD3_ONLY = ("episodes", "reset", "demos", "beta_schedule", "curriculum", "noise_schedule", "noise_scale", "backend",
            "device", "tensorboard", "navigation_gate", "gated_noise")
"""Options of the TD3 methods that a policy-gradient method does not take (``--dtype`` it takes:
float64, or for adaptive float32 too; :func:`dgcrl_ref.pg.config.validate`)."""


def _pg_configs(args) -> list[PGConfig]:
    given = [name for name in TD3_ONLY if getattr(args, name) is not None]
    if given:
        names = ", ".join(flag(n) for n in given)
        raise RunError(f"{args.method} is a policy-gradient method: it takes no {names}"
                       + (" (use --iterations)" if "episodes" in given else ""))
    iterations = args.iterations or (QUICK["episodes"] if args.quick else None)
    tasks = args.tasks or (QUICK["tasks"] if args.quick else None)
    return [resolve_pg_config(args.env, args.method, s, tasks=tasks, iterations=iterations,
                              hidden=tuple(args.hidden) if args.hidden else None,
                              reward=args.reward, dtype=args.dtype) for s in args.seeds]


def _configs(args) -> list[RunConfig]:
    if len(set(args.seeds)) != len(args.seeds):
        raise RunError("--seeds lists a seed twice")
    if args.method in PG_METHODS:
        return _pg_configs(args)
    if args.iterations is not None:
        raise RunError(f"--iterations is for the policy-gradient methods; {args.method} takes --episodes")
    if args.reward is not None:
        raise RunError(f"--reward is for the policy-gradient methods; {args.method} runs the "
                       "authors' reward")
    overrides = {
        "tasks": args.tasks, "episodes": args.episodes, "reset": args.reset,
        "beta_schedule": args.beta_schedule, "noise_schedule": args.noise_schedule,
        "curriculum": args.curriculum, "noise_scale": args.noise_scale,
        "navigation_gate": args.navigation_gate, "gated_noise": args.gated_noise,
        "backend": args.backend, "device": args.device, "dtype": args.dtype,
        "hidden": tuple(args.hidden) if args.hidden else None,
    }
    if args.quick:
        for key, value in QUICK.items():
            overrides[key] = overrides[key] or value
    if isinstance(args.demos, float):
        overrides["demo_fraction"] = args.demos
    elif args.demos in SHIPPED_SETS:
        overrides["demos"] = None if args.demos == "default" else args.demos
    elif args.demos is not None:
        overrides["demos"] = str(Path(args.demos).resolve())
    return [resolve_config(args.env, args.method, s, **overrides) for s in args.seeds]


def default_out(args) -> Path:
    """runs/ENV/METHOD, or runs/quick/ENV/METHOD for --quick (so a smoke run never meets a full one)."""
    return Path("runs", *(["quick"] if args.quick else []), args.env, args.method)


def _check_all(configs: list[RunConfig], out: Path, resume: bool) -> None:
    """Every check of every seed's run, before any of them starts."""
    from dgcrl_ref.methods import check_run_dir
    from dgcrl_ref.runner import holds_run

    for config in configs:
        check_run_dir(config, out / f"seed_{config.seed}", resume)
    if resume and not any(holds_run(out / f"seed_{c.seed}") for c in configs):
        seeds = " ".join(str(c.seed) for c in configs)
        raise RunError(f"nothing to resume: {out} holds no run of seed(s) {seeds}; check --out, "
                       "or drop --resume to start new runs")


def main_run(argv: list[str]) -> int:
    from dgcrl_ref.methods import run
    from dgcrl_ref.progress import Progress

    args = run_parser().parse_args(argv)
    out = args.out or default_out(args)
    configs = _configs(args)
    _check_all(configs, out, args.resume)
    if args.tensorboard is not None:
        check_tensorboard()
    total = sum(c.tasks * per_task(c) for c in configs)
    progress = Progress(total, enabled=not args.quiet)
    command = f"{PROG} {shlex.join(argv)}"
    resume_command = command if args.resume else f"{command} --resume"
    for config in configs:
        run_dir = out / f"seed_{config.seed}"
        try:
            board = None if args.tensorboard is None else args.tensorboard / f"seed_{config.seed}"
            summary = run(config, run_dir, resume=args.resume, progress=progress, command=command,
                          tensorboard=board)
        except KeyboardInterrupt:
            progress.message(_stopped(config, run_dir, "interrupted") + f". Resume with: {resume_command}",
                             always=True)
            return EXIT_INTERRUPTED
        except OSError as err:
            progress.message(f"{PROG}: error: {os_error_message(err)}. "
                             + _stopped(config, run_dir, "stopped") + f". Resume with: {resume_command}",
                             always=True)
            return EXIT_USAGE
        progress.message(f"[{config.method} seed {config.seed}] done: AP {summary['average_performance']:.3f}, "
                         f"forgetting {summary['forgetting']:.3f}, {summary['wall_time_s']:.0f} s -> {run_dir}")
    return EXIT_OK


def _stopped(config: RunConfig | PGConfig, run_dir: Path, how: str) -> str:
    """What a stopped run kept, what it lost and where a resume goes on: checkpoints are written
    once per task, so the episodes of the task under way are lost and that task starts over."""
    done = checkpoint.tasks_done(run_dir / "checkpoint")
    who = f"{how}: {config.method} seed {config.seed}"
    if done == config.tasks:
        return (f"{who} stopped in its final evaluation; every task is kept in "
                f"{run_dir / 'checkpoint'}; a resume redoes only the evaluation")
    lost = episodes_logged(run_dir, done)
    kept = (f"the checkpoint after task {done} is kept in {run_dir / 'checkpoint'}" if done
            else "no task had finished, so it starts over")
    unit = "iteration" if isinstance(config, PGConfig) else "episode"
    return (f"{who} stopped in task {done + 1}/{config.tasks} with {lost} of its {per_task(config)} "
            f"{unit}s done, which are lost (checkpoints are per task); {kept}; a resume restarts "
            f"at task {done + 1}, {unit} 1")


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "report":
        from dgcrl_ref import report

        return report.main(argv[1:])
    if argv and argv[0] == "sweep":
        from dgcrl_ref.sweep.cli import main as sweep_main

        return sweep_main(argv[1:])
    if argv and argv[0] == "rerun":
        from dgcrl_ref import rerun

        return rerun.main(argv[1:])
    if argv and argv[0] == "build-demos":
        from dgcrl_ref import initial_demos

        return initial_demos.main(argv[1:])
    return run_command(PROG, lambda: main_run(argv))
