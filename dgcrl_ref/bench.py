"""Benchmark of the TD3 update: NumPy backend vs torch backend vs the bare matmuls.

    python -m dgcrl_ref.bench td3 [--preset navigation|hopper|half-cheetah|ant] [--threads 1 2]
        [--seconds S] [--batch B] [--hidden 400 300] [--obs O --act A] [--dtype float32]
        [--no-layer-norm]

Four parts are measured at each thread count, each in a fresh subprocess with
OMP/OPENBLAS/MKL_NUM_THREADS set (NumPy's BLAS reads them only at import; torch also gets
``torch.set_num_threads``):

- numpy: NumPy TD3 updates per second,
- torch: the torch backend's updates per second on CPU (if torch is installed),
- matmul: the exact matrix products of the NumPy update (:func:`td3_gemms`), timed alone and
  computed as the update computes them (:func:`dgcrl_ref.layers.matmul_into`),
- optimizer: the update's Adam steps and Polyak averages alone (per update: one critic step,
  and every ``policy_delay``-th update one actor step and one Polyak average).

"achieved" = matmul FLOPs of one update x NumPy updates/s; "fraction" = achieved / matmul rate,
the share of the update's time spent in matrix products. Short runs of the parts alternate
(``--repeats``) and the best of each counts, so that load from other processes disturbs the
comparison as little as possible.

A second table splits one update's time: matmul and optimizer as timed alone, and the rest
(the elementwise passes over activations -- bias, LayerNorm, ReLU, heads, loss -- and the cost
per NumPy call). It also prints how much the rest would have to shrink for the update to reach
60% of the matmul rate (issue #2's target).

For a preset's own shapes a fourth part, rollout, times one ``NumpyTD3.act`` on a single
observation (with exploration noise) and one step of the preset's environment, and the table is
followed by the estimated wall time of one paper-scale run at each thread count::

    U = 50 tasks x E episodes x 100 steps      (TD3 updates; E from dgcrl_ref.presets)
    time = U / (numpy upd/s) + 2 U (act + env step)

(each episode is rolled out twice, once for training and once for evaluation).

Before measuring, the 1-minute load average is read; when other processes keep more cores busy
than the largest thread count leaves free, a warning on stderr says the timings are suspect
(the benchmark's threads would take turns with them), and the output's last line records it.
Shapes whose networks or operands cannot fit in memory are refused first (exit code 2).

The other benchmarks: ``python -m dgcrl_ref.bench sweep`` (parallel sweep throughput,
:mod:`dgcrl_ref.sweep.bench`) and ``python -m dgcrl_ref.bench replay`` (replays recorded once
against replays per task on the locomotion envs, :mod:`dgcrl_ref.task_free_bench`).
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import time

import numpy as np

from dgcrl_ref import commandline, task_free_bench
from dgcrl_ref.errors import UsageError
from dgcrl_ref.presets import get_preset

PRESETS = {
    # obs/act sizes: SPEC.md section 1; batch: SPEC.md section 2, Hyperparameters (released code).
    "navigation": {"obs": 2, "act": 2, "batch": 128},
    "hopper": {"obs": 11, "act": 3, "batch": 16},
    "half-cheetah": {"obs": 17, "act": 6, "batch": 16},
    "ant": {"obs": 105, "act": 8, "batch": 16},
}
RUN_PRESETS = {"navigation": "navigation-v3", "hopper": "hopper", "half-cheetah": "half-cheetah", "ant": "ant"}
"""The :mod:`dgcrl_ref.presets` experiment whose run time is estimated for each shape preset."""
TASKS, STEPS = 50, 100
"""Tasks per run and steps per episode (SPEC.md conventions N and H)."""
PROG = "python -m dgcrl_ref.bench"
HIDDEN = (400, 300)
"""Paper table A.1."""


def td3_gemms(obs: int, act: int, hidden: tuple[int, ...], batch: int, policy_delay: int) -> list[tuple[str, int, int, int]]:
    """The matrix products of ``policy_delay`` NumPy TD3 updates (one actor cycle).

    Each entry ``(kind, rows, cols, inner)``: "fwd" is x W^T (B, in) x (in, out), "dW" is
    dz^T h (out, B) x (B, in), "dx" is dz W (B, out) x (out, in) -- the products of
    :meth:`dgcrl_ref.mlp.MLP.forward` / ``backward``, in the order :class:`NumpyTD3` runs them.
    """
    actor, critic = (obs, *hidden, act), (obs + act, *hidden, 1)

    def forward(sizes):
        return [("fwd", batch, sizes[i + 1], sizes[i]) for i in range(len(sizes) - 1)]

    def backward(sizes, param_grads, input_grad):
        gemms = []
        for i in range(len(sizes) - 2, -1, -1):
            if param_grads:
                gemms.append(("dW", sizes[i + 1], sizes[i], batch))
            if i > 0 or input_grad:
                gemms.append(("dx", batch, sizes[i], sizes[i + 1]))
        return gemms

    # per critic update: pi'(s'), Q1' and Q2'(s', a'), Q1 and Q2(s, a) forward; Q1, Q2 backward
    critic_update = forward(actor) + 4 * forward(critic) + 2 * backward(critic, True, False)
    actor_update = forward(actor) + forward(critic) + backward(critic, False, True) + backward(actor, True, False)
    return policy_delay * critic_update + actor_update


def _gemm_operands(gemms, dtype, rng):
    """Arrays in the layouts the MLP uses: W (out, in) row-major, transposed views as there.

    Products of the same kind and shape share their arrays, so the reference runs from warm
    caches: it is the machine's best rate for these shapes, which is what the update is held
    to (distinct arrays for each product made the reference stream from memory and run slower
    whenever other processes loaded the machine, flattering the fraction).
    """
    ops, made = [], {}
    for gemm in gemms:
        if gemm not in made:
            made[gemm] = _gemm_operand(*gemm, dtype, rng)
        ops.append(made[gemm])
    return ops


def _gemm_operand(kind, rows, cols, inner, dtype, rng):
    if kind == "fwd":  # x (B, in) @ W(out, in).T
        a, b = rng.standard_normal((rows, inner)), rng.standard_normal((cols, inner)).T
    elif kind == "dW":  # dz(B, out).T @ h (B, in)
        a, b = rng.standard_normal((inner, rows)).T, rng.standard_normal((inner, cols))
    else:  # dz (B, out) @ W (out, in)
        a, b = rng.standard_normal((rows, inner)), rng.standard_normal((inner, cols))
    return a.astype(dtype), b.astype(dtype), np.empty((rows, cols), dtype)


def _worker(args) -> float | tuple[float, float]:
    """Rate of one part in this process: updates/s ("numpy", "torch", "optimizer") or actor
    cycles/s ("matmul", the products of ``policy_delay`` updates), in a process whose
    thread count the environment fixed. numpy and torch never share a process: their thread
    pools (OpenBLAS, OpenMP) spin-wait and would starve each other on few cores.
    The "rollout" part returns (act, env step) in seconds per call instead."""
    from dgcrl_ref.learner import TD3Config
    from dgcrl_ref.layers import matmul_into

    rng = np.random.default_rng(0)
    config = TD3Config(hidden=tuple(args.hidden), layer_norm=args.layer_norm, dtype=args.dtype)
    if args.part == "rollout":
        return _rollout_costs(args, config, rng)
    if args.part == "matmul":
        gemms = td3_gemms(args.obs, args.act, tuple(args.hidden), args.batch, config.policy_delay)
        operands = _gemm_operands(gemms, np.dtype(args.dtype), rng)

        def run():
            for a, b, out in operands:
                matmul_into(a, b, out)

        return _best_rate(run, 1, args.seconds)  # actor cycles per second
    if args.part == "optimizer":
        return _optimizer_rate(args, config, rng)
    if args.part == "torch":
        import torch
        from dgcrl_torch import TorchTD3 as Backend

        torch.set_num_threads(args.threads)
    else:
        from dgcrl_ref.td3 import NumpyTD3 as Backend
    learner = Backend(args.obs, args.act, 1.0, config, rng)
    batches = _random_batches(args, 2 * config.policy_delay, rng)

    def run():
        for batch in batches:
            learner.update(batch)

    return _best_rate(run, len(batches), args.seconds)


def _random_batches(args, n: int, rng: np.random.Generator) -> list:
    """``n`` minibatches of random transitions at the measured shapes (5% terminal)."""
    from dgcrl_ref.learner import Batch

    B = args.batch
    return [
        Batch(
            obs=rng.standard_normal((B, args.obs)),
            action=rng.uniform(-1, 1, (B, args.act)),
            reward=rng.standard_normal(B),
            next_obs=rng.standard_normal((B, args.obs)),
            terminated=(rng.random(B) < 0.05).astype(np.float64),
        )
        for _ in range(n)
    ]


def _optimizer_rate(args, config, rng: np.random.Generator) -> float:
    """Updates per second if an update were only its Adam steps and Polyak average."""
    from dgcrl_ref.td3 import NumpyTD3

    learner = NumpyTD3(args.obs, args.act, 1.0, config, rng)
    delay = config.policy_delay
    for batch in _random_batches(args, delay, rng):  # real gradients in both optimisers' buffers
        learner.update(batch)

    def run():
        for _ in range(delay):
            learner.critic_optimizer.step()
        learner.actor_optimizer.step()
        learner._polyak_update()

    return _best_rate(run, delay, args.seconds)


def _rollout_costs(args, config, rng: np.random.Generator) -> tuple[float, float]:
    """Seconds per act() call (one observation, exploration noise on) and per env.step()."""
    import gymnasium

    import dgcrl_ref  # noqa: F401  (registers the environments)
    from dgcrl_ref.learner import action_bound
    from dgcrl_ref.td3 import NumpyTD3

    env = gymnasium.make(get_preset(RUN_PRESETS[args.preset]).env_id)
    obs, _ = env.reset(seed=0)
    learner = NumpyTD3(env.observation_space.shape[0], env.action_space.shape[0],
                       action_bound(env.action_space), config, rng)
    actions = [learner.act(obs, noise_std=0.1) for _ in range(STEPS)]

    def act():
        for _ in range(STEPS):
            learner.act(obs, noise_std=0.1)

    def step():  # one episode of the recorded actions (H = 100 steps, then reset)
        env.reset(seed=0)
        for action in actions:
            env.step(action)

    return 1 / _best_rate(act, STEPS, args.seconds / 2), 1 / _best_rate(step, STEPS, args.seconds / 2)


def _best_rate(run, multiplicity: int, seconds: float, rounds: int = 3) -> float:
    """Best of ``rounds`` timing rounds of ``run()`` calls/s, times its multiplicity."""
    run()  # warm up: work buffers, thread pools, caches
    best = 0.0
    for _ in range(rounds):
        calls, start = 0, time.perf_counter()
        while (elapsed := time.perf_counter() - start) < seconds / rounds or calls == 0:
            run()
            calls += 1
        best = max(best, calls * multiplicity / elapsed)
    return best


def _run_part(args, threads: int, part: str, seconds: float) -> list[float]:
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = str(threads)
    argv = [sys.executable, "-m", "dgcrl_ref.bench", "td3-worker", "--part", part, "--threads", str(threads)]
    argv += ["--preset", args.preset]
    argv += ["--seconds", str(seconds), "--batch", str(args.batch), "--obs", str(args.obs)]
    argv += ["--act", str(args.act), "--dtype", args.dtype, "--hidden", *map(str, args.hidden)]
    argv += [] if args.layer_norm else ["--no-layer-norm"]
    out = subprocess.run(argv, env=env, check=True, capture_output=True, text=True).stdout
    return [float(v) for v in out.strip().splitlines()[-1].split()]


def _measure(args, threads: int) -> dict:
    """Alternate short subprocess runs of the parts and keep each part's best (load noise)."""
    parts = ["numpy", "matmul", "optimizer"] + (["torch"] if importlib.util.find_spec("torch") else [])
    best = dict.fromkeys(parts, 0.0)
    for _ in range(args.repeats):
        for part in parts:
            best[part] = max(best[part], _run_part(args, threads, part, args.seconds / (args.repeats * len(parts)))[0])
    rollout = None
    if _preset_shapes(args):
        rollout = _run_part(args, threads, "rollout", args.seconds / len(parts))
    from dgcrl_ref.learner import TD3Config

    delay = TD3Config().policy_delay
    gemms = td3_gemms(args.obs, args.act, tuple(args.hidden), args.batch, delay)
    flops_per_update = sum(2 * rows * cols * inner for _, rows, cols, inner in gemms) / delay
    return {
        "threads": threads,
        "numpy": best["numpy"],
        "torch": best.get("torch"),
        "flops_per_update": flops_per_update,
        "matmul_gflops": best["matmul"] * flops_per_update * delay / 1e9,
        "optimizer": best["optimizer"],  # updates/s of the Adam and Polyak part alone
        "rollout": rollout,  # (act, env step) seconds, or None
    }


