"""``python -m dgcrl_ref.report.sets SET_DIR ... --out BASE``: the cost-quality table and figure of
initial demonstration sets (BASE.md, BASE.json, BASE.png, BASE.pdf; BASE.json read back in place
of the sets regenerates them).

Each set's ``repository.json`` says what it cost (``provenance``: K default tasks, E training
episodes on each, build time) and what it is worth (``quality``: its ITR AP on the 50 evaluation
tasks, as ``python -m dgcrl_ref build-demos`` measures it). The table lists every set beside the
paper's ITR AP (Yang et al., replay baselines); the figure draws ITR AP against the budget
K x E (training episodes on default tasks), one panel per environment, the paper's ITR dashed.
"""
from __future__ import annotations

import functools
import sys
from pathlib import Path

from dgcrl_ref import commandline
from dgcrl_ref.initial_demos import SHIPPED_SETS, set_noise_scale, shipped_demos_dir
from dgcrl_ref.io import load_json
from dgcrl_ref.report.files import ReportError
from dgcrl_ref.report.output import save_figure, write_bundle
from dgcrl_ref.report.paper import load_published
from dgcrl_ref.repository import Repository

PROG = "python -m dgcrl_ref.report.sets"
#: Panels (one per environment) in a row of the figure.
PANELS_PER_ROW = 3


def set_rows(paths) -> list[dict]:
    """One row per set: env, K, E, budget K x E, demonstrations, build time, ITR AP, which set
    (:func:`set_label`). A ``.json`` path is the rows an earlier ``--out`` wrote (BASE.json), read
    back as they are."""
    rows = []
    for path in paths:
        if Path(path).suffix == ".json":
            rows += _saved_rows(Path(path))
            continue
        try:
            repo = Repository.load(Path(path))
        except (OSError, ValueError) as err:
            raise ReportError(str(err)) from err
        made, quality = repo.provenance, repo.quality
        if not {"env", "tasks", "episodes"} <= made.keys() or "itr_ap" not in quality:
            raise ReportError(f"{path}: no provenance (env, tasks, episodes) or quality (itr_ap): "
                              "build it with python -m dgcrl_ref build-demos")
        rows.append({"env": made["env"], "K": made["tasks"], "E": made["episodes"],
                     "bound": made.get("action_bound"), "noise": set_noise_scale(made),
                     "budget": made["tasks"] * made["episodes"], "demos": len(repo),
                     "build_s": made.get("build_time_s"), "itr_ap": quality["itr_ap"],
                     "set": set_label(Path(path), made)})
    return sorted(rows, key=lambda r: (r["env"], r["noise"] != "bound", r["bound"] or 0, r["budget"], r["E"]))


ROW_KEYS = {"env", "K", "E", "bound", "noise", "budget", "demos", "build_s", "itr_ap", "set"}
"""A row's keys; ``bound`` is the demonstrator's action bound (``build-demos --action-bound``),
None for the env's own; ``noise`` its noise scale (``--noise-scale``; ``bound`` for sets that
name none). Rows saved before either existed (or with a null noise) read back with None and ``bound``."""
OPTIONAL_KEYS = {"bound", "noise"}


def set_label(path: Path, made: dict) -> str:
    """``shipped: NAME`` for a set the package ships, else how it was made: ``built`` (a
    build-demos run, timed) or ``prefix`` (the first K default tasks of a larger build, which is
    what a K-task build makes; it has no build time of its own)."""
    for name in SHIPPED_SETS:
        if path.resolve() == shipped_demos_dir(made["env"], name).resolve():
            return f"shipped: {name}"
    return "built" if made.get("build_time_s") is not None else "prefix"


