"""Invariants of the curriculum loop (Algorithm 1), on a toy environment and a toy learner."""
import numpy as np
import pytest
from fakes import LinearLearner, distance, make_point_env
from hypothesis import given, settings
from hypothesis import strategies as st

from dgcrl_ref import schedule
from dgcrl_ref.curriculum import CurriculumConfig, learn_task, reset_learner
from dgcrl_ref.replay import ReplayBuffer
from dgcrl_ref.repository import Repository

HORIZON = 15


def random_repository(rng, n):
    repo = Repository(act_dim=2, horizon=HORIZON)
    for k in range(n):
        length = int(rng.integers(1, HORIZON + 1))
        repo.add(rng.uniform(-0.3, 0.3, (length, 2)), "initial", k, 0, 0.0)
    return repo


def run_one_task(seed, n_demos, episodes, delta_h, beta_schedule, batch_size=8):
    rng = np.random.default_rng(seed)
    env = make_point_env(HORIZON)
    env.unwrapped.set_task(rng.uniform(-1, 1, 2))
    learner = LinearLearner(2, 2, 1.0, rng=np.random.default_rng(seed + 1))
    buffer = ReplayBuffer(2, 2, 10_000)
    repo = random_repository(rng, n_demos)
    config = CurriculumConfig(episodes=episodes, delta_h=delta_h, batch_size=batch_size,
                              exploration_noise=0.3, beta_schedule=beta_schedule,
                              curriculum="per-episode")
    env.unwrapped.episodes.clear()
    n_before = len(repo)
    record = learn_task(0, env, learner, buffer, repo, config, np.random.default_rng(seed + 2))
    return env.unwrapped, repo, n_before, record, learner


@settings(max_examples=40)
@given(st.integers(0, 10**6), st.integers(1, 8), st.integers(1, 12), st.integers(0, 6),
       st.sampled_from(["paper", "fixed"]))
def test_curriculum_invariants(seed, n_demos, episodes, delta_h, beta_schedule):
    env, repo, n_before, record, _ = run_one_task(seed, n_demos, episodes, delta_h, beta_schedule)
    h = record.horizons
    # h never increases within a task and never goes below 0.
    assert np.all(h >= 0) and np.all(np.diff(h) <= 0)
    # Episodes alternate: selection replays (n_before), then training, evaluation per episode.
    rollouts = env.episodes[n_before:]
    assert len(rollouts) == 2 * episodes
    added = [repo[k] for k in range(n_before, len(repo))]
    threshold, guide, next_added = record.initial_threshold, None, 0
    guide = _initial_guide(env, repo, n_before, record)
    for e in range(episodes):
        train, evaluation = np.array(rollouts[2 * e]), np.array(rollouts[2 * e + 1])
        # The guide's actions are executed exactly for t < h, in both rollouts.
        # (An episode that terminates earlier executes only its own length of the guide.)
        for rollout in (train, evaluation):
            steps = min(h[e], len(rollout))
            np.testing.assert_array_equal(rollout[:steps], guide[:steps])
        r = record.curve[e]
        if r > threshold:
            # Exactly the rollouts that beat the current threshold join, and become the guide.
            demo = added[next_added]
            next_added += 1
            np.testing.assert_array_equal(demo.actions, evaluation)
            assert demo.stored_return == r and demo.episode == e and demo.source == "task"
            threshold, guide = r, demo.actions
    assert next_added == len(added) == record.added
    # The threshold never decreases: stored returns are strictly increasing.
    returns = [record.initial_threshold] + [d.stored_return for d in added]
    assert all(b > a for a, b in zip(returns, returns[1:]))


def _initial_guide(env, repo, n_before, record):
    """The selected demonstration: the first one whose replay earned the initial threshold."""
    for k in range(n_before):
        replay_return = _replayed_return(env, k)
        if replay_return == record.initial_threshold:
            return repo[k].actions
    raise AssertionError("no demonstration earned the initial threshold")