def _preset_shapes(args) -> bool:
    """Whether the measured shapes are the preset's (then a run-time estimate makes sense)."""
    shapes = all(getattr(args, key) == value for key, value in PRESETS[args.preset].items())
    return shapes and tuple(args.hidden) == HIDDEN


def _table(args, results: list[dict]) -> str:
    lines = [
        f"TD3 update, obs {args.obs}, act {args.act}, hidden {list(args.hidden)}, batch {args.batch}, "
        f"{args.dtype}, LayerNorm {'on' if args.layer_norm else 'off'}; "
        f"{results[0]['flops_per_update'] / 1e6:.1f} MFLOP of matmuls per update",
        f"{'threads':>7} {'numpy upd/s':>12} {'torch upd/s':>12} {'numpy/torch':>12} "
        f"{'achieved GF/s':>14} {'matmul GF/s':>12} {'fraction':>9}",
    ]
    for r in results:
        achieved = r["numpy"] * r["flops_per_update"] / 1e9
        torch_rate = f"{r['torch']:12.1f}" if r["torch"] else f"{'-':>12}"
        ratio = f"{r['numpy'] / r['torch']:12.2f}" if r["torch"] else f"{'-':>12}"
        lines.append(
            f"{r['threads']:>7} {r['numpy']:12.1f} {torch_rate} {ratio} "
            f"{achieved:14.1f} {r['matmul_gflops']:12.1f} {achieved / r['matmul_gflops']:9.2f}"
        )
    lines += _split_table(results)
    preset = RUN_PRESETS[args.preset]
    episodes = get_preset(preset).episodes
    for r in results:
        if r["rollout"] is None:
            continue
        act, step = r["rollout"]
        updates = TASKS * episodes * STEPS
        learning, rollouts = updates / r["numpy"], 2 * updates * (act + step)
        lines.append(
            f"paper-scale {preset} run, {r['threads']} thread(s): {updates:,} updates "
            f"({TASKS} tasks x {episodes} episodes x {STEPS} steps) at {r['numpy']:.0f}/s = "
            f"{learning / 60:.1f} min, + {2 * updates:,} x (act {act * 1e6:.1f} us + env step "
            f"{step * 1e6:.1f} us) = {rollouts / 60:.1f} min; total {(learning + rollouts) / 60:.1f} min"
        )
    return "\n".join(lines)


