"""Synthetic run directories for the report tests: config.json, results.npz, summary.json."""
import numpy as np

from dgcrl_ref.io import save_json, save_npz

TASKS, EPISODES, SEEDS = 4, 6, (6, 14, 20)
#: Final level of each method's returns: dgcrl best, itr close behind, naive worst.
LEVEL = {"dgcrl": -2.0, "itr": -2.2, "naive": -9.0, "reference": -5.0}


def make_curves(method, seed, env="navigation-v1", tasks=TASKS):
    """Ramps from -12 to the method's level, with seeded noise."""
    rng = np.random.default_rng([seed, len(method), len(env)])
    ramp = np.linspace(-12.0, LEVEL[method], EPISODES)
    return ramp + 0.3 * rng.normal(size=(tasks, EPISODES))


def write_arrays(folder, env, method, seed, curves, p_end, p_final):
    save_json(folder / "config.json", {"env": env, "method": method, "seed": seed,
                                       "tasks": len(p_end), "episodes": curves.shape[1]})
    save_npz(folder / "results.npz", {"learning_curves": curves, "p_end_of_task": p_end,
                                      "p_final": p_final})
    save_json(folder / "summary.json", {"env": env, "method": method, "seed": seed,
                                        "wall_time_s": 1.0})
    return folder


def write_run(root, env, method, seed, *, forgetting=1.0, end_offset=0.0, tasks=TASKS, curves=None):
    """A run whose p_i(i Delta) is its curves' last point plus ``end_offset`` and whose
    p_i(T) = p_i(i Delta) - ``forgetting``."""
    curves = make_curves(method, seed, env, tasks) if curves is None else curves
    p_end = curves[:, -1] + end_offset
    folder = root / env / f"{method}_seed{seed}"
    return write_arrays(folder, env, method, seed, curves, p_end, p_end - forgetting)
