"""The report's table formats: markdown, LaTeX and CSV, each with its unit line at the top."""
from __future__ import annotations

import csv
from io import StringIO

import numpy as np

from dgcrl_ref.report import captions
from dgcrl_ref.report.cells import HIGHER_IS_BETTER, METRICS, SINGLE_SEED, Cell, Row
from dgcrl_ref.report.improvement import CANDIDATE
from dgcrl_ref.report.rows import Report

TITLES = {"ap": "AP", "ft": "FT", "forgetting": "Forgetting"}
HEADER = ["Env", "Method", "Seeds", *(TITLES[m] for m in METRICS)]
#: Probabilities are shown with 3 decimals (they lie in [0, 1]).
PROBABILITY_DECIMALS = 3
IQM_SECTION, IMPROVEMENT_SECTION = "IQM", f"P({CANDIDATE} > method)"


def _best(rows: list[Row]) -> set[tuple[str, str, str]]:
    """(env, method, metric) of every cell holding its env's best point estimate in that column."""
    best = set()
    for env in {row.env for row in rows}:
        for metric in METRICS:
            scored = [(row.cells[metric].point, row.method) for row in rows
                      if row.env == env and row.cells[metric].point is not None]
            if not scored:
                continue
            pick = max if HIGHER_IS_BETTER[metric] else min
            target = pick(value for value, _ in scored)
            best |= {(env, method, metric) for value, method in scored if value == target}
    return best


def _decimals(rows: list[Row], metric: str) -> int:
    """Decimals showing 3 significant digits of the column's largest magnitude (1 to 6)."""
    values = [abs(v) for row in rows for v in (row.cells[metric].point, *(row.cells[metric].bounds or ()))
              if v is not None]
    largest = max(values, default=0.0)
    if largest == 0.0:
        return 1
    return int(np.clip(2 - np.floor(np.log10(largest)), 1, 6))


def _cell_text(cell: Cell, decimals: int) -> str:
    if cell.point is None:
        return cell.note
    if cell.bounds is None:
        interval = SINGLE_SEED
    else:
        interval = f"{cell.bounds[0]:.{decimals}f}, {cell.bounds[1]:.{decimals}f}"
    return " ".join(part for part in (f"{cell.point:.{decimals}f} [{interval}]", cell.note) if part)


def _text_rows(rows: list[Row], digits: dict[str, int], best: set, bold, escape) -> list[list[str]]:
    """Env, method, seeds and one cell per metric, each ``escape``d; ``bold(text)`` marks the best."""
    table = []
    for row in rows:
        cells = []
        for metric in METRICS:
            text = escape(_cell_text(row.cells[metric], digits[metric]))
            cells.append(bold(text) if (row.env, row.method, metric) in best else text)
        table.append([escape(row.env), escape(row.method), str(row.seeds), *cells])
    return table


def _sections(report: Report, bold, escape=lambda text: text) -> tuple[list, list]:
    """The IQM table's text rows (best bold) and the comparison table's (3 decimals, no bold)."""
    digits = {m: _decimals(report.rows, m) for m in METRICS}
    main = _text_rows(report.rows, digits, _best(report.rows), bold, escape)
    fixed = dict.fromkeys(METRICS, PROBABILITY_DECIMALS)
    return main, _text_rows(report.improvements, fixed, set(), bold, escape)


def _markdown_table(rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(HEADER) + " |", "|---|---|---:|---|---|---|"]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def format_markdown(report: Report) -> str:
    main, improvements = _sections(report, lambda text: f"**{text}**")
    lines = [captions.unit_line(report), captions.options_line(report), ""]
    lines += _markdown_table(main)
    lines += ["", captions.BOLD_LINE, *captions.ceiling_lines(report)]
    if improvements:
        lines += ["", captions.improvement_line(report), ""]
        lines += _markdown_table(improvements)
    return "\n".join(lines) + "\n"


_LATEX_SPECIAL = {
    **{char: "\\" + char for char in "&%$#_{}"},
    "\\": r"\textbackslash{}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}


def _latex_escape(text: str) -> str:
    return "".join(_LATEX_SPECIAL.get(char, char) for char in text)


def _latex_table(rows: list[list[str]]) -> list[str]:
    body = [" & ".join(r) + r" \\" for r in rows]
    return [r"\begin{tabular}{llrlll}", r"\hline", " & ".join(HEADER) + r" \\", r"\hline",
            *body, r"\hline", r"\end{tabular}"]


def format_latex(report: Report) -> str:
    """Tabular environments; the captions as % comments (text after % is not typeset)."""
    main, improvements = _sections(report, lambda text: rf"\textbf{{{text}}}", _latex_escape)
    lines = [f"% {captions.unit_line(report)}", f"% {captions.options_line(report)}"]
    lines += _latex_table(main)
    lines += [f"% {line}" for line in (captions.BOLD_LINE, *captions.ceiling_lines(report))]
    if improvements:
        lines += [f"% {captions.improvement_line(report)}", *_latex_table(improvements)]
    return "\n".join(lines) + "\n"


def _csv_cells(cell: Cell) -> list:
    if cell.point is None:
        return ["", "", "", cell.note]
    if cell.bounds is None:
        return [repr(cell.point), "", "", " ".join(filter(None, (f"interval {SINGLE_SEED}", cell.note)))]
    return [repr(cell.point), repr(cell.bounds[0]), repr(cell.bounds[1]), cell.note]


def format_csv(report: Report) -> str:
    """Full-precision CSV, one row per table row; ``section`` tells the IQM rows from the
    P(dgcrl > method) rows; ``unit``, ``ft_ceiling`` and ``forgetting_reading`` say how the
    numbers were computed; empty numbers where n/a."""
    header = ["section", "env", "method", "seeds"]
    for m in METRICS:
        header += [m, f"{m}_lower", f"{m}_upper", f"{m}_note"]
    header += ["unit", "ft_ceiling", "forgetting_reading"]
    out = StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    unit, forgetting = captions.unit_line(report), captions.forgetting_text(report.settings)
    for section, rows in ((IQM_SECTION, report.rows), (IMPROVEMENT_SECTION, report.improvements)):
        for row in rows:
            cells = [value for m in METRICS for value in _csv_cells(row.cells[m])]
            shared = report.ceiling_notes.get(row.env)
            ceiling = captions.ceiling_text(report.settings) + (f" Shared by: {shared}." if shared else "")
            writer.writerow([section, row.env, row.method, row.seeds, *cells, unit, ceiling, forgetting])
    return out.getvalue()


FORMATTERS = {"markdown": format_markdown, "latex": format_latex, "csv": format_csv}