TARGET_FRACTION = 0.6
"""Issue #2: the NumPy update should reach 60% of the matmul rate."""


def _split_table(results: list[dict]) -> list[str]:
    """One update's milliseconds: matmul and optimizer timed alone, the rest by difference."""
    lines = [
        f"{'threads':>7} {'ms/update':>10} {'matmul':>8} {'optimizer':>10} {'rest':>8}   "
        f"rest at {TARGET_FRACTION:.0%} of the matmul rate"
    ]
    for r in results:
        total = 1e3 / r["numpy"]
        matmul = 1e3 * r["flops_per_update"] / (r["matmul_gflops"] * 1e9)
        optimizer = 1e3 / r["optimizer"]
        rest = total - matmul - optimizer
        rest_at_target = matmul / TARGET_FRACTION - matmul - optimizer
        budget = (
            f"{rest_at_target:.3f} ms ({rest_at_target / rest:.0%} of now)"
            if rest_at_target > 0
            else "none: the optimizer alone takes longer"
        )
        lines.append(f"{r['threads']:>7} {total:10.3f} {matmul:8.3f} {optimizer:10.3f} {rest:8.3f}   {budget}")
    return lines


def worker_memory(args) -> int:
    """Bytes the largest part's worker holds (the parts run one at a time, each in its own
    process): the learner and its minibatches, or the matmul operands. Checked before any
    worker starts, so that shapes too large are one line, not a worker's MemoryError."""
    from dgcrl_ref.learner import TD3Config
    from dgcrl_ref.td3 import network_memory

    config = TD3Config(hidden=tuple(args.hidden), layer_norm=args.layer_norm, dtype=args.dtype)
    batches = 2 * config.policy_delay * args.batch * (2 * args.obs + args.act + 2) * 8
    learner = network_memory(args.obs, args.act, config, args.batch) + batches
    gemms = set(td3_gemms(args.obs, args.act, tuple(args.hidden), args.batch, config.policy_delay))
    operands = sum(rows * inner + inner * cols + rows * cols for _, rows, cols, inner in gemms)
    return max(learner, operands * np.dtype(args.dtype).itemsize)


