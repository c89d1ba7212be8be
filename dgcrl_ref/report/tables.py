"""The methods layout's formats: markdown, LaTeX and CSV, each with its unit line at the top.

``FORMATTERS`` also dispatches the paper's layouts (:mod:`~dgcrl_ref.report.layout_tables`).
"""
from __future__ import annotations

import csv
from io import StringIO

from dgcrl_ref.report import captions, layout_tables, text
from dgcrl_ref.report.cells import METRICS, Row
from dgcrl_ref.report.improvement import CANDIDATE
from dgcrl_ref.report.rows import Report
from dgcrl_ref.report.variants import variant_text

HEADER = ["Env", "Method", "Seeds", *(text.TITLES[m] for m in METRICS)]
ALIGN = "llrlll"
IQM_SECTION, IMPROVEMENT_SECTION = "IQM", f"P({CANDIDATE} > method)"


def _published(report: Report, row: Row) -> dict:
    return report.paper.of(row.env, row.label) if report.paper is not None else {}


def _text_rows(report: Report, rows: list[Row], digits: dict[str, int], bold, escape,
               paper: bool) -> list[list[str]]:
    """Env, label, seeds and one cell per metric, each ``escape``d, the best of each env and
    metric ``bold``; with ``paper``, a line of published values under each row that has them."""
    best = set()
    for env in {row.env for row in rows}:
        best |= text.best([((env, row.label, m), m, row.cells[m]) for row in rows
                           if row.env == env for m in METRICS])
    table = []
    for row in rows:
        cells = [escape(text.cell_text(row.cells[m], digits[m])) for m in METRICS]
        cells = [bold(c) if (row.env, row.label, m) in best else c for c, m in zip(cells, METRICS)]
        table.append([escape(row.env), escape(row.label), str(row.seeds), *cells])
        published = _published(report, row) if paper else {}
        if published:
            values = [text.published_text(published.get(m), report.paper.decimals) for m in METRICS]
            table.append(["", escape(text.PAPER_LABEL), str(report.paper.seeds), *map(escape, values)])
    return table


def _sections(report: Report, bold, escape=lambda t: t) -> tuple[list, list]:
    """The IQM table's text rows (best bold) and the comparison table's (3 decimals, no bold)."""
    digits = {m: text.decimals([row.cells[m] for row in report.rows]) for m in METRICS}
    main = _text_rows(report, report.rows, digits, bold, escape, paper=True)
    fixed = dict.fromkeys(METRICS, text.PROBABILITY_DECIMALS)
    return main, _text_rows(report, report.improvements, fixed, lambda t: t, escape, paper=False)


def _naive_shown(report: Report) -> bool:
    return any(row.method == "naive" and _published(report, row) for row in report.rows)


def _notes(report: Report) -> tuple[list[str], list[str]]:
    """The lines under the IQM table and under the comparison table."""
    under_main = [captions.BOLD_LINE, *captions.context_lines(report.context), *captions.ceiling_lines(report)]
    if report.paper is not None:
        under_main += captions.paper_lines(report, _naive_shown(report))
    under_main += captions.unfinished_lines(report.rows) + list(report.missing)
    compared = {row.env for row in report.improvements}
    candidates = [row for row in report.rows
                  if row.env in compared and (row.method, row.variant) == (CANDIDATE, ())]
    under_comparison = captions.unfinished_lines(candidates + report.improvements)
    return under_main + captions.no_candidate_lines(report), under_comparison


def _markdown(report: Report) -> str:
    main, improvements = _sections(report, lambda t: f"**{t}**")
    under_main, under_comparison = _notes(report)
    lines = [captions.unit_line(report), captions.options_line(report), ""]
    lines += text.markdown_table(HEADER, ALIGN, main) + ["", *under_main]
    if improvements:
        lines += ["", captions.improvement_line(report), ""]
        lines += text.markdown_table(HEADER, ALIGN, improvements)
        lines += ["", *under_comparison] if under_comparison else []
    return "\n".join(lines) + "\n"


def _latex(report: Report) -> str:
    """Tabular environments; the captions as % comments (text after % is not typeset)."""
    main, improvements = _sections(report, lambda t: rf"\textbf{{{t}}}", text.latex_escape)
    under_main, under_comparison = _notes(report)
    lines = [f"% {captions.unit_line(report)}", f"% {captions.options_line(report)}"]
    lines += text.latex_table(HEADER, ALIGN, main) + [f"% {line}" for line in under_main]
    if improvements:
        lines += [f"% {captions.improvement_line(report)}", *text.latex_table(HEADER, ALIGN, improvements)]
        lines += [f"% {line}" for line in under_comparison]
    return "\n".join(lines) + "\n"


def _csv(report: Report) -> str:
    """Full-precision CSV, one row per table row; ``section`` tells the IQM rows from the
    P(dgcrl > method) rows; ``unit``, ``ft_ceiling`` and ``forgetting_reading`` say how the
    numbers were computed, ``unfinished`` what the row's unfinished runs miss; with --paper,
    ``paper_<metric>``, ``_low``, ``_high`` and ``paper_source``; empty numbers where n/a."""
    header = ["section", "env", "method", "variant", "seeds"]
    for m in METRICS:
        header += [m, f"{m}_lower", f"{m}_upper", f"{m}_note"]
    if report.paper is not None:
        header += [f"paper_{m}{part}" for m in METRICS for part in ("", "_low", "_high")]
        header += ["paper_source"]
    header += ["unit", "ft_ceiling", "forgetting_reading", "unfinished"]
    out = StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    unit, forgetting = captions.unit_line(report), captions.forgetting_text(report.settings)
    for section, rows in ((IQM_SECTION, report.rows), (IMPROVEMENT_SECTION, report.improvements)):
        for row in rows:
            cells = [value for m in METRICS for value in text.csv_cells(row.cells[m], "")]
            if report.paper is not None:
                published = _published(report, row) if section == IQM_SECTION else {}
                cells += [v for m in METRICS for v in text.csv_published(published.get(m))]
                sources = sorted({value.experiment for value in published.values()})
                cells.append("; ".join(report.paper.tables[s] for s in sources))
            writer.writerow([section, row.env, row.method, variant_text(row.variant), row.seeds,
                             *cells, unit, captions.ceiling_cell(report, row.env), forgetting,
                             "; ".join(row.unfinished)])
    return out.getvalue()


def format_markdown(report: Report) -> str:
    return _markdown(report) if report.settings.layout == "methods" else layout_tables.markdown(report)


def format_latex(report: Report) -> str:
    return _latex(report) if report.settings.layout == "methods" else layout_tables.latex(report)


def format_csv(report: Report) -> str:
    return _csv(report) if report.settings.layout == "methods" else layout_tables.csv_text(report)


FORMATTERS = {"markdown": format_markdown, "latex": format_latex, "csv": format_csv}
