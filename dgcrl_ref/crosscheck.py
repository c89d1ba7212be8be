"""Check another TD3 implementation against ours with a recorded stream of updates.

``record`` runs our NumPy TD3 in float64 from a seeded start on a stream of synthetic batches
and smoothing noise, and saves everything a third party needs into one ``.npz``: the initial
parameters (PyTorch layout, names as :mod:`dgcrl_ref.td3_params`), every batch, every noise draw, and
our parameters, target parameters and Adam moments after the last update. ``replay`` feeds the
same stream to any :class:`~dgcrl_ref.learner.Learner` and reports the largest difference per
array. SPEC.md section 6 has the recipe.

    python -m dgcrl_ref.crosscheck record stream.npz [--updates 200] [--preset navigation]
    python -m dgcrl_ref.crosscheck replay stream.npz --backend torch
    python -m dgcrl_ref.crosscheck curriculum progress.csv --curriculum per-episode --delta-h 5

``curriculum`` checks another implementation's curriculum decisions instead
(:mod:`dgcrl_ref.curriculum_check`): exit 0 when they agree with ours, 1 when they differ.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from dgcrl_ref import commandline
from dgcrl_ref.errors import UsageError
from dgcrl_ref.io import load_npz, save_npz, unwritable_reason
from dgcrl_ref.learner import Batch, TD3Config, make_learner
from dgcrl_ref.presets import get_preset
from dgcrl_ref.td3 import network_memory

PRESET_SHAPES = {"navigation": ("navigation-v3", 2, 2, 0.1), "hopper": ("hopper", 11, 3, 1.0),
                 "half-cheetah": ("half-cheetah", 17, 6, 1.0), "ant": ("ant", 105, 8, 1.0)}
"""(preset, obs_dim, act_dim, max_action) of each environment family (SPEC.md section 1)."""


def _stream(obs_dim: int, act_dim: int, max_action: float, batch_size: int, updates: int,
            rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Synthetic batches (every 5th transition terminal) and standard normal smoothing noise."""
    shape = (updates, batch_size)
    return {
        "obs": rng.standard_normal(shape + (obs_dim,)),
        "action": rng.uniform(-max_action, max_action, shape + (act_dim,)),
        "reward": rng.standard_normal(shape),
        "next_obs": rng.standard_normal(shape + (obs_dim,)),
        "terminated": (rng.random(shape) < 0.2).astype(np.float64),
        "smoothing_noise": rng.standard_normal(shape + (act_dim,)),
    }


def _batches(stream: dict[str, np.ndarray]):
    for k in range(len(stream["obs"])):
        batch = Batch(*(stream[f][k] for f in ("obs", "action", "reward", "next_obs", "terminated")))
        yield batch, stream["smoothing_noise"][k]


def _settings(preset: str, batch_size: int | None, hidden) -> tuple[TD3Config, int]:
    """The float64 learner settings and the batch size of a recording (the environment's unless
    given)."""
    env_preset = get_preset(PRESET_SHAPES[preset][0])
    fields = {"dtype": "float64"} | ({"hidden": tuple(hidden)} if hidden else {})
    return TD3Config(**{**env_preset.td3.__dict__, **fields}), batch_size or env_preset.batch_size


def estimated_memory(preset: str, updates: int, batch_size: int | None = None,
                     hidden: tuple[int, ...] | None = None) -> dict[str, int]:
    """Bytes :func:`record` holds at most, by part: the stream (float64 batches and noise draws,
    all kept to be saved) and the learner, so that a budget too large is refused first."""
    _, obs_dim, act_dim, _ = PRESET_SHAPES[preset]
    config, batch_size = _settings(preset, batch_size, hidden)
    return {"stream": updates * batch_size * (2 * obs_dim + 2 * act_dim + 2) * 8,
            "networks": network_memory(obs_dim, act_dim, config, batch_size)}


def record(path, preset: str = "navigation", updates: int = 200, batch_size: int | None = None,
           seed: int = 0, hidden: tuple[int, ...] | None = None) -> None:
    """Run our float64 NumPy TD3 on a seeded stream and save stream, start and end state."""
    _, obs_dim, act_dim, max_action = PRESET_SHAPES[preset]
    config, batch_size = _settings(preset, batch_size, hidden)
    init_rng, stream_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    learner = make_learner("numpy", obs_dim, act_dim, max_action, config, init_rng)
    initial = learner.get_params()
    stream = _stream(obs_dim, act_dim, max_action, batch_size, updates, stream_rng)
    for batch, noise in _batches(stream):
        learner.update(batch, smoothing_noise=noise)
    meta = {"obs_dim": obs_dim, "act_dim": act_dim, "max_action": max_action,
            "config": {**config.__dict__, "hidden": list(config.hidden)}}
    save_npz(path, {
        "meta": np.array(json.dumps(meta)),
        **{f"stream.{k}": v for k, v in stream.items()},
        **{f"initial.{k}": v for k, v in initial.items()},
        **{f"final.{k}": v for k, v in learner.state_dict().items()},
    })


