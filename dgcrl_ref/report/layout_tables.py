"""The formats of the paper's layouts (:mod:`~dgcrl_ref.report.layouts`): markdown, LaTeX, CSV.

One line per env: the seeds of each column group, then its cells (``n/a (no runs)`` where the
group has no runs); with ``--paper`` a second line holds the published values in the same
columns. The best point per env and metric is bold.
"""
from __future__ import annotations

import csv
from io import StringIO

from dgcrl_ref.report import captions, layouts, text
from dgcrl_ref.report.rows import Report
from dgcrl_ref.report.settings import LAYOUTS

#: The Source column (with --paper) of the line holding our values.
OURS = "dgcrl_ref"


def _columns(report: Report):
    layout = report.settings.layout
    return layouts.columns(layout, report.settings.plain_curriculum), layouts.SHOWN[layout]


def _header(report: Report, source: bool) -> list[str]:
    columns, shown = _columns(report)
    seeds = f"Seeds ({' / '.join(c.title for c in columns)})"
    cells = [f"{c.title} {text.TITLES[m]}" for c in columns for m in shown]
    return ["Env", *(["Source"] if source else []), seeds, *cells]


def _published(report: Report, env: str) -> list[dict]:
    """metric -> Value of each column at ``env`` (empty dicts without --paper)."""
    if report.paper is None:
        return [{} for _ in _columns(report)[0]]
    prefer = layouts.EXPERIMENT[report.settings.layout]
    return [report.paper.of(env, c.label, prefer) for c in _columns(report)[0]]


def _text_lines(report: Report, bold, escape) -> list[list[str]]:
    shown = _columns(report)[1]
    lines = layouts.layout_lines(report)
    digits = {m: text.decimals([row.cells[m] for line in lines for row in line.rows if row])
              for m in shown}
    source = report.paper is not None
    table = []
    for line in lines:
        entries = [((k, m), m, row.cells[m]) for k, row in enumerate(line.rows) if row for m in shown]
        best = text.best(entries)
        cells = []
        for k, row in enumerate(line.rows):
            for m in shown:
                cell = escape(text.cell_text(row.cells[m], digits[m]) if row else layouts.NO_RUNS)
                cells.append(bold(cell) if (k, m) in best else cell)
        seeds = " / ".join(str(row.seeds) if row else "0" for row in line.rows)
        table.append([escape(line.env), *([escape(OURS)] if source else []), seeds, *cells])
        published = _published(report, line.env)
        if any(published):
            paper = report.paper
            values = [text.published_text(p.get(m), paper.decimals) for p in published for m in shown]
            seeds = " / ".join(str(paper.seeds) if p else "0" for p in published)
            table.append(["", escape(text.PAPER_LABEL), seeds, *map(escape, values)])
    return table


def _notes(report: Report) -> list[str]:
    shown = [row for line in layouts.layout_lines(report) for row in line.rows if row]
    notes = [captions.LAYOUT_BOLD_LINE]
    notes += captions.context_lines(report.context)
    notes += captions.ceiling_lines(report) if "ft" in _columns(report)[1] else []
    notes += captions.paper_lines(report, naive_shown=False) if report.paper is not None else []
    return (notes + captions.unfinished_lines(shown) + list(report.missing)
            + captions.left_out_line(layouts.left_out(report)))


def _align(report: Report) -> str:
    columns, shown = _columns(report)
    return "l" + ("l" if report.paper is not None else "") + "r" + "l" * (len(columns) * len(shown))


def _layout_line(report: Report) -> str:
    return f"Layout {report.settings.layout}: {LAYOUTS[report.settings.layout]}."


def markdown(report: Report) -> str:
    header = _header(report, report.paper is not None)
    lines = [captions.unit_line(report), captions.options_line(report), _layout_line(report), ""]
    lines += text.markdown_table(header, _align(report), _text_lines(report, lambda t: f"**{t}**", str))
    return "\n".join([*lines, "", *_notes(report)]) + "\n"


def latex(report: Report) -> str:
    """A tabular; the captions as % comments."""
    header = [text.latex_escape(h) for h in _header(report, report.paper is not None)]
    rows = _text_lines(report, lambda t: rf"\textbf{{{t}}}", text.latex_escape)
    lines = [f"% {captions.unit_line(report)}", f"% {captions.options_line(report)}",
             f"% {_layout_line(report)}", *text.latex_table(header, _align(report), rows)]
    return "\n".join([*lines, *(f"% {note}" for note in _notes(report))]) + "\n"


def csv_text(report: Report) -> str:
    """One line per env: ``<title>_seeds`` and ``<title>_<metric>``, ``_lower``, ``_upper``,
    ``_note`` per column group (with --paper also ``_paper``, ``_paper_low``, ``_paper_high``),
    then how the numbers were computed and what unfinished runs miss."""
    columns, shown = _columns(report)
    paper = report.paper is not None
    header = ["layout", "env"]
    for c in columns:
        header.append(f"{c.title}_seeds")
        for m in shown:
            header += [f"{c.title}_{m}{part}" for part in ("", "_lower", "_upper", "_note")]
            header += [f"{c.title}_{m}_paper{part}" for part in ("", "_low", "_high")] if paper else []
    header += ["unit", "ft_ceiling", "forgetting_reading", "unfinished"]
    out = StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for line in layouts.layout_lines(report):
        cells = []
        for row, published in zip(line.rows, _published(report, line.env)):
            cells.append(row.seeds if row else 0)
            for m in shown:
                cells += text.csv_cells(row.cells[m] if row else None, layouts.NO_RUNS)
                cells += text.csv_published(published.get(m)) if paper else []
        shown_rows = [row for row in line.rows if row]
        unfinished = "; ".join(f"{row.label} {note}" for row in shown_rows for note in row.unfinished)
        writer.writerow([report.settings.layout, line.env, *cells, captions.unit_line(report),
                         captions.ceiling_cell(report, line.env),
                         captions.forgetting_text(report.settings), unfinished])
    return out.getvalue()
