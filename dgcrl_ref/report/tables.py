"""The report's table formats: markdown, LaTeX and CSV."""
from __future__ import annotations

import csv
from io import StringIO

import numpy as np

from dgcrl_ref.report.rows import METRICS, Row

TITLES = {"ap": "AP", "ft": "FT", "forgetting": "Forgetting"}
HIGHER_IS_BETTER = {"ap": True, "ft": True, "forgetting": False}


def _best(rows: list[Row]) -> set[tuple[str, str, str]]:
    """(env, method, metric) of every cell holding its env's best point estimate in that column."""
    best = set()
    for env in {row.env for row in rows}:
        for metric in METRICS:
            scored = [(row.cells[metric].interval.point, row.method) for row in rows
                      if row.env == env and row.cells[metric].interval is not None]
            if not scored:
                continue
            pick = max if HIGHER_IS_BETTER[metric] else min
            target = pick(value for value, _ in scored)
            best |= {(env, method, metric) for value, method in scored if value == target}
    return best


def _decimals(rows: list[Row], metric: str) -> int:
    """Decimals showing 3 significant digits of the column's largest magnitude (1 to 6)."""
    values = [abs(v) for row in rows if (i := row.cells[metric].interval) is not None
              for v in (i.point, i.lower, i.upper)]
    largest = max(values, default=0.0)
    if largest == 0.0:
        return 1
    return int(np.clip(2 - np.floor(np.log10(largest)), 1, 6))


def _cell_text(cell: Cell, decimals: int) -> str:
    if cell.interval is None:
        return cell.note
    i = cell.interval
    text = f"{i.point:.{decimals}f} [{i.lower:.{decimals}f}, {i.upper:.{decimals}f}]"
    return f"{text} {cell.note}" if cell.note else text


def _text_rows(rows: list[Row], bold, escape=lambda text: text) -> list[list[str]]:
    """Env, method, seeds and one cell per metric, each ``escape``d; ``bold(text)`` marks the best."""
    best, digits = _best(rows), {m: _decimals(rows, m) for m in METRICS}
    table = []
    for row in rows:
        cells = []
        for metric in METRICS:
            text = escape(_cell_text(row.cells[metric], digits[metric]))
            cells.append(bold(text) if (row.env, row.method, metric) in best else text)
        table.append([escape(row.env), escape(row.method), str(row.seeds), *cells])
    return table


def _caption(unit: str, reps: int, seed: int) -> str:
    over = "seeds and tasks (pooled)" if unit == "task" else "seeds (per-run averages)"
    return (f"IQM over {over} [95% stratified bootstrap CI, {reps} reps, seed {seed}]. "
            "Bold: best per env (forgetting: lowest).")


def format_markdown(rows: list[Row], unit: str, reps: int, seed: int) -> str:
    header = ["Env", "Method", "Seeds", *(TITLES[m] for m in METRICS)]
    lines = ["| " + " | ".join(header) + " |", "|---|---|---:|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in _text_rows(rows, lambda t: f"**{t}**")]
    return "\n".join(lines) + f"\n\n{_caption(unit, reps, seed)}\n"


_LATEX_SPECIAL = {
    **{char: "\\" + char for char in "&%$#_{}"},
    "\\": r"\textbackslash{}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}


def _latex_escape(text: str) -> str:
    return "".join(_LATEX_SPECIAL.get(char, char) for char in text)


def format_latex(rows: list[Row], unit: str, reps: int, seed: int) -> str:
    header = ["Env", "Method", "Seeds", *(TITLES[m] for m in METRICS)]
    cells = _text_rows(rows, lambda text: rf"\textbf{{{text}}}", _latex_escape)
    body = [" & ".join(r) + r" \\" for r in cells]
    return "\n".join([
        f"% {_caption(unit, reps, seed)}",
        r"\begin{tabular}{llrlll}",
        r"\hline",
        " & ".join(header) + r" \\",
        r"\hline",
        *body,
        r"\hline",
        r"\end{tabular}",
    ]) + "\n"


def format_csv(rows: list[Row], unit: str, reps: int, seed: int) -> str:
    """Full-precision CSV: point, lower, upper and note per metric; empty numbers where n/a."""
    header = ["env", "method", "seeds"]
    for m in METRICS:
        header += [m, f"{m}_lower", f"{m}_upper", f"{m}_note"]
    out = StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        line = [row.env, row.method, row.seeds]
        for m in METRICS:
            i = row.cells[m].interval
            line += [repr(i.point), repr(i.lower), repr(i.upper)] if i else ["", "", ""]
            line.append(row.cells[m].note)
        writer.writerow(line)
    return out.getvalue()


FORMATTERS = {"markdown": format_markdown, "latex": format_latex, "csv": format_csv}
