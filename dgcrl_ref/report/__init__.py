"""``dgcrl_ref report``: tables (markdown, LaTeX, CSV) and return plots from finished runs.

A run directory holds ``config.json`` (env, method, seed, ...), ``results.npz``
(``learning_curves`` (tasks, episodes), ``p_end_of_task`` (tasks,), ``p_final`` (tasks,)) and
``summary.json`` (not needed here). Every folder under the given paths with both ``config.json``
and ``results.npz`` is a run; runs are grouped by (env, method).

Aggregation (paper section 5: IQM over seeds with 95% stratified bootstrap CIs, Agarwal et al.
2021). With the default ``--unit task`` each metric's score matrix has one row per seed and one
column per task: p_i(T) for AP, F_i = p_i(i Delta) - p_i(T) for forgetting, FT_i for forward
transfer; the cell shows the IQM of the pooled (seeds x tasks) entries and its percentile
interval from resampling seeds within each task. ``--unit run`` uses the per-run scalars (AP, F,
FT) instead, a (seeds, 1) matrix, so the cell is the IQM over seeds of the run averages.

Forward transfer of a run needs the ``reference`` run (TD3 from scratch) of the same env and
seed with curves of the same shape. C is chosen per (env, seed) as
:func:`dgcrl_ref.metrics.auc_offset` over every method's curves of that seed, reference included
(FT_i does not depend on C; see :func:`dgcrl_ref.metrics.forward_transfer_per_task`);
``--ft-ceiling`` picks how max(A, AUC^b) is read (default: the largest area). Without
a reference the cell says ``n/a (no reference run)``; if only some seeds have one, the cell is
computed over those and says how many.

Every cell uses a fresh ``numpy.random.default_rng(--seed)``, so a cell does not depend on
which other runs are in the report. Best value per env and column is bold (forgetting: lowest).
"""
from dgcrl_ref.report.cli import main
from dgcrl_ref.report.plots import plot_returns
from dgcrl_ref.report.rows import FT_UNDEFINED, IS_REFERENCE, NO_REFERENCE, Cell, Row, build_rows
from dgcrl_ref.report.runs import REFERENCE, ReportError, Run, find_run_dirs, load_run, load_runs
from dgcrl_ref.report.tables import FORMATTERS, format_csv, format_latex, format_markdown
from dgcrl_ref.report.transfer import forward_transfer_by_run

__all__ = [
    "FORMATTERS", "FT_UNDEFINED", "IS_REFERENCE", "NO_REFERENCE", "REFERENCE", "Cell", "ReportError",
    "Row", "Run", "build_rows", "find_run_dirs", "format_csv", "format_latex", "format_markdown",
    "forward_transfer_by_run", "load_run", "load_runs", "main", "plot_returns",
]