def _replayed_return(env, k):
    actions = np.array(env.episodes[k])
    s, rewards = np.zeros(2), []
    for a in actions:
        s = s + np.clip(a, -1, 1)
        rewards.append(-float(distance(s, env.goal)))  # the env's own formula, to the last bit
    return float(np.array(rewards).sum())


def test_first_horizon_is_the_guide_length():
    env, repo, n_before, record, _ = run_one_task(3, 5, 4, 2, "paper")
    lengths = [repo[k].length for k in range(n_before)]
    assert record.horizons[0] in lengths


def test_updates_start_once_buffer_holds_a_batch():
    env, repo, n_before, record, learner = run_one_task(1, 3, 3, 1, "paper", batch_size=8)
    steps = sum(len(ep) for ep in env.episodes[n_before::2][: 3])
    assert learner.updates == steps - 8 + 1


@pytest.mark.parametrize("strategy,actor,critic", [
    ("both", True, True), ("actor", True, False), ("critic", False, True), ("none", False, False)])
def test_reset_strategies(strategy, actor, critic):
    calls = []

    class Spy:
        def reset(self, actor, critic):
            calls.append((actor, critic))

    buffer = ReplayBuffer(2, 2, 10)
    buffer.add(np.zeros(2), np.zeros(2), 0.0, np.zeros(2), False)
    reset_learner(Spy(), buffer, strategy)
    assert calls == ([] if strategy == "none" else [(actor, critic)])
    assert len(buffer) == (1 if strategy == "none" else 0)


def test_config_refuses_bad_values():
    with pytest.raises(ValueError):
        CurriculumConfig(episodes=0, delta_h=1, batch_size=8, exploration_noise=0.1)
    with pytest.raises(ValueError, match="reset"):
        CurriculumConfig(episodes=5, delta_h=1, batch_size=8, exploration_noise=0.1, reset="all")
    with pytest.raises(ValueError, match="beta"):
        CurriculumConfig(episodes=5, delta_h=1, batch_size=8, exploration_noise=0.1, beta_schedule="x")


def test_same_seed_same_task_record():
    a = run_one_task(11, 4, 6, 2, "paper")
    b = run_one_task(11, 4, 6, 2, "paper")
    np.testing.assert_array_equal(a[3].curve, b[3].curve)
    assert len(a[1]) == len(b[1])


@pytest.mark.parametrize("batched", [False, True])
def test_a_guide_replayed_unchanged_never_joins(batched):
    # delta_h = 0 and a full-length guide: every evaluation replays the guide exactly, so its
    # return equals the threshold to the bit and nothing is added (no copies by rounding).
    env = make_point_env(HORIZON, batched=batched)
    env.unwrapped.set_task(np.array([5.0, 5.0]))  # out of reach: never terminates
    repo = Repository(2, HORIZON)
    rng = np.random.default_rng(4)
    for k in range(6):
        repo.add(rng.uniform(-0.3, 0.3, (HORIZON, 2)), "initial", k, 0, 0.0)
    config = CurriculumConfig(episodes=5, delta_h=0, batch_size=8, exploration_noise=0.3,
                              curriculum="per-episode")
    record = learn_task(0, env, LinearLearner(2, 2, 1.0), ReplayBuffer(2, 2, 1000), repo, config,
                        np.random.default_rng(0))
    assert record.added == 0 and len(repo) == 6
    assert np.all(record.curve == record.initial_threshold)


# --------------------------------------------------------------------------- the per-episode readings