def load_stream(path) -> tuple[dict, dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(meta, stream, initial parameters, our final state) of a recorded file."""
    data = load_npz(path)
    try:
        meta = json.loads(str(data["meta"]))
    except (KeyError, ValueError) as err:
        raise ValueError(f"{path}: not a dgcrl_ref cross-check stream ({err})") from err
    part = lambda prefix: {k[len(prefix):]: v for k, v in data.items() if k.startswith(prefix)}
    return meta, part("stream."), part("initial."), part("final.")


def replay(path, learner) -> dict[str, float]:
    """Run the recorded stream on ``learner`` (started from the recorded parameters); return
    max |ours - theirs| for every array of our final state that ``learner.state_dict()`` has."""
    _, stream, initial, ours = load_stream(path)
    learner.set_params(initial)
    for batch, noise in _batches(stream):
        learner.update(batch, smoothing_noise=noise)
    theirs = learner.state_dict()
    return {k: float(np.max(np.abs(np.asarray(theirs[k], dtype=np.float64) - v), initial=0.0))
            for k, v in ours.items() if k in theirs}


PROG = "python -m dgcrl_ref.crosscheck"


def _parser() -> commandline.ArgumentParser:
    p = commandline.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=commandline.ArgumentParser)
    rec = sub.add_parser("record", help="write a stream file with our float64 NumPy TD3")
    rec.add_argument("path", type=Path, help="the .npz stream file to write")
    rec.add_argument("--preset", choices=list(PRESET_SHAPES), default="navigation",
                     help="environment family whose shapes and TD3 settings to use (default navigation)")
    rec.add_argument("--updates", type=commandline.positive_int, default=200,
                     help="TD3 updates recorded, one synthetic batch each (default 200)")
    rec.add_argument("--batch", type=commandline.positive_int,
                     help="batch size (default: the environment's)")
    rec.add_argument("--hidden", type=commandline.positive_int, nargs="+", metavar="WIDTH",
                     help="hidden widths of the networks (default 400 300, table A.1)")
    rec.add_argument("--seed", type=commandline.seed, default=0,
                     help="seed of the initial parameters and of the stream (default 0)")
    cur = sub.add_parser("curriculum", help="replay our curriculum's rules on another "
                         "implementation's per-episode or per-test trace (SPEC.md section 6)")
    cur.add_argument("trace", type=Path, help="a CSV trace: progress.csv's columns (per-episode, "
                     "paper) or one row per test (released-code)")
    cur.add_argument("--curriculum", required=True, choices=["released-code", "per-episode", "paper"],
                     help="the reading of Algorithm 1 whose rules to replay")
    cur.add_argument("--branch", choices=["navigation", "locomotion"], default="navigation",
                     help="released-code: the released code's branch (default navigation)")
    cur.add_argument("--horizon", type=commandline.positive_int, default=100,
                     help="released-code: the episode horizon H (default 100)")
    cur.add_argument("--delta-h", type=commandline.non_negative_int, required=True,
                     help="Delta_h, the rollback step of the run that wrote the trace (table A.1)")
    rep = sub.add_parser("replay", help="replay a stream file on an installed backend")
    rep.add_argument("path", type=Path, help="a stream file written by record")
    rep.add_argument("--backend", default="torch", help="the learner backend to check (default torch)")
    rep.add_argument("--device", default="cpu", help="its device (default cpu)")
    return p


def _record(args) -> int:
    """``record``: refuse a place that cannot be written or a budget too large, then record."""
    reason = unwritable_reason(args.path.parent)
    if reason or args.path.is_dir():
        raise UsageError(f"{reason or f'{args.path} is a directory'}: cannot write the stream there")
    too_large = commandline.too_large(estimated_memory(args.preset, args.updates, args.batch, args.hidden))
    if too_large:
        raise UsageError(f"the recording {too_large}; lower --updates, --batch or --hidden")
    record(args.path, args.preset, args.updates, args.batch, args.seed, args.hidden)
    print(f"recorded {args.updates} updates -> {args.path}")
    return 0


def _replay(args) -> int:
    """``replay``: the largest difference from our final state, for an installed backend."""
    try:
        meta, *_ = load_stream(args.path)
        config = TD3Config(**{**meta["config"], "hidden": tuple(meta["config"]["hidden"])})
        learner = make_learner(args.backend, meta["obs_dim"], meta["act_dim"], meta["max_action"],
                               config, np.random.default_rng(0), device=args.device)
        diffs = replay(args.path, learner)
    except FileNotFoundError as err:
        raise UsageError(f"{args.path}: no such file") from err
    except (KeyError, TypeError, ValueError) as err:
        raise UsageError(f"{args.path}: not a usable cross-check stream ({err})") from err
    worst = max(diffs, key=diffs.get)
    print(f"{len(diffs)} arrays compared; largest difference {diffs[worst]:.3e} in {worst}")
    return 0


def _curriculum(args) -> int:
    """Exit 0 when the trace's decisions are ours, 1 (naming the first row that differs, and
    why) when they are not; a malformed trace is bad input (2)."""
    from dgcrl_ref.curriculum_check import check

    difference = check(args.trace, args.curriculum, args.delta_h, args.branch, args.horizon)
    if difference is None:
        print(f"{args.trace}: every decision agrees with --curriculum {args.curriculum}")
        return 0
    print(f"{args.trace}: first difference from --curriculum {args.curriculum} at {difference}")
    return 1


def _main(argv: list[str] | None) -> int:
    args = _parser().parse_args(argv)
    return {"record": _record, "replay": _replay, "curriculum": _curriculum}[args.command](args)


def main(argv: list[str] | None = None) -> int:
    """``python -m dgcrl_ref.crosscheck``; exit codes as every command (:mod:`dgcrl_ref.errors`)."""
    return commandline.run_command(PROG, lambda: _main(argv))


if __name__ == "__main__":
    sys.exit(main())