def _saved_rows(path: Path) -> list[dict]:
    try:
        rows = load_json(path)
    except (OSError, ValueError) as err:
        raise ReportError(str(err)) from err
    if not isinstance(rows, list) or not all(isinstance(r, dict) and set(r) | OPTIONAL_KEYS == ROW_KEYS
                                             for r in rows):
        raise ReportError(f"{path}: not a table of sets (a list of rows with {sorted(ROW_KEYS)})")
    return [{**r, "bound": r.get("bound"), "noise": r.get("noise") or "bound"} for r in rows]


@functools.lru_cache(maxsize=None)
def paper_itr(env: str) -> float | None:
    """The paper's ITR AP for ``env`` (replay baselines table), None if it has none."""
    entry = load_published().values.get(("replay", env, "itr"), {})
    return entry["ap"].value if "ap" in entry else None


def markdown(rows: list[dict]) -> str:
    """The table; the action bound column shows ``--action-bound`` where a build was given one
    (blank: the env's own bound, 1 on MuJoCo and 0.1 on navigation), the noise column the
    build's ``--noise-scale``."""
    lines = ["| env | K default tasks | E episodes each | action bound | noise | budget K x E | demonstrations | "
             "build time | ITR AP | paper's ITR AP | set |", "|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        paper = paper_itr(r["env"])
        build = "" if r["build_s"] is None else f"{r['build_s'] / 60:.1f} min"
        bound = "" if r["bound"] is None else f"{r['bound']:g}"
        lines.append(f"| {r['env']} | {r['K']} | {r['E']} | {bound} | {r['noise']} | {r['budget']} | "
                     f"{r['demos']} | {build} | "
                     f"{r['itr_ap']:.2f} | {'' if paper is None else f'{paper:.2f}'} | {r['set']} |")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], base: Path) -> list[Path]:
    from matplotlib.figure import Figure

    from matplotlib.ticker import NullFormatter

    envs = sorted({r["env"] for r in rows})
    columns = min(len(envs), PANELS_PER_ROW)
    lines = -(-len(envs) // columns)
    fig = Figure(figsize=(4.0 * columns, 3.2 * lines), layout="constrained")
    axes = fig.subplots(lines, columns, squeeze=False).ravel()
    for ax in axes[len(envs):]:
        ax.set_axis_off()
    for ax, env in zip(axes, envs):
        mine = [r for r in rows if r["env"] == env]
        for key, marker in (("E", "o"), ("K", "s")):  # K varies at fixed E, E varies at fixed K
            for absolute, bound, fixed in sorted({(r["noise"] == "absolute", r["bound"] or 0, r[key]) for r in mine}):
                points = sorted((r["budget"], r["itr_ap"]) for r in mine if r[key] == fixed
                                and (r["bound"] or 0) == bound and (r["noise"] == "absolute") == absolute)
                if len(points) > 1:
                    ax.plot(*zip(*points), marker=marker,
                            linestyle="-." if absolute else ":" if bound else "-",
                            label=f"{key}={fixed}" + (f", bound {bound:g}" if bound else "")
                            + (", absolute noise" if absolute else ""))
        ax.scatter([r["budget"] for r in mine], [r["itr_ap"] for r in mine], color="k", s=8, zorder=3)
        if paper_itr(env) is not None:
            ax.axhline(paper_itr(env), color="grey", linestyle="--", label="paper's ITR")
        ax.set(title=env, xscale="log", xlabel="training episodes K x E", ylabel="ITR AP")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.legend(fontsize="x-small")
    return save_figure(fig, base)


def _run(argv: list[str]) -> int:
    p = commandline.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("sets", nargs="+", type=Path, metavar="SET_DIR")
    p.add_argument("--out", type=Path, help="BASE: writes BASE.md, BASE.png, BASE.pdf (default: the table to stdout)")
    args = p.parse_args(argv)
    rows = set_rows(args.sets)
    table = markdown(rows)
    write_bundle(args.out, table, rows, lambda base: plot(rows, base))
    return 0


def main(argv: list[str] | None = None) -> int:
    return commandline.run_command(PROG, lambda: _run(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
