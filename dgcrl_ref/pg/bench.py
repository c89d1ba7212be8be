"""Cost of the policy-gradient baselines: where a run's time goes, and a full run's estimate.

    python -m dgcrl_ref.pg.bench [--env navigation-v3] [--methods ...] [--iterations K]

For each method one loop is made on the env's first task with K iterations (and K of pre- or
meta-training), its :meth:`~dgcrl_ref.pg.task_loop.TaskLoop.prepare` and one task timed in CPU
seconds of this process at one BLAS thread (``time.process_time``: other processes' load counts
only through shared caches), the task's training split into rollouts (``sample_batch``) and
updates. A full run is then estimated as

    full = prepare x I / K + N (train x I / K + 2 eval)     (N = 50 tasks, I = the LLIRL
                                                             scripts' iterations)

with eval one evaluation (16 rollouts; each task has two). LLIRL's prepare is its clustering,
which does not scale with I: it counts once per task (one task's, times N).
"""
from __future__ import annotations

import time

import numpy as np

from dgcrl_ref import commandline
from dgcrl_ref.errors import EXIT_OK
from dgcrl_ref.pg import protocol
from dgcrl_ref.pg.config import DEFAULT_TASKS, PG_METHODS, resolve_pg_config
from dgcrl_ref.presets import PRESETS

PROG = "python -m dgcrl_ref.pg.bench"


class _Timer:
    """CPU seconds spent inside the wrapped functions."""

    def __init__(self):
        self.seconds = 0.0

    def wrap(self, fn):
        def timed(*args, **kwargs):
            started = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds += time.process_time() - started
        return timed


def measure(env: str, method: str, iterations: int) -> dict[str, float]:
    """CPU seconds of prepare, of one task's training and its evaluation, for K = ``iterations``,
    at one BLAS thread (as a sweep runs; more threads would also count their busy-waiting)."""
    from threadpoolctl import threadpool_limits

    config = resolve_pg_config(env, method, 0, tasks=1, iterations=iterations)
    rollouts, evaluation = _Timer(), _Timer()
    real = protocol.sample_batch
    protocol.sample_batch = rollouts.wrap(real)
    try:
        with threadpool_limits(limits=1):
            loop = config.make_loop()
            loop.evaluator = evaluation.wrap(loop.evaluator)  # learn() only calls it (result() is not run)
            started = time.process_time()
            loop.prepare()
            prepare = time.process_time() - started
            rollouts.seconds = 0.0
            started = time.process_time()
            loop.learn(0)
            task = time.process_time() - started
    finally:
        protocol.sample_batch = real
    train = task - evaluation.seconds
    scale = resolve_pg_config(env, method, 0).iterations / iterations
    # LLIRL's prepare clusters the one task: once per task, whatever the iterations
    per_task_fixed = prepare if method == "llirl" else 0.0
    full = ((prepare - per_task_fixed) * scale
            + DEFAULT_TASKS * (train * scale + 2 * evaluation.seconds + per_task_fixed))
    return {"prepare_s": prepare, "iteration_s": train / iterations,
            "rollout_share": (rollouts.seconds - evaluation.seconds) / train,
            "full_run_min": full / 60}


def _parser() -> commandline.ArgumentParser:
    p = commandline.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="navigation-v3", choices=list(PRESETS))
    p.add_argument("--methods", nargs="+", default=list(PG_METHODS), choices=PG_METHODS)
    p.add_argument("--iterations", type=commandline.positive_int, default=5,
                   help="K, iterations timed per task and of pre-/meta-training (default 5)")
    return p


def _main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    print(f"{args.env}, K = {args.iterations} iterations timed, CPU seconds of this process")
    print("| method | prepare (s) | one iteration (s) | rollouts' share | full run (min, estimated) |")
    print("|---|---:|---:|---:|---:|")
    for method in args.methods:
        m = measure(args.env, method, args.iterations)
        print(f"| {method} | {m['prepare_s']:.2f} | {m['iteration_s']:.3f} | {100 * m['rollout_share']:.0f} % "
              f"| {m['full_run_min']:.1f} |")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    import sys

    return commandline.run_command(PROG, lambda: _main(list(sys.argv[1:] if argv is None else argv)))


if __name__ == "__main__":
    raise SystemExit(main())
