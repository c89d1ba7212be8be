"""The points of a sweep: a grid of environments x methods x seeds x option variants, the paper's
experiments as named campaigns, and what each point needs before it can run.

A point is an ordinary run (:func:`dgcrl_ref.runner.run`) in ``SWEEP/<env>/<label>/seed_<s>/``,
where the label is the method, plus its variant (``dgcrl+reset=actor``). An ``etr`` point needs
the ``dgcrl`` point of the same env, seed and variant (it executes that run's grown repository);
every env and seed with a learning method also gets its ``reference`` point (forward transfer
needs it), unless the grid says otherwise.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

from dgcrl_ref.config import METHODS, RunError, options_for
from dgcrl_ref.methods import pg_settings, resolve
from dgcrl_ref.pg.config import PG_METHODS
from dgcrl_ref.initial_demos import SHIPPED_SETS
from dgcrl_ref.presets import PRESETS

PAPER_SEEDS = (6, 14, 20, 202, 405)
"""The released code's five seeds (the paper reports 5 seeds)."""
NAVIGATION = ("navigation-v1", "navigation-v2", "navigation-v3")
MUJOCO = ("hopper", "half-cheetah", "ant")


@dataclass(frozen=True)
class Grid:
    """What a sweep runs: every combination of these, less the settings a method ignores."""

    envs: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    variants: dict[str, tuple] = field(default_factory=dict)
    """Setting -> the values to sweep (e.g. {"reset": ("actor", "critic")})."""
    common: dict = field(default_factory=dict)
    """Settings every point gets (tasks, episodes, hidden, backend, device, ...)."""
    with_reference: bool = True
    """Add the reference point of every env and seed that has a learning method."""


PAPER_SET = {"demos": "paper-level"}
"""The initial set of every campaign: the shipped set whose ITR AP is closest to the paper's
(results/README.md, "Initial demonstration sets"); ``--demos default`` or a directory replaces it."""

CAMPAIGNS: dict[str, tuple[str, Grid]] = {
    "main-navigation": ("the paper's main table on navigation: 5 methods x 5 seeds",
                        Grid(NAVIGATION, METHODS, PAPER_SEEDS, common=PAPER_SET)),
    "main-mujoco": ("the paper's main table on MuJoCo: 5 methods x 5 seeds",
                    Grid(MUJOCO, METHODS, PAPER_SEEDS, common=PAPER_SET)),
    "ablation-reset": ("'Impact of Resetting Strategies': dgcrl resetting the actor or the critic only "
                       "(the 'both' column is main's dgcrl)",
                       Grid(NAVIGATION, ("dgcrl",), PAPER_SEEDS, {"reset": ("actor", "critic")},
                            PAPER_SET, with_reference=False)),
    "sensitivity-demos": ("'Sensitivity Analysis': dgcrl with 20% and 60% of the initial set "
                          "(100% is main's dgcrl)",
                          Grid(NAVIGATION, ("dgcrl",), PAPER_SEEDS, {"demos": (0.2, 0.6)},
                               PAPER_SET, with_reference=False)),
    "curriculum": ("the readings of Algorithm 1: dgcrl with --curriculum per-episode and paper "
                   "(released-code is main's dgcrl)",
                   Grid(NAVIGATION, ("dgcrl",), PAPER_SEEDS, {"curriculum": ("per-episode", "paper")},
                        PAPER_SET, with_reference=False)),
}
"""Named campaigns: a description and the grid that regenerates one of the paper's tables."""


