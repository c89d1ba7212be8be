"""What the report computes and shows: the aggregation unit, the FT ceiling, the readings of
p_i(i Delta) and p_i(T), the table layout and whether the paper's values stand beside ours.

Each option's choices with the sentence that the tables or the help print about it (SPEC section 4).
"""
from __future__ import annotations

from dataclasses import dataclass

from dgcrl_ref.curriculum import CURRICULA

#: Confidence of every interval: 95%, as in Agarwal et al. (2021) and the paper's section 5.
CONFIDENCE = 0.95

UNITS = {
    "run": "one value per run (the mean over its tasks), IQM over seeds (the paper's tables)",
    "task": "one value per (seed, task), IQM over the pooled seeds x tasks values",
}
FT_CEILINGS = {
    "shared": "the largest area of any curve of the env and seed, every method's and the "
              "reference's (one scale for all methods)",
    "own": "the largest area among the method's own and the reference's curves "
           "(the paper's set A)",
    "peak-return": "the area of a constant curve at the largest single return of the "
                   "method's and the reference's curves (the authors' data_process.py)",
}
#: Readings of p_i(i Delta), as :data:`dgcrl_ref.metrics.FORGETTING_READINGS`.
FORGETTING_READINGS = {
    "evaluation": "the evaluation right after task i (p_end_of_task)",
    "last-episode": "the last point of task i's learning curve (the authors' code)",
}
#: Readings of p_i(T), as :data:`dgcrl_ref.metrics.FINAL_READINGS`.
FINAL_READINGS = {
    "evaluation": "the evaluation of the agent held after the last task (p_final)",
    "first-episode": ("the first point of task i's learning curve, the policy the method brings "
                      "to task i (the reading the paper's Robust Policy, Adaptive and MAML rows follow)"),
}

#: --layout: the methods table, or one of the paper's tables (dgcrl_ref.report.layouts).
LAYOUTS = {
    "methods": "one row per env and method or variant: AP, FT, forgetting, and P(dgcrl > row)",
    "replay": "per env, the AP of itr, etr and dgcrl (the paper's replay baselines)",
    "sensitivity": "per env, dgcrl with --demos 0.2, 0.6 and 1.0 (the paper's sensitivity study)",
    "ablation-reset": ("per env, dgcrl with --reset actor, critic and both (the paper's "
                       "ablation), and none (the released code as committed)"),
    "curriculum": "per env, dgcrl under each reading of Algorithm 1 (--curriculum), the plain one first",
}


@dataclass(frozen=True)
class Settings:
    """The report's options; defaults match the paper's tables (one value per run, IQM)."""

    unit: str = "run"
    reps: int = 2000
    seed: int = 0
    ft_ceiling: str = "shared"
    forgetting: str = "evaluation"
    #: The reading of p_i(T) in AP and the forgetting (FINAL_READINGS).
    final: str = "evaluation"
    layout: str = "methods"
    #: Show the paper's published values beside ours (dgcrl_ref.report.paper).
    paper: bool = False
    #: Only the runs of these seeds; empty: every run found.
    seeds: tuple[int, ...] = ()
    #: The reading of Algorithm 1 whose dgcrl runs are plain (unlabelled): the default
    #: released-code; per-episode for runs made before 2026-12-19 (SPEC section 3).
    plain_curriculum: str = CURRICULA[0]

    def __post_init__(self) -> None:
        for name, choices in (("unit", UNITS), ("ft_ceiling", FT_CEILINGS),
                              ("forgetting", FORGETTING_READINGS), ("final", FINAL_READINGS), ("layout", LAYOUTS),
                              ("plain_curriculum", CURRICULA)):
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} must be one of {', '.join(choices)}, got {getattr(self, name)!r}")
        if isinstance(self.reps, bool) or not isinstance(self.reps, int) or self.reps < 1:
            raise ValueError(f"reps must be a positive integer, got {self.reps!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        if any(isinstance(x, bool) or not isinstance(x, int) or x < 0 for x in self.seeds):
            raise ValueError(f"seeds must be non-negative integers, got {self.seeds!r}")
        if not isinstance(self.paper, bool):
            raise ValueError(f"paper must be True or False, got {self.paper!r}")
