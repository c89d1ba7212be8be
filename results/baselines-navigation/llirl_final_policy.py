"""python results/baselines-navigation/llirl_final_policy.py SWEEP_ENV_DIR...: LLIRL's p_i(T)
under two readings of "the agent at the end", from the checkpoints a sweep keeps.

Our reading (SPEC.md, the policy-gradient baselines) evaluates task i with the policy of task
i's cluster after the last task. The other natural reading evaluates every task with the one
policy LLIRL used last, task 50's cluster's. Both evaluate as the run did (16 stochastic
rollouts, task i's own evaluation stream), so the first column recomputes the run's p_final
bit for bit, which the script checks. It runs with the runs' BLAS thread count
(``fixed_blas_threads``): with two OpenBLAS threads the policies' matrix products round
differently, and on navigation-v2 the puddles turn those last bits into different returns. For
the same reason it must run under the runs' BLAS kernel and NumPy SIMD loops (the committed
runs': ``OPENBLAS_CORETYPE=Haswell NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"``);
where the recompute differs it says what differs from the run's recorded machine.

Each argument is a sweep's ``<env>/llirl`` folder (its ``seed_*`` runs keep their checkpoints;
results/ does not hold them, so this runs where the sweep ran). Prints a Markdown table.
"""
import sys
from pathlib import Path

import numpy as np

from dgcrl_ref import metrics
from dgcrl_ref.blas_threads import fixed_blas_threads
from dgcrl_ref.io import load_json, load_npz
from dgcrl_ref.pg.runner import load_loop
from dgcrl_ref.provenance import differing_machine


@fixed_blas_threads
def readings(run_dir: Path) -> dict:
    loop = load_loop(run_dir)
    ours = loop.result().p_final
    stored = load_npz(run_dir / "results.npz")["p_final"]
    if ours.tobytes() != stored.tobytes():
        differ = differing_machine(load_json(run_dir / "summary.json").get("machine"))
        raise SystemExit(f"{run_dir}: the recomputed p_final differs from results.npz"
                         + (f" ({'; '.join(differ)})" if differ else ""))
    last = loop.policy_for(len(loop.tasks) - 1)
    one_policy = loop.evaluator.final(lambda i: last)
    ids = loop.extras["cluster_ids"]
    p_end = loop.p_end
    return {"clusters": len(set(ids.tolist())),
            "tasks of the last cluster": int((ids == ids[-1]).sum()),
            "AP, task i's cluster (ours)": metrics.average_performance(ours),
            "AP, the last cluster's policy": metrics.average_performance(one_policy),
            "forgetting, task i's cluster (ours)": metrics.forgetting(p_end, ours),
            "forgetting, the last cluster's policy": metrics.forgetting(p_end, one_policy)}


def main(folders: list[str]) -> None:
    for folder in map(Path, folders):
        runs = sorted(folder.glob("seed_*"), key=lambda p: int(p.name.split("_")[1]))
        rows = [(run.name.split("_")[1], readings(run)) for run in runs
                if (run / "summary.json").is_file()]
        if not rows:
            continue
        columns = list(rows[0][1])
        print(f"\n{folder.parent.name}, llirl\n")
        print("| seed | " + " | ".join(columns) + " |")
        print("|---|" + "---:|" * len(columns))
        for seed, values in rows:
            print(f"| {seed} | " + " | ".join(f"{v:.2f}" if isinstance(v, float) else str(v)
                                              for v in values.values()) + " |")
        means = {c: np.mean([v[c] for _, v in rows]) for c in columns}
        print("| mean | " + " | ".join(f"{v:.2f}" for v in means.values()) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
