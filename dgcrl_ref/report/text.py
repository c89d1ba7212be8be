"""The text of cells and tables shared by every layout: numbers, bold, markdown, LaTeX, CSV cells."""
from __future__ import annotations

import numpy as np

from dgcrl_ref.report.cells import HIGHER_IS_BETTER, SINGLE_SEED, Cell
from dgcrl_ref.report.paper import Value

TITLES = {"ap": "AP", "ft": "FT", "forgetting": "Forgetting"}
#: Probabilities are shown with 3 decimals (they lie in [0, 1]).
PROBABILITY_DECIMALS = 3
#: A published metric the paper's table does not print (the replay table: AP only).
NOT_PUBLISHED = "not published"
#: The label of the line holding the published values.
PAPER_LABEL = "paper (Yang et al.)"


def counted(counts, word: str) -> str:
    """``word`` counted by each of ``counts``: "1 seed", "5 seeds", "1 or 5 seeds"."""
    values = sorted(set(counts))
    return f"{' or '.join(map(str, values))} {word}{'' if values == [1] else 's'}"


#: The fewest decimals a column shows: the paper prints 2, and a column holding a large number
#: (the reference's AP, -300) must not round the others' (-0.85) to one significant digit.
MIN_DECIMALS = 2


def decimals(cells: list[Cell]) -> int:
    """Decimals showing 3 significant digits of the largest magnitude among ``cells``
    (MIN_DECIMALS to 6)."""
    values = [abs(v) for cell in cells for v in (cell.point, *(cell.bounds or ())) if v is not None]
    largest = max(values, default=0.0)
    if largest == 0.0:
        return MIN_DECIMALS
    return int(np.clip(2 - np.floor(np.log10(largest)), MIN_DECIMALS, 6))


def cell_text(cell: Cell, digits: int) -> str:
    if cell.point is None:
        return cell.note
    if cell.bounds is None:
        interval = SINGLE_SEED
    else:
        interval = f"{cell.bounds[0]:.{digits}f}, {cell.bounds[1]:.{digits}f}"
    return " ".join(part for part in (f"{cell.point:.{digits}f} [{interval}]", cell.note) if part)


def published_text(value: Value | None, digits: int) -> str:
    """A published number as printed (``digits`` decimals), with its interval where it has one."""
    if value is None:
        return NOT_PUBLISHED
    if value.low is None:
        return f"{value.value:.{digits}f}"
    return f"{value.value:.{digits}f} [{value.low:.{digits}f}, {value.high:.{digits}f}]"


def best(entries: list[tuple[object, str, Cell]]) -> set:
    """The ids of the entries (id, metric, cell) holding the best point of their metric among
    ``entries`` (forgetting: the lowest; ties: all)."""
    winners = set()
    for metric in {metric for _, metric, _ in entries}:
        scored = [(cell.point, key) for key, m, cell in entries if m == metric and cell.point is not None]
        if scored:
            target = (max if HIGHER_IS_BETTER[metric] else min)(point for point, _ in scored)
            winners |= {key for point, key in scored if point == target}
    return winners


def markdown_table(header: list[str], align: str, rows: list[list[str]]) -> list[str]:
    """``align``: one of ``l`` / ``r`` per column (``r``: right-aligned)."""
    rule = "|" + "|".join("---:" if a == "r" else "---" for a in align) + "|"
    return ["| " + " | ".join(header) + " |", rule] + ["| " + " | ".join(r) + " |" for r in rows]


_LATEX_SPECIAL = {
    **{char: "\\" + char for char in "&%$#_{}"},
    "\\": r"\textbackslash{}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}


def latex_escape(text: str) -> str:
    return "".join(_LATEX_SPECIAL.get(char, char) for char in text)


def latex_table(header: list[str], align: str, rows: list[list[str]]) -> list[str]:
    """A tabular; ``header`` and ``rows`` already escaped."""
    body = [" & ".join(r) + r" \\" for r in rows]
    return [rf"\begin{{tabular}}{{{align}}}", r"\hline", " & ".join(header) + r" \\", r"\hline",
            *body, r"\hline", r"\end{tabular}"]


def csv_cells(cell: Cell | None, missing: str) -> list:
    """Point, lower, upper, note at full precision (empty numbers where n/a; ``missing``: the
    note of an absent cell)."""
    if cell is None:
        return ["", "", "", missing]
    if cell.point is None:
        return ["", "", "", cell.note]
    if cell.bounds is None:
        return [repr(cell.point), "", "", " ".join(filter(None, (f"interval {SINGLE_SEED}", cell.note)))]
    return [repr(cell.point), repr(cell.bounds[0]), repr(cell.bounds[1]), cell.note]


def csv_published(value: Value | None) -> list:
    """Value, low, high of a published number (empty where not published or not printed)."""
    if value is None:
        return ["", "", ""]
    return [repr(value.value), "" if value.low is None else repr(value.low),
            "" if value.high is None else repr(value.high)]
