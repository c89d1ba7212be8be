"""python results/initial-sets/prefix.py SET K OUT: the first K default tasks of a built set.

The builder's random streams run straight through the default tasks, so a K-task build with the
same E, seed and bound is exactly the demonstrations of tasks 0..K-1 of a larger build (checked
for the prefixes in results/README.md, "Initial demonstration sets"). This writes that prefix as
a set of its own, its provenance the larger build's with tasks = K and no build time (a prefix is
not timed), and measures its quality as build-demos does, so that
``python -m dgcrl_ref.report.sets`` lists it as a "prefix" row.
"""
import sys
from pathlib import Path

from dgcrl_ref.initial_demos import measure_quality
from dgcrl_ref.repository import Repository


def prefix(source: Path, tasks: int) -> Repository:
    full = Repository.load(source)
    if not 0 < tasks <= full.provenance["tasks"]:
        raise SystemExit(f"K must lie in 1..{full.provenance['tasks']}, the tasks of {source}")
    out = Repository(full.act_dim, full.horizon)
    for d in full:
        if d.task < tasks:
            out.add(d.actions, d.source, d.task, d.episode, d.stored_return)
    made = {k: v for k, v in full.provenance.items() if k not in ("build_time_s", "command")}
    out.provenance = {**made, "tasks": tasks, "prefix_of": full.provenance.get("command", str(source))}
    out.quality = measure_quality(made["env"], out)
    return out


if __name__ == "__main__":
    source, K, target = Path(sys.argv[1]), int(sys.argv[2]), Path(sys.argv[3])
    repository = prefix(source, K)
    repository.save(target)
    print(f"{target}: {len(repository)} demonstrations, ITR AP {repository.quality['itr_ap']:.2f}")