#: A hand-written task: guide of length 8 in an environment of horizon 10, r_thr = -10,
#: Delta_h = 3, E = 4 episodes with beta_schedule "paper" (r_thr < 0: beta_t = 1.3, 1.2, 1.1, 1.0)
#: and these evaluation returns, each from a rollout of 10 steps.
RETURNS = [-12.0, -9.0, -11.5, -8.0]
#: Worked by hand, one row per episode: (h used, r_thr before, rolled back, added).
PER_EPISODE = [
    (8, -10.0, True, False),   # -12 >= 1.3 * -10 = -13: h 8 -> 5; -12 > -10? no
    (5, -10.0, True, True),    # -9 >= -12: h -> 2; -9 > -10: added, r_thr -> -9, h = min(2, 10)
    (2, -9.0, False, False),   # -11.5 >= 1.1 * -9 = -9.9? no; -11.5 > -9? no
    (2, -9.0, True, True),     # -8 >= -9: h -> max(-1, 0) = 0; -8 > -9: added, r_thr -> -8
]
PAPER = [
    (10, -10.0, True, True),   # h starts at H = 10; -12 > 1.3 * -10 = -13: added, h -> 7
    (7, -10.0, True, True),    # -9 > -12: added, h -> 4 (r_thr stays -10)
    (4, -10.0, False, False),  # -11.5 > 1.1 * -10 = -11? no: h stays 4
    (4, -10.0, True, True),    # -8 > -10: added, h -> 1
]


@pytest.mark.parametrize("curriculum,table,h_start", [("per-episode", PER_EPISODE, 8),
                                                      ("paper", PAPER, 10)])
def test_both_readings_decide_as_worked_by_hand(curriculum, table, h_start):
    h, threshold = h_start, -10.0
    for e, (r, (h_used, thr_before, rolled, added)) in enumerate(zip(RETURNS, table)):
        assert (h, threshold) == (h_used, thr_before)
        beta_t = schedule.beta(e, len(RETURNS), threshold, "paper")
        decision = schedule.decide(curriculum, r, threshold, h, beta_t, delta_h=3, rollout_length=10)
        assert (decision.rolled_back, decision.added) == (rolled, added)
        h, threshold = decision.h, decision.threshold
    assert (h, threshold) == ((0, -8.0) if curriculum == "per-episode" else (1, -10.0))


@settings(max_examples=25)
@given(st.integers(0, 10**6), st.sampled_from(["per-episode", "paper"]), st.integers(0, 4))
def test_the_trace_replays_every_decision(seed, curriculum, delta_h):
    """A reader of one task's trace can redo every decision: each row's r, r_thr and beta_t
    give its outcomes through schedule.decide, and the next row's h and r_thr."""
    rng = np.random.default_rng(seed)
    env = make_point_env(HORIZON)
    env.unwrapped.set_task(rng.uniform(-1, 1, 2))
    repo = random_repository(rng, 4)
    config = CurriculumConfig(episodes=8, delta_h=delta_h, batch_size=8, exploration_noise=0.3,
                              curriculum=curriculum)
    record = learn_task(0, env, LinearLearner(2, 2, 1.0, rng=np.random.default_rng(seed)),
                        ReplayBuffer(2, 2, 10_000), repo, config, np.random.default_rng(seed + 1))
    t = record.trace
    assert t["horizons"][0] == (HORIZON if curriculum == "paper" else t["guide_length"][0])
    for e in range(config.episodes):
        assert t["betas"][e] == schedule.beta(e, config.episodes, t["thresholds"][e], "paper")
        decision = schedule.decide(curriculum, t["learning_curves"][e], t["thresholds"][e],
                                   t["horizons"][e], t["betas"][e], delta_h, t["eval_lengths"][e])
        assert (decision.rolled_back, decision.added) == (t["rolled_back"][e], t["added"][e])
        if e + 1 < config.episodes:
            assert (decision.h, decision.threshold) == (t["horizons"][e + 1], t["thresholds"][e + 1])
    if curriculum == "paper":  # the guide and r_thr stay fixed for the task
        assert len(set(t["guide_index"])) == 1 and len(set(t["thresholds"])) == 1
    assert len(repo) == 4 + t["added"].sum()


