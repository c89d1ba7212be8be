"""The paper's table layouts of ``--layout``: one line per env, one column group per (method,
variant), each cell taken from the methods table's rows (:func:`~dgcrl_ref.report.rows.build_rows`).

==============  =============================================================  ==================
layout          columns                                                        paper's table
==============  =============================================================  ==================
replay          AP of itr, etr, dgcrl                                          replay baselines
sensitivity     dgcrl with --demos 0.2, 0.6, 1.0 (1.0: plain dgcrl), AP/FT/F  sensitivity
ablation-reset  dgcrl with --reset actor, critic, both (plain dgcrl), none     reset ablation
curriculum      dgcrl under each --curriculum, the plain one first (none)
==============  =============================================================  ==================

A column matches the rows of exactly that method and variant; a missing one is ``n/a (no runs)``.
Rows of other methods or variants are not shown and the table names them.
"""
from __future__ import annotations

from dataclasses import dataclass

from dgcrl_ref.curriculum import CURRICULA
from dgcrl_ref.report.cells import METRICS, Row
from dgcrl_ref.report.rows import Report
from dgcrl_ref.report.variants import Variant, label

NO_RUNS = "n/a (no runs)"


@dataclass(frozen=True)
class Column:
    """A column group: its title and the (method, variant) whose row fills it."""

    title: str
    method: str
    variant: Variant = ()

    @property
    def label(self) -> str:
        return label(self.method, self.variant)


def _dgcrl(title: str, key: str, text: str) -> Column:
    return Column(title, "dgcrl", ((key, text),))


COLUMNS = {
    "replay": (Column("itr", "itr"), Column("etr", "etr"), Column("dgcrl", "dgcrl")),
    # The paper's 20%, 60% and 100% of the initial demonstration set (--demos FRACTION).
    "sensitivity": (_dgcrl("demos=0.2", "demo_fraction", "0.2"),
                    _dgcrl("demos=0.6", "demo_fraction", "0.6"), Column("demos=1.0", "dgcrl")),
    # The paper's actor, critic and both; none: the released code as committed, whose reset
    # calls are all commented out (DG_train.py), so nothing is reset between tasks.
    "ablation-reset": (_dgcrl("reset=actor", "reset", "actor"),
                       _dgcrl("reset=critic", "reset", "critic"), Column("reset=both", "dgcrl"),
                       _dgcrl("reset=none", "reset", "none")),
}
#: The metrics each column group shows: the paper's replay table gives AP only.
SHOWN = {"replay": ("ap",), "sensitivity": METRICS, "ablation-reset": METRICS, "curriculum": METRICS}
#: The experiment of dgcrl_ref/data/paper_results.json a layout reproduces (curriculum: none,
#: its plain dgcrl column takes the main table's values).
EXPERIMENT = {"replay": "replay", "sensitivity": "sensitivity", "ablation-reset": "ablation-reset",
              "curriculum": "main"}


@dataclass(frozen=True)
class Line:
    """One env of a layout: the row filling each column (None: no runs)."""

    env: str
    rows: tuple[Row | None, ...]


def columns(layout: str, plain_curriculum: str = CURRICULA[0]) -> tuple[Column, ...]:
    """The column groups of ``layout``; ``curriculum``: the plain runs' reading
    (``plain_curriculum``), then the other readings in :data:`CURRICULA` order."""
    if layout != "curriculum":
        return COLUMNS[layout]
    others = [c for c in CURRICULA if c != plain_curriculum]
    return (Column(f"curriculum={plain_curriculum}", "dgcrl"),
            *(_dgcrl(f"curriculum={c}", "curriculum", c) for c in others))


def layout_lines(report: Report) -> list[Line]:
    """One line per env of the report, envs sorted."""
    groups = columns(report.settings.layout, report.settings.plain_curriculum)
    by_group = {(row.env, row.method, row.variant): row for row in report.rows}
    envs = sorted({row.env for row in report.rows})
    return [Line(env, tuple(by_group.get((env, c.method, c.variant)) for c in groups))
            for env in envs]


def left_out(report: Report) -> list[Row]:
    """The rows of the report that no column of the layout shows."""
    shown = {(c.method, c.variant) for c in columns(report.settings.layout, report.settings.plain_curriculum)}
    return [row for row in report.rows if (row.method, row.variant) not in shown]
