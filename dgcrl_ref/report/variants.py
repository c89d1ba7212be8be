"""The variant of a run: the config.json settings in which it differs from its method's defaults.

Runs are grouped by (env, method, variant). The settings looked at, each shown in a row's label
under the name of the run command's flag (``dgcrl [reset=actor]``, ``dgcrl [demos=0.2]``,
``dgcrl [curriculum=paper]``), and their defaults, which are those of
:func:`dgcrl_ref.config.resolve_config` (paper, table A.1; SPEC section 3):

==================  ===========  =======================================================
config.json key     label        default
==================  ===========  =======================================================
reset               reset        ``both`` (naive: ``none``)
demo_fraction       demos        1.0 (the whole initial repository)
curriculum          curriculum   ``released-code``, or the report's ``--plain-curriculum``
                                 (runs made before 2026-12-19 record ``per-episode``)
navigation_gate     navigation-  ``on`` (the released code's gate; ``off``:
                    gate         ``--no-navigation-gate``)
gated_noise         gated-noise  ``carried`` (the released code's; ``initial``: ``--gated-noise``)
beta_schedule       beta         ``fixed`` for released-code on navigation, else ``paper``
noise_schedule      noise        ``schedule`` for released-code dgcrl on navigation, else ``constant``
noise_scale         noise-scale  ``absolute`` (runs made before 2026-12-21 name none: ``bound``)
demos               demos        null, or the set shipped for the env; else its folder name
reward              reward       ``authors`` (policy-gradient baselines only)
backend             backend      ``numpy``
td3.dtype           dtype        ``float32`` (:class:`dgcrl_ref.learner.TD3Config`)
td3.hidden          hidden       400x300 (:class:`dgcrl_ref.learner.TD3Config`)
hidden              hidden       200x200 (policy-gradient baselines: their policy's widths)
dtype               dtype        float64; adaptive float32 (policy-gradient baselines; runs
                                 made before 2026-12-21 name none: float64)
tasks               tasks        50 (the paper's section 5)
episodes            episodes     the env's E (table A.1: 100 navigation, 200 hopper...)
iterations          iterations   the env's iterations (policy-gradient baselines, LLIRL's
                                 ``num_iter``: :data:`dgcrl_ref.pg.protocol.ITERATIONS`)
==================  ===========  =======================================================

A method has a variant only in the settings it uses (:data:`dgcrl_ref.config.OPTIONS_BY_METHOD`).
An etr run executes the repository a DGCRL run grew, so it has that run's variant (its
``--reset``, curriculum, noise scale...): the etr of a ``reset=none`` run is ``etr [reset=none]``.
Where the DGCRL run is not at hand (moved, or an older layout), etr has no variant. The reference varies
only in its noise scale and protocol: it is the baseline of forward transfer, one run per env, seed,
noise scale, tasks and episodes (TD3 under that noise, on those tasks).

The protocol (tasks, episodes or iterations) is a variant of every method, so a short run (``--quick``)
is never averaged with the paper's; where every run of an env has the same short protocol it is
said once under the table, as other context settings are.
"""
from __future__ import annotations

from pathlib import Path

from dgcrl_ref.config import DEFAULTS as RUN_DEFAULTS
from dgcrl_ref.config import OPTIONS_BY_METHOD, schedule_defaults, stored_curriculum, stored_noise_scale
from dgcrl_ref.presets import PRESETS
from dgcrl_ref.initial_demos import shipped_demos_dir
from dgcrl_ref.io import load_json
from dgcrl_ref.learner import TD3Config
from dgcrl_ref.pg.config import PG_METHODS, PGConfig, default_dtype, default_hidden
from dgcrl_ref.pg.protocol import ITERATIONS
from dgcrl_ref.report.files import ReportError