def expected_decision(curriculum, r, r_thr, h, beta_t, delta_h, length):
    """Each reading's rules written out again from SPEC.md section 3's table, without
    dgcrl_ref.schedule: (rolled back, added, next h, next r_thr)."""
    if curriculum == "paper":  # one test r > beta_t r_thr: add, then h <- max(h - Delta_h, 0)
        passed = r > beta_t * r_thr
        return passed, passed, max(h - delta_h, 0) if passed else h, r_thr
    rolled = r >= beta_t * r_thr  # per-episode: rollback test, then the strict adding test
    h_next = max(h - delta_h, 0) if rolled else h
    if r > r_thr:
        return rolled, True, min(h_next, length), r
    return rolled, False, h_next, r_thr


@settings(max_examples=25)
@given(st.integers(0, 10**6), st.sampled_from(["per-episode", "paper"]), st.integers(0, 4),
       st.sampled_from(["paper", "fixed", "one"]))
def test_an_independent_replay_of_the_trace_agrees(seed, curriculum, delta_h, beta_schedule):
    """Every h, rollback and addition in one task's trace follows from its evaluation returns
    by the rules above; the curve is the evaluation rollout's return, recomputed from the actions
    the environment saw (not the training rollout's)."""
    rng = np.random.default_rng(seed)
    env = make_point_env(HORIZON)
    env.unwrapped.set_task(rng.uniform(-1, 1, 2))
    repo = random_repository(rng, 4)
    config = CurriculumConfig(episodes=8, delta_h=delta_h, batch_size=8, exploration_noise=0.3,
                              beta_schedule=beta_schedule, curriculum=curriculum)
    env.unwrapped.episodes.clear()
    record = learn_task(0, env, LinearLearner(2, 2, 1.0, rng=np.random.default_rng(seed)),
                        ReplayBuffer(2, 2, 10_000), repo, config, np.random.default_rng(seed + 1))
    t, evaluations = record.trace, env.unwrapped.episodes[4 + 1::2]
    assert len(evaluations) == config.episodes
    h, r_thr = t["horizons"][0], record.initial_threshold
    for e, evaluation in enumerate(evaluations):
        assert t["learning_curves"][e] == _replayed_return(env.unwrapped, 4 + 2 * e + 1)
        assert t["train_returns"][e] == _replayed_return(env.unwrapped, 4 + 2 * e)
        assert (t["horizons"][e], t["thresholds"][e]) == (h, r_thr)
        rolled, added, h, r_thr = expected_decision(
            curriculum, t["learning_curves"][e], r_thr, h, t["betas"][e], delta_h, len(evaluation))
        assert (t["rolled_back"][e], t["added"][e]) == (rolled, added)


def test_decisions_follow_the_evaluation_return_not_the_training_one():
    """A hand-made task where the two returns disagree: a 5-step guide of zeros, a policy that
    stays at zero and a goal out of reach give the evaluation rollout (guide, then the noiseless
    policy) the threshold's return exactly, while the noisy training rollouts move and earn
    other returns, some above it; nothing may be added (r = r_thr is not > r_thr)."""
    env = make_point_env(HORIZON)
    env.unwrapped.set_task(np.array([5.0, 5.0]))
    repo = Repository(2, HORIZON)
    repo.add(np.zeros((5, 2)), "initial", 0, 0, 0.0)
    learner = LinearLearner(2, 2, 1.0)
    learner.W[:], learner.b[:] = 0.0, 0.0
    learner.update = lambda batch, smoothing_noise=None: {}  # the policy stays at zero
    config = CurriculumConfig(episodes=6, delta_h=0, batch_size=8, exploration_noise=0.5,
                              reset="none", curriculum="per-episode")
    record = learn_task(0, env, learner, ReplayBuffer(2, 2, 1000), repo, config,
                        np.random.default_rng(0))
    assert np.all(record.curve == record.initial_threshold)
    assert np.any(record.trace["train_returns"] > record.initial_threshold)
    assert record.added == 0 and len(repo) == 1
