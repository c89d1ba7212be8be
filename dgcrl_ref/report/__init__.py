"""``python -m dgcrl_ref report``: tables (markdown, LaTeX, CSV) and return plots of runs.

Every folder under the given paths holding ``config.json`` and ``results.npz`` (finished) or a
checkpoint (unfinished) is a run (:mod:`~dgcrl_ref.report.runs`); runs are grouped by (env,
method, variant), the variant being the settings that differ from the method's defaults. For
each group the table shows AP, FT and forgetting (paper, section 5) as an IQM over seeds with a
95% stratified bootstrap interval (Agarwal et al. 2021), and a second table gives the
probability of improvement P(dgcrl > row) of plain dgcrl over every other row of an env.
``--layout`` arranges the cells as one of the paper's tables, ``--paper`` puts the published
values beside ours. SPEC section 4 states what is computed under each option; the modules, in
the order the data flows:

* :mod:`~dgcrl_ref.report.files`, :mod:`~dgcrl_ref.report.runs`,
  :mod:`~dgcrl_ref.report.unfinished`, :mod:`~dgcrl_ref.report.variants`: finding, checking and
  grouping run directories;
* :mod:`~dgcrl_ref.report.transfer`: FT_i of each run under ``--ft-ceiling``;
* :mod:`~dgcrl_ref.report.scores`: per-task values and score matrices under ``--unit``;
* :mod:`~dgcrl_ref.report.cells`: IQM and probability-of-improvement estimates, n/a reasons;
* :mod:`~dgcrl_ref.report.rows`, :mod:`~dgcrl_ref.report.improvement`: the two tables' rows;
* :mod:`~dgcrl_ref.report.paper`: the published values (``dgcrl_ref/data/paper_results.json``);
* :mod:`~dgcrl_ref.report.layouts`: the paper's table layouts;
* :mod:`~dgcrl_ref.report.captions`, :mod:`~dgcrl_ref.report.text`,
  :mod:`~dgcrl_ref.report.tables`, :mod:`~dgcrl_ref.report.layout_tables`: the printed text;
* :mod:`~dgcrl_ref.report.plots`: the return curves;
* :mod:`~dgcrl_ref.report.settings`, :mod:`~dgcrl_ref.report.cli`: the options and the command.

From Python: ``runs = load_runs([path])``, ``build_report(runs, Settings(unit="task"))``,
``format_markdown(report)``; ``build_rows`` gives the IQM rows alone, ``load_published`` the
paper's values.
"""
from dgcrl_ref.report.cells import IS_REFERENCE, NO_REFERENCE, SINGLE_SEED, Cell, Row
from dgcrl_ref.report.cli import main
from dgcrl_ref.report.paper import Published, load_published
from dgcrl_ref.report.plots import plot_returns
from dgcrl_ref.report.rows import Report, build_report, build_rows
from dgcrl_ref.report.runs import REFERENCE, ReportError, Run, find_run_dirs, load_run, load_runs
from dgcrl_ref.report.settings import Settings
from dgcrl_ref.report.tables import FORMATTERS, format_csv, format_latex, format_markdown
from dgcrl_ref.report.transfer import forward_transfer_by_run

__all__ = [
    "FORMATTERS", "IS_REFERENCE", "NO_REFERENCE", "REFERENCE", "SINGLE_SEED", "Cell", "Published",
    "Report", "ReportError", "Row", "Run", "Settings", "build_report", "build_rows",
    "find_run_dirs", "format_csv", "format_latex", "format_markdown", "forward_transfer_by_run",
    "load_published", "load_run", "load_runs", "main", "plot_returns",
]