REFERENCE = "reference"
#: The reading of Algorithm 1 whose dgcrl runs are plain unless a report says otherwise.
PLAIN_CURRICULUM = RUN_DEFAULTS["curriculum"]
#: config.json key -> the name a label gives it (the run command's flag), in label order.
LABELS = {
    "reset": "reset", "demo_fraction": "demos", "curriculum": "curriculum", "navigation_gate": "navigation-gate",
    "gated_noise": "gated-noise",
    "beta_schedule": "beta", "noise_schedule": "noise", "noise_scale": "noise-scale", "demos": "demos",
    "backend": "backend", "reward": "reward",
    "td3.dtype": "dtype", "td3.hidden": "hidden", "hidden": "hidden", "dtype": "dtype",
    "tasks": "tasks", "episodes": "episodes", "iterations": "iterations",
}
#: The protocol of a TD3 run: how many tasks, and episodes on each.
PROTOCOL = ("tasks", "episodes")
#: The settings of the policy-gradient baselines a variant can differ in (their config.json holds
#: none of the TD3 runs' settings: no demos, noise or curriculum), their protocol last.
PG_LABELS = ("reward", "hidden", "dtype", "tasks", "iterations")
_TD3 = TD3Config()
#: The defaults of resolve_config (dgcrl_ref.config.DEFAULTS), as label text; naive's reset is "none".
DEFAULTS = {
    **{key: RUN_DEFAULTS[key] for key in ("reset", "curriculum", "beta_schedule", "noise_schedule",
                                          "noise_scale", "demos", "backend", "gated_noise")},
    "demo_fraction": f"{RUN_DEFAULTS['demo_fraction']:g}", "td3.dtype": _TD3.dtype,
    "td3.hidden": "x".join(map(str, _TD3.hidden)), "reward": PGConfig.reward,
    "tasks": str(RUN_DEFAULTS["tasks"]), "navigation_gate": "on",
}
#: Settings that describe a whole comparison rather than a study: where every run of an env that
#: uses one has the same value, it is said once under the table, not in every label.
CONTEXT = ("demos", "backend", "td3.dtype", "td3.hidden", "beta_schedule", "noise_schedule", "noise_scale",
           "hidden", "tasks", "episodes", "iterations")
#: Variant -> a tuple of (config.json key, label text) pairs, in LABELS order.
Variant = tuple[tuple[str, str], ...]


#: Top-level config.json keys only a policy-gradient run holds (a TD3 run nests its own under td3).
_PG_ONLY = ("hidden", "dtype", "iterations")


def _used_by(method: str) -> list[str]:
    if method == REFERENCE:
        return ["noise_scale", *PROTOCOL]
    if method in PG_METHODS:
        return list(PG_LABELS)
    if method == "etr":  # it carries the variant of the DGCRL run it executes (variant_of)
        return _used_by("dgcrl")
    td3_keys = [key for key in LABELS if key not in _PG_ONLY]
    if method not in OPTIONS_BY_METHOD:
        return td3_keys
    return [key for key in td3_keys if key.removeprefix("td3.") in OPTIONS_BY_METHOD[method]] + list(PROTOCOL)


def _raw(config: dict, key: str):
    if key.startswith("td3."):
        td3 = config.get("td3", {})
        return td3.get(key.removeprefix("td3.")) if isinstance(td3, dict) else None
    return config.get(key)


def _text(path: Path, env: str, key: str, value) -> str | None:
    """The label text of one setting (None: the default), or ReportError for a bad value."""
    if key in ("td3.hidden", "hidden"):
        if (not isinstance(value, list) or not value
                or not all(isinstance(h, int) and not isinstance(h, bool) and h > 0 for h in value)):
            raise ReportError(f"{path}: {key} must be a list of positive integers, got {value!r}")
        return "x".join(map(str, value))
    if key == "navigation_gate":
        if not isinstance(value, bool):
            raise ReportError(f"{path}: navigation_gate must be true or false, got {value!r}")
        return "on" if value else "off"
    if key in ("tasks", "episodes", "iterations"):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ReportError(f"{path}: {key} must be a positive integer, got {value!r}")
        return str(value)
    if key == "demo_fraction":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ReportError(f"{path}: demo_fraction must be a number, got {value!r}")
        return f"{value:g}"
    if not isinstance(value, str) or not value:
        raise ReportError(f"{path}: {key} must be a non-empty string, got {value!r}")
    if key == "demos":
        shipped = Path(value).resolve() == shipped_demos_dir(env).resolve()
        return None if shipped else Path(value).name
    return value


#: Settings whose absence from a config.json means what the run made then, not today's default.
_STORED = {"curriculum": stored_curriculum, "noise_scale": stored_noise_scale}


