"""The sentences printed with every table: unit, options, bold rule, ceiling sets, comparison,
unfinished runs, the published values and the rows a layout leaves out."""
from __future__ import annotations

from dgcrl_ref.report.cells import Row
from dgcrl_ref.report.improvement import CANDIDATE
from dgcrl_ref.report.rows import Report
from dgcrl_ref.report.settings import CONFIDENCE, FINAL_READINGS, FORGETTING_READINGS, FT_CEILINGS, Settings
from dgcrl_ref.report.text import PAPER_LABEL, counted


def _interval(report: Report, resampled: str) -> str:
    s = report.settings
    return (f"{CONFIDENCE:.0%} stratified bootstrap CI, {resampled} "
            f"({s.reps} reps, seed {s.seed}; n/a from 1 seed)")


def _seeds_text(settings: Settings) -> str:
    return f" Runs of seeds {', '.join(map(str, settings.seeds))} only (--seeds)." if settings.seeds else ""


def _plain_text(settings: Settings) -> str:
    plain = settings.plain_curriculum
    return "" if plain == Settings.plain_curriculum else (
        f" Plain dgcrl rows: --curriculum {plain} (--plain-curriculum).")


def _final_text(settings: Settings) -> str:
    final = settings.final
    return "" if final == Settings.final else (
        f" p_i(T) of AP and forgetting ({final}, --final): {FINAL_READINGS[final]}.")


def unit_line(report: Report) -> str:
    """What one score is, what is aggregated and how the interval is drawn (and --seeds,
    --plain-curriculum, --final)."""
    s = report.settings
    return _unit_text(report) + _seeds_text(s) + _plain_text(s) + _final_text(s)


def _unit_text(report: Report) -> str:
    tasks = counted(report.task_counts, "task")
    if report.settings.unit == "run":
        seeds = sorted({row.seeds for row in report.rows})
        over = counted(seeds, "seed") if len(seeds) == 1 else "the seeds of each row (column Seeds)"
        return (f"Unit: one value per run (mean over its {tasks}); IQM over {over}; "
                f"{_interval(report, 'seeds resampled')}.")
    return (f"Unit: one value per (seed, task), {tasks} per run; IQM over the pooled seeds x tasks "
            f"values; {_interval(report, 'seeds resampled within each task')}.")


def ceiling_text(settings: Settings) -> str:
    return f"FT ceiling max(A, AUC^b) ({settings.ft_ceiling}): {FT_CEILINGS[settings.ft_ceiling]}."


def forgetting_text(settings: Settings) -> str:
    return (f"Forgetting F_i = p_i(i Delta) - p_i(T), p_i(i Delta) ({settings.forgetting}): "
            f"{FORGETTING_READINGS[settings.forgetting]}.")


def options_line(report: Report) -> str:
    return f"{ceiling_text(report.settings)} {forgetting_text(report.settings)}"


BOLD_LINE = "Bold: best point estimate per env and column (forgetting: lowest)."
LAYOUT_BOLD_LINE = "Bold: best point estimate per env and metric (forgetting: lowest)."


def context_lines(runs_context: dict[str, str]) -> list[str]:
    """One line per env whose runs share context settings (they are not repeated in labels)."""
    return [f"All {env} runs that take these settings have {text}." for env, text in runs_context.items()]


def ceiling_lines(report: Report) -> list[str]:
    """With the shared ceiling, one line per env naming the runs that formed it."""
    return [f"FT ceiling of {env} shared by: {runs}." for env, runs in report.ceiling_notes.items()]


def ceiling_cell(report: Report, env: str) -> str:
    """The CSV column ``ft_ceiling`` of an env: the ceiling, and the runs sharing it."""
    shared = report.ceiling_notes.get(env)
    return ceiling_text(report.settings) + (f" Shared by: {shared}." if shared else "")


def improvement_line(report: Report) -> str:
    resampled = "both methods' seeds resampled independently"
    return (f"P({CANDIDATE} > method), the probability of improvement (Agarwal et al. 2021) of "
            f"plain {CANDIDATE} over each other row of its env, variants included: P(X > Y) + "
            "P(X = Y)/2 for one run of each, averaged over the score columns; forgetting: "
            f"P({CANDIDATE}'s forgetting < the row's). Same scores as above; "
            f"{_interval(report, resampled)}.")


UNFINISHED_LINE = ("Unfinished runs (no results.npz; read from their verified checkpoints) have no "
                   "p_i(T) yet: AP and forgetting are over the finished runs, FT over the tasks "
                   "finished by both a run and its reference.")


def unfinished_lines(rows: list[Row]) -> list[str]:
    """The explanation and one line per unfinished run of ``rows`` (none if all finished)."""
    lines = [f"unfinished: {row.env} {row.label} {note}" for row in rows for note in row.unfinished]
    return [UNFINISHED_LINE, *lines] if lines else []


def no_candidate_lines(report: Report) -> list[str]:
    """Envs with dgcrl variants but no plain dgcrl runs: nothing to compare the other rows with."""
    lines = []
    for env in sorted({row.env for row in report.rows}):
        mine = [row for row in report.rows if (row.env, row.method) == (env, CANDIDATE)]
        if mine and all(row.variant for row in mine):
            lines.append(f"No P({CANDIDATE} > method) for {env}: it has no plain {CANDIDATE} runs "
                         f"(only {', '.join(row.label for row in mine)}).")
    return lines


NAIVE_LINE = ("The paper's Naive is a policy-gradient method (LLIRL's code base), which our pg-naive "
              "reproduces; our naive is one TD3 agent trained through all tasks, the learner of dgcrl.")


def paper_lines(report: Report, naive_shown: bool) -> list[str]:
    """What the published values are, and the Naive caveat when a naive row shows one."""
    paper = report.paper
    line = (f"{PAPER_LABEL}: the published values (Yang et al., DGCRL), IQM over {paper.seeds} "
            f"seeds with a 95% stratified bootstrap interval where printed, as printed "
            f"({paper.decimals} decimals); the authors' code, tasks and settings.")
    return [line, NAIVE_LINE] if naive_shown else [line]


def left_out_line(rows: list[Row]) -> list[str]:
    """The rows a layout does not show (``--layout methods`` shows them)."""
    if not rows:
        return []
    return [f"Not in this layout: {'; '.join(f'{row.env} {row.label}' for row in rows)} "
            "(--layout methods shows every row)."]