def machine_load() -> float | None:
    """The 1-minute load average: processes running or waiting for a core (None where the
    system keeps none)."""
    try:
        return os.getloadavg()[0]
    except (OSError, AttributeError):
        return None


def load_warning(load: float | None, cores: int, threads: int) -> str | None:
    """A warning when other processes already keep more than the cores the benchmark leaves
    free busy: they would take turns with its threads, and its timings would measure the load."""
    if load is None or load <= cores - threads:
        return None
    return (f"{PROG}: warning: the 1-minute load is {load:.2f} on {cores} cores, more than the "
            f"{max(cores - threads, 0)} that {threads} thread(s) leave free; the timings are suspect")


def _check_machine(threads: int) -> str:
    """Warn on stderr when the machine is busy; the load line the output records."""
    load, cores = machine_load(), os.cpu_count() or 1
    warning = load_warning(load, cores, threads)
    if warning:
        print(warning, file=sys.stderr)
    return (f"load before measuring: {load:.2f} (1-minute average) on {cores} cores"
            if load is not None else "load before measuring: unknown")


def _shape_options(parser: argparse.ArgumentParser) -> None:
    """The options of the TD3 benchmark that its workers take too."""
    parser.add_argument("--preset", choices=sorted(PRESETS), default="navigation")
    parser.add_argument("--threads", type=commandline.positive_int, nargs="+", default=[1, 2])
    parser.add_argument("--seconds", type=commandline.positive_float, default=10.0,
                        help="measuring time per thread count")
    parser.add_argument("--batch", type=commandline.positive_int, help="default: the preset's")
    parser.add_argument("--hidden", type=commandline.positive_int, nargs="+", default=list(HIDDEN))
    parser.add_argument("--obs", type=commandline.positive_int, help="default: the preset's")
    parser.add_argument("--act", type=commandline.positive_int, help="default: the preset's")
    parser.add_argument("--dtype", choices=["float32", "float64"], default="float32")
    parser.add_argument("--no-layer-norm", dest="layer_norm", action="store_false")