def variant_of(path: Path, config: dict, plain_curriculum: str = PLAIN_CURRICULUM) -> Variant:
    """The settings of a run's config.json (at ``path``) that differ from its method's defaults;
    runs of ``plain_curriculum`` carry no curriculum label."""
    method, env = config["method"], config["env"]
    if method == "etr":  # its DGCRL run's settings, on its own protocol
        source = _etr_source(path, config)
        settings = () if source is None else variant_of(*source, plain_curriculum)
        return _in_label_order(tuple(kv for kv in settings if kv[0] not in PROTOCOL)
                               + _settings(path, config, PROTOCOL, plain_curriculum))
    return _settings(path, config, _used_by(method), plain_curriculum)


def _in_label_order(variant: Variant) -> Variant:
    order = list(LABELS)
    return tuple(sorted(variant, key=lambda kv: order.index(kv[0])))


def _settings(path: Path, config: dict, keys, plain_curriculum: str) -> Variant:
    """The (key, label text) of each of ``keys`` whose value in ``config`` is not the default."""
    method, env = config["method"], config["env"]
    variant = []
    for key in keys:
        value = _STORED[key](config) if key in _STORED else _raw(config, key)
        if value is None:  # absent (older runs) or null: the default
            continue
        text = _text(path, env, key, value)
        default = plain_curriculum if key == "curriculum" else _default(key, method, env, config)
        if text is not None and default is not UNKNOWN and text != default:
            variant.append((key, text))
    return tuple(variant)


def _etr_source(path: Path, config: dict) -> tuple[Path, dict] | None:
    """The config.json path and contents of the DGCRL run whose repository an etr run (config.json
    at ``path``) executed: its ``demos``, relative to the run's folder; None where it is not at hand."""
    demos = config.get("demos")
    if not isinstance(demos, str) or not demos:
        return None
    source = (path.parent / demos).resolve() / "config.json"  # as RunConfig.from_json resolves it
    try:
        data = load_json(source)
    except (OSError, ValueError):
        return None
    return (source, data) if isinstance(data, dict) and data.get("method") == "dgcrl" else None


#: The default of a setting that depends on an env the library does not know (such a run has no label for it).
UNKNOWN = object()


def _default(key: str, method: str, env: str, config: dict) -> object:
    """The label text of ``key``'s default for this run: naive's reset is none; beta and noise
    follow the run's reading and env (:func:`dgcrl_ref.config.schedule_defaults`); episodes and
    iterations are the env's (:data:`UNKNOWN` for an env the library does not know)."""
    if (key, method) == ("reset", "naive"):
        return "none"
    if key in ("episodes", "iterations"):
        if env not in PRESETS:
            return UNKNOWN
        return str(PRESETS[env].episodes if key == "episodes" else ITERATIONS[env])
    if key == "hidden":  # the policy-gradient baselines' widths (resolve_pg_config)
        return "x".join(map(str, default_hidden(method)))
    if key == "dtype":
        return default_dtype(method)
    if key in ("beta_schedule", "noise_schedule") and env in PRESETS:
        return schedule_defaults(env, method, stored_curriculum(config))[key]
    return DEFAULTS[key]


def label(method: str, variant: Variant) -> str:
    """``method``, and its variant in brackets: ``dgcrl [reset=actor, hidden=64x64]``."""
    return f"{method} [{variant_text(variant)}]" if variant else method


def variant_text(variant: Variant) -> str:
    """The variant alone, as in a label (CSV column ``variant``; empty for a plain run)."""
    return ", ".join(f"{LABELS[key]}={text}" for key, text in variant)


def shared_context(variants_by_env: dict[str, list[tuple[str, Variant]]]) -> dict[str, Variant]:
    """Per env, the :data:`CONTEXT` settings (key, text) that every non-reference run using the
    key shares: the env's common context (e.g. every run started from ``demos=paper-level``).
    ``variants_by_env``: env -> (method, variant) of each of its runs."""
    shared = {}
    for env, entries in variants_by_env.items():
        common = []
        for key in CONTEXT:
            users = [dict(v).get(key) for method, v in entries if key in _used_by(method)]
            if users and users[0] is not None and all(u == users[0] for u in users):
                common.append((key, users[0]))
        if common:
            shared[env] = tuple(common)
    return shared