@dataclass(frozen=True)
class Point:
    """One run of the sweep."""

    env: str
    method: str
    seed: int
    variant: tuple[tuple[str, object], ...] = ()
    """(setting, value) pairs that make this point differ from the method's defaults."""
    common: tuple[tuple[str, object], ...] = ()
    needs: tuple[str, ...] = ()
    """Ids of the points that must have finished before this one starts."""

    @property
    def label(self) -> str:
        """The method, and its variant: ``dgcrl+reset=actor``, ``dgcrl+demos=0.2`` (a demos
        directory by its folder name)."""
        shown = [(k, Path(v).name if k == "demos" and isinstance(v, str) else v) for k, v in self.variant]
        return self.method + ("+" + ",".join(f"{k}={v}" for k, v in shown) if shown else "")

    @property
    def id(self) -> str:
        """The run directory, relative to the sweep directory: ``env/label/seed_s``."""
        return f"{self.env}/{self.label}/seed_{self.seed}"

    def settings(self, sweep_dir: Path) -> dict:
        """The keyword settings of :func:`dgcrl_ref.methods.resolve` for this point.

        A ``demos`` value is a fraction or a set (a shipped set's name or a directory); the
        variant's replaces the common one of the same kind, and a fraction applies to the set:
        ``--demos paper-level`` with the variants 0.2 and 0.6 takes 20% and 60% of that set.
        """
        common, variant = dict(self.common), dict(self.variant)
        settings = {**common, **variant}
        if self.method in PG_METHODS:  # no demonstrations, no curriculum, no TD3 settings
            return pg_settings(settings)
        settings.pop("iterations", None)
        settings.pop("reward", None)
        given = [v for v in (common.get("demos"), variant.get("demos")) if v is not None]
        settings.pop("demos", None)
        fractions = [v for v in given if isinstance(v, float)]
        sources = [v for v in given if not isinstance(v, float)]
        if fractions:
            settings["demo_fraction"] = fractions[-1]
        if sources and sources[-1] in SHIPPED_SETS:
            settings["demos"] = None if sources[-1] == "default" else sources[-1]
        elif sources:
            settings["demos"] = str(Path(sources[-1]).resolve())
        if self.method == "etr":
            settings["demos"] = str((Path(sweep_dir) / self.needs[0]).resolve())
        return options_for(self.method, **settings)

    def to_json(self) -> dict:
        return {"id": self.id, "env": self.env, "method": self.method, "seed": self.seed,
                "variant": dict(self.variant), "common": dict(self.common), "needs": list(self.needs)}

    @classmethod
    def from_json(cls, data: dict) -> "Point":
        return cls(data["env"], data["method"], int(data["seed"]), tuple(data["variant"].items()),
                   tuple(data["common"].items()), tuple(data["needs"]))


def _method_variants(method: str, variants: dict[str, tuple]) -> list[tuple[tuple[str, object], ...]]:
    """The variant combinations that apply to ``method`` (settings it ignores are dropped)."""
    if method in PG_METHODS:  # every variant setting is the TD3 methods'
        return [()]
    keys = [k for k in variants if options_for(method, **{_setting(k, variants[k][0]): 1})]
    combos = itertools.product(*(variants[k] for k in keys))
    return sorted({tuple(zip(keys, combo)) for combo in combos}, key=str) if keys else [()]


def _setting(key: str, value) -> str:
    """The RunConfig setting a sweep option sets (a demos fraction sets demo_fraction)."""
    return "demo_fraction" if key == "demos" and isinstance(value, float) else key


def expand(grid: Grid) -> list[Point]:
    """Every point of ``grid``, in grid order (env, method, seed, variant): an etr point needs
    the dgcrl point of its env, seed and variant, which is added before it if the grid lacks it."""
    common = tuple(sorted(grid.common.items()))
    points: dict[str, Point] = {}

    def add(point: Point) -> None:
        points.setdefault(point.id, point)

    for env, method in itertools.product(grid.envs, grid.methods):
        # etr takes no learner or curriculum settings, but the dgcrl run whose grown repository
        # it executes does: one etr point per dgcrl variant, labelled as its source.
        variants = _method_variants("dgcrl" if method == "etr" else method, grid.variants)
        for seed, variant in itertools.product(grid.seeds, variants):
            if method == "etr":
                source = Point(env, "dgcrl", seed, variant, common)
                add(source)
                add(Point(env, "etr", seed, variant, common, needs=(source.id,)))
            else:
                add(Point(env, method, seed, variant, common))
    if grid.with_reference:
        # dict, not set: the order of first appearance, the same in every process. A swept noise
        # scale gets a reference of its own: the reference is TD3 under that noise.
        for env, seed, scale in dict.fromkeys((p.env, p.seed, dict(p.variant).get("noise_scale"))
                                              for p in points.values()
                                              if p.method in ("dgcrl", "naive", *PG_METHODS)):
            variant = () if scale is None else (("noise_scale", scale),)
            add(Point(env, "reference", seed, variant, common))
    return list(points.values())


def check(points: list[Point], sweep_dir: Path) -> None:
    """Resolve every point's configuration now, so a bad value stops the sweep before any run
    (RunError naming the point). An etr point's repository does not exist yet; its settings
    are those of the dgcrl point it needs, which is checked."""
    for point in points:
        if point.env not in PRESETS:
            raise RunError(f"unknown environment {point.env!r}; choose from {', '.join(PRESETS)}")
        if point.method == "etr":
            continue
        try:
            resolve(point.env, point.method, point.seed, **point.settings(sweep_dir))
        except RunError as err:
            raise RunError(f"point {point.id}: {err}") from err
