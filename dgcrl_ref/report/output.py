"""Writing the report's outputs atomically: a figure as BASE.png and BASE.pdf, and the
BASE.md / BASE.json / figure bundle of the sets, curriculum and figure reports (and the command
line those last two share)."""
from __future__ import annotations

import sys
from io import BytesIO
from pathlib import Path

from dgcrl_ref import commandline
from dgcrl_ref.curriculum import CURRICULA
from dgcrl_ref.io import save_bytes, save_json

FIGURE_FORMATS = (".png", ".pdf")
"""PNG for READMEs, PDF for papers."""


def with_suffix(base: Path, suffix: str) -> Path:
    """BASE + suffix (``results/quality`` -> ``results/quality.md``), whatever dots BASE holds."""
    return base.with_name(base.name + suffix)


def save_figure(fig, base: Path) -> list[Path]:
    """Write a matplotlib figure as BASE.png (150 dpi) and BASE.pdf, byte for byte the same
    for the same figure; returns their paths."""
    written = []
    for suffix in FIGURE_FORMATS:
        buffer = BytesIO()
        # no creation date in the PDF: the same runs give the same bytes
        metadata = {"CreationDate": None} if suffix == ".pdf" else {}
        fig.savefig(buffer, format=suffix[1:], dpi=150, metadata=metadata)
        written.append(with_suffix(base, suffix))
        save_bytes(written[-1], buffer.getvalue())
    return written


def write_bundle(base: Path | None, table: str, data, draw) -> None:
    """BASE.md (the table), BASE.json (``data``) and the figure ``draw(base)`` writes, saying
    on stderr what it wrote; with no BASE (no ``--out``), the table alone on stdout."""
    if base is None:
        sys.stdout.write(table)
        return
    save_bytes(with_suffix(base, ".md"), table.encode())
    save_json(with_suffix(base, ".json"), data)
    written = [with_suffix(base, ".md"), with_suffix(base, ".json")] + draw(base)
    print("wrote " + ", ".join(map(str, written)), file=sys.stderr)


def bundle_parser(prog: str, description: str) -> commandline.ArgumentParser:
    """The command line of a report on runs that writes a bundle: RUN_DIR ..., --out BASE, the
    bootstrap's --reps and --seed of the figure's bands, and --seeds (only these runs)."""
    p = commandline.ArgumentParser(prog=prog, description=description)
    p.add_argument("run_dirs", nargs="+", type=Path, metavar="RUN_DIR",
                   help="run directories or folders containing them")
    p.add_argument("--out", type=Path, help="BASE: writes BASE.md, BASE.json, BASE.png, BASE.pdf")
    p.add_argument("--reps", type=commandline.positive_int, default=2000,
                   help="bootstrap replicates of the figure's bands (default 2000)")
    p.add_argument("--seed", type=commandline.seed, default=0, help="bootstrap seed (default 0)")
    commandline.add_seeds_filter(p)
    add_plain_curriculum(p)
    return p


def add_plain_curriculum(p) -> None:
    """``--plain-curriculum``: the reading of Algorithm 1 whose dgcrl runs are unlabelled."""
    p.add_argument("--plain-curriculum", choices=CURRICULA, default=CURRICULA[0],
                   help="the reading of Algorithm 1 whose dgcrl runs are plain, i.e. carry no "
                        "curriculum label (default released-code; per-episode for runs made "
                        "before 2026-12-19, such as results/navigation-v3/campaign)")