def _parser() -> commandline.ArgumentParser:
    parser = commandline.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="what", required=True, parser_class=commandline.ArgumentParser)
    td3 = sub.add_parser("td3", help="the TD3 update (this module's docstring)")
    _shape_options(td3)
    td3.add_argument("--repeats", type=commandline.positive_int, default=3,
                     help="alternating runs of each part")
    sweep = sub.add_parser("sweep", help="parallel sweep throughput (dgcrl_ref.sweep.bench)")
    sweep.add_argument("--points", type=commandline.positive_int, default=4,
                       help="points of the throughput grid (default 4)")
    task_free_bench.add_parser(sub)
    worker = sub.add_parser("td3-worker", help="internal: one part of td3, in this process")
    _shape_options(worker)
    worker.add_argument("--part", choices=["numpy", "torch", "matmul", "optimizer", "rollout"],
                        required=True)
    return parser


def main(argv: list[str] | None = None) -> int:
    """``python -m dgcrl_ref.bench``; exit codes as every command (:mod:`dgcrl_ref.errors`)."""
    return commandline.run_command(PROG, lambda: _main(argv))


def _main(argv: list[str] | None) -> int:
    args = _parser().parse_args(argv)
    if args.what == "replay":
        load = _check_machine(1)
        try:
            print(task_free_bench.table(args.env, args.demos, args.tasks))
        except ImportError as err:  # MuJoCo missing: the env's message says what to install
            raise UsageError(str(err)) from err
        print(load)
        return 0
    if args.what == "sweep":
        from dgcrl_ref.sweep import bench

        load = _check_machine(os.cpu_count() or 1)  # its fastest leg runs --jobs <cores>
        code = bench.main(points=args.points)
        print(load)
        return code
    for key, value in PRESETS[args.preset].items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    if args.what == "td3-worker":
        args.threads = args.threads[0]
        result = _worker(args)
        print(*(result if isinstance(result, tuple) else (result,)))
        return 0
    too_large = commandline.too_large({"worker": worker_memory(args)})
    if too_large:
        raise UsageError(f"one benchmark worker {too_large}; lower --hidden or --batch")
    load = _check_machine(max(args.threads))
    print(_table(args, [_measure(args, t) for t in args.threads]))
    print(load)
    return 0


if __name__ == "__main__":
    sys.exit(main())
