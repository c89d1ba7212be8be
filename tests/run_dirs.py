"""Synthetic run directories for the report tests: config.json, results.npz, summary.json, and
checkpoints of unfinished runs."""
import numpy as np

from dgcrl_ref.checkpoint import save_checkpoint
from dgcrl_ref.config import CONFIG_FORMAT
from dgcrl_ref.io import save_json, save_npz
from dgcrl_ref.learner import DEFAULT_NOISE_SCALE

TASKS, EPISODES, SEEDS = 4, 6, (6, 14, 20)
#: Final level of each method's returns: dgcrl best, itr close behind, naive worst.
LEVEL = {"dgcrl": -2.0, "etr": -2.1, "itr": -2.2, "naive": -9.0, "reference": -5.0}


def make_curves(method, seed, env="navigation-v1", tasks=TASKS, level=None):
    """Ramps from -12 to the method's level (or ``level``), with seeded noise."""
    rng = np.random.default_rng([seed, len(method), len(env)])
    ramp = np.linspace(-12.0, LEVEL[method] if level is None else level, EPISODES)
    return ramp + 0.3 * rng.normal(size=(tasks, EPISODES))


def write_arrays(folder, env, method, seed, curves, p_end, p_final, settings=None):
    """A finished run as today's code writes it (config_format, noise_scale); ``settings``: more
    config.json keys (a variant's, e.g. {"reset": "actor"}), replacing those."""
    save_json(folder / "config.json", {"env": env, "method": method, "seed": seed,
                                       "tasks": len(p_end), "episodes": curves.shape[1],
                                       "config_format": CONFIG_FORMAT, "noise_scale": DEFAULT_NOISE_SCALE,
                                       **(settings or {})})
    save_npz(folder / "results.npz", {"learning_curves": curves, "p_end_of_task": p_end,
                                      "p_final": p_final})
    save_json(folder / "summary.json", {"env": env, "method": method, "seed": seed,
                                        "wall_time_s": 1.0})
    return folder


def folder_name(method, seed, settings=None):
    """``dgcrl_seed6``, or ``dgcrl+reset=actor_seed6`` for a variant."""
    flat = {**{k: v for k, v in (settings or {}).items() if k != "td3"},
            **(settings or {}).get("td3", {})}
    suffix = "".join(f"+{k}={v}" for k, v in flat.items()).replace("/", "_").replace(" ", "")
    return f"{method}{suffix}_seed{seed}"


def write_run(root, env, method, seed, *, forgetting=1.0, end_offset=0.0, tasks=TASKS, curves=None,
              settings=None, level=None):
    """A run whose p_i(i Delta) is its curves' last point plus ``end_offset`` and whose
    p_i(T) = p_i(i Delta) - ``forgetting``; ``settings`` and ``level`` as above."""
    curves = make_curves(method, seed, env, tasks, level) if curves is None else curves
    p_end = curves[:, -1] + end_offset
    folder = root / env / folder_name(method, seed, settings)
    return write_arrays(folder, env, method, seed, curves, p_end, p_end - forgetting, settings)


def write_unfinished(root, env, method, seed, done, *, tasks=TASKS, settings=None, level=None):
    """An itr or etr run stopped after ``done`` tasks: config.json and the checkpoint the runner
    writes for a method without a learner (arrays.npz and state.json), no results.npz."""
    assert method in ("itr", "etr"), "runs with a learner are made by dgcrl_ref.runner"
    curves = np.full((tasks, EPISODES), np.nan)
    curves[:done] = make_curves(method, seed, env, done, level)
    p_end = np.full(tasks, np.nan)
    p_end[:done] = curves[:done, -1]
    folder = root / env / folder_name(method, seed, settings)
    save_json(folder / "config.json", {"env": env, "method": method, "seed": seed, "tasks": tasks,
                                       "episodes": EPISODES, "config_format": CONFIG_FORMAT,
                                       "noise_scale": DEFAULT_NOISE_SCALE, **(settings or {})})
    save_checkpoint(folder / "checkpoint", done, arrays={"learning_curves": curves,
                                                        "p_end_of_task": p_end}, state={})
    return folder
