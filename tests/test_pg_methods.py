"""The five policy-gradient baselines as methods (dgcrl_ref/pg/naive.py, robust.py, adaptive.py,
maml_method.py, llirl.py on dgcrl_ref/pg/protocol.py): tiny navigation-v1 runs (2 tasks x 2
iterations, small nets) for shapes, determinism, the recorded value taken before the update,
evaluation that leaves the training draws alone, and each method's defining behaviour (where
each task starts); a 2-task hopper run of every method on the PPO path."""
from types import SimpleNamespace

import numpy as np
import pytest

from dgcrl_ref.envs.tasks import validate_tasks
from dgcrl_ref.pg import adaptive, llirl, maml_method, naive, ppo, protocol, robust
from dgcrl_ref.pg.lstm import LSTMPolicy
from dgcrl_ref.presets import get_preset

ENV = "navigation-v1"
TASKS = get_preset(ENV).sample_tasks(2, 0)
ITERATIONS = 2
BATCH = 4  # training rollouts per iteration here; evaluations keep 16, domain randomisation plays 1 at a time
SMALL = {
    "pg-naive": (naive.run, {"hidden": (8, 8)}),
    "robust": (robust.run, {"hidden": (8, 8)}),
    "adaptive": (adaptive.run, {"embed_size": 6, "hidden_size": 6}),
    "maml": (maml_method.run, {"hidden": (8, 8), "meta_batch": 2}),
    "llirl": (llirl.run, {"hidden": (8, 8), "model_hidden": (8, 8)}),
}
METHODS = list(SMALL)


def small_run(method, seed=3, env=ENV, tasks=TASKS, iterations=ITERATIONS, **kwargs):
    run, settings = SMALL[method]
    return run(env, tasks, iterations, np.random.default_rng(seed), batch_size=BATCH,
               **{**settings, **kwargs})


def same_bits(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.fixture
def calls(monkeypatch):
    """Every sample_batch of the task loop, the evaluations and domain randomisation, in order:
    the policy, its parameters when sampling began, the env's task, the batch size, the value."""
    log = []
    real = protocol.sample_batch

    def spy(policy, env, rng, batch_size=protocol.BATCH_SIZE):
        params, task = policy.flat(), env.unwrapped.task
        batch = real(policy, env, rng, batch_size)
        log.append(SimpleNamespace(policy=policy, params=params, task=task, size=batch_size,
                                   value=batch.mean_return))
        return batch

    monkeypatch.setattr(protocol, "sample_batch", spy)
    return log


def split(log, n_tasks=len(TASKS), iterations=ITERATIONS):
    """(training calls [task][iteration], end-of-task evaluations, final evaluations)."""
    train = [c for c in log if c.size == BATCH]
    evals = [c for c in log if c.size == protocol.EVALUATION_EPISODES]
    assert len(train) == n_tasks * iterations and len(evals) == 2 * n_tasks
    return ([train[i * iterations:(i + 1) * iterations] for i in range(n_tasks)],
            evals[:n_tasks], evals[n_tasks:])


# -- every method ---------------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
def test_shapes_and_determinism(method):
    a, b = small_run(method), small_run(method)
    assert a.method == method
    assert a.curves.shape == (2, ITERATIONS) and a.p_end_of_task.shape == a.p_final.shape == (2,)
    for name, value in a.arrays().items():
        assert same_bits(value, b.arrays()[name]), name
        assert np.all(np.isfinite(value)), name
    assert not np.array_equal(small_run(method, seed=4).curves, a.curves)


@pytest.mark.parametrize("method", METHODS)
def test_evaluation_does_not_move_the_training_draws(method):
    on, off = small_run(method), small_run(method, evaluate=False)
    assert same_bits(on.curves, off.curves)
    for name, value in on.extras.items():
        assert same_bits(value, off.extras[name]), name
    assert np.all(np.isnan(off.p_end_of_task)) and np.all(np.isnan(off.p_final))
    assert np.all(np.isfinite(on.p_end_of_task)) and np.all(np.isfinite(on.p_final))


@pytest.mark.parametrize("method", METHODS)
def test_the_recorded_value_is_taken_before_the_update(method, calls):
    result = small_run(method)
    train, ends, finals = split(calls)
    for i, task_calls in enumerate(train):
        for k, call in enumerate(task_calls):
            assert call.value == result.curves[i, k]  # the batch sampled with the parameters ...
            later = task_calls[k + 1] if k + 1 < ITERATIONS else ends[i]
            assert not np.array_equal(later.params, call.params)  # ... before this iteration's update
            assert call.policy is ends[i].policy
        np.testing.assert_array_equal(ends[i].task, TASKS[i])
        assert ends[i].value == result.p_end_of_task[i]
    assert [c.value for c in finals] == list(result.p_final)
    for i, call in enumerate(finals):
        np.testing.assert_array_equal(call.task, TASKS[i])


@pytest.mark.parametrize("method", METHODS)
def test_an_unchanged_policy_scores_the_same_twice(method):
    """Both evaluations of a task use its one evaluation generator: the last task's policy has not
    changed between its two evaluations under Naive, Robust, Adaptive and MAML (nor under LLIRL)."""
    result = small_run(method)
    assert result.p_final[-1] == result.p_end_of_task[-1]


# -- what each method does with its policy --------------------------------------------------------
def test_naive_continues_one_policy(calls):
    small_run("pg-naive")
    train, ends, finals = split(calls)
    np.testing.assert_array_equal(train[1][0].params, ends[0].params)  # task 2 starts where task 1 ended
    assert len({id(c.policy) for c in calls}) == 1
    for call in finals:  # p_i(T): the one policy after the last task
        np.testing.assert_array_equal(call.params, ends[-1].params)


@pytest.mark.parametrize("method", ["robust", "adaptive", "maml"])
def test_every_task_starts_from_the_pretrained_parameters(method, calls):
    small_run(method)
    train, ends, finals = split(calls)
    start = train[0][0].params
    np.testing.assert_array_equal(train[1][0].params, start)
    assert not np.array_equal(ends[0].params, start)  # task 1's fine-tuning moved it; task 2 reloaded
    for call in finals:  # p_i(T): the policy fine-tuned on the last task
        np.testing.assert_array_equal(call.params, ends[-1].params)
    # the start is the pre-trained (or meta-trained) policy, not the initial one
    streams = protocol.Streams.from_rng(np.random.default_rng(3))
    env = protocol.make_env(ENV)
    if method == "adaptive":
        initial = LSTMPolicy(*protocol.dims(env), streams.init, embed_size=6, hidden_size=6)
    else:
        initial = protocol.new_policy(env, streams.init, (8, 8))
    assert initial.params.shape == start.shape and not np.array_equal(initial.params, start)


@pytest.mark.parametrize("method", ["robust", "adaptive"])
def test_domain_randomisation_gives_every_rollout_its_own_task(method, calls):
    small_run(method)
    randomised = [c for c in calls if c.size == 1]
    assert len(randomised) == ITERATIONS * BATCH  # pre-training: BATCH single-episode batches per iteration
    sizes = [c.size for c in calls]
    assert sizes.index(BATCH) == len(randomised)  # all of pre-training comes before the first task
    for k in range(ITERATIONS):
        tasks = np.array([c.task for c in randomised[k * BATCH:(k + 1) * BATCH]])
        assert len(np.unique(tasks, axis=0)) == BATCH
        assert np.all(np.abs(tasks) <= 0.5)


def test_llirl_one_policy_per_cluster(calls):
    tasks = get_preset(ENV).sample_tasks(3, 0)
    result = small_run("llirl", tasks=tasks, cluster_ids=np.array([0, 1, 0]))
    train, ends, finals = split(calls, n_tasks=3)
    # task 2 opens cluster 1: a new policy holding a copy of cluster 0's (the only one)
    np.testing.assert_array_equal(train[1][0].params, ends[0].params)
    assert train[1][0].policy is not train[0][0].policy
    # task 3 is cluster 0 again: its policy continues where task 1 left it, untouched by task 2
    np.testing.assert_array_equal(train[2][0].params, ends[0].params)
    assert train[2][0].policy is train[0][0].policy
    # p_i(T): the policy of task i's cluster at the end
    for i, owner in enumerate([2, 1, 2]):
        np.testing.assert_array_equal(finals[i].params, ends[owner].params)
    np.testing.assert_array_equal(result.extras["cluster_ids"], [0, 1, 0])
    np.testing.assert_array_equal(result.extras["copied_from"], [-1, 0, -1])
    assert "crp_choice" not in result.extras  # no clustering was run


def test_llirl_a_new_cluster_copies_a_random_existing_policy(calls):
    tasks = get_preset(ENV).sample_tasks(3, 0)
    result = small_run("llirl", tasks=tasks, cluster_ids=np.array([0, 1, 2]))
    train, ends, _ = split(calls, n_tasks=3)
    source = result.extras["copied_from"][2]
    assert source in (0, 1) and result.extras["copied_from"][1] == 0
    np.testing.assert_array_equal(train[2][0].params, ends[source].params)
    assert len({id(c[0].policy) for c in train}) == 3


def test_llirl_clusters_the_tasks_itself():
    result = small_run("llirl")
    ids = result.extras["cluster_ids"]
    assert ids.shape == (2,) and ids.dtype == np.int64 and ids[0] == 0 and set(ids) <= {0, 1}
    assert result.extras["crp_choice"].shape == (2,) and result.extras["crp_choice"][0] == 0
    with pytest.raises(ValueError, match="one cluster id per task"):
        small_run("llirl", cluster_ids=np.array([0]))


def test_llirl_data_come_from_the_uniform_random_policy():
    env = protocol.make_env(ENV)
    episodes = llirl.uniform_episodes(env, TASKS[0], np.random.default_rng(0), n=3)
    assert len(episodes.actions) == 3
    for s, a, r, s2 in zip(*episodes):
        assert s.shape == (100, 2) and a.shape == (100, 2) and r.shape == (100,)
        assert np.all(np.abs(a) <= 0.1) and a.std() > 0.04  # U[-0.1, 0.1]: std 0.058
        np.testing.assert_allclose(s2, s + a)  # no clipping needed, no puddles in v1
        np.testing.assert_array_equal(s[1:], s2[:-1])
    assert [llirl.batches_per_task(n) for n in ("navigation-v2", "hopper", "half-cheetah", "ant")] == [1, 3, 1, 3]


# -- the protocol's pieces --------------------------------------------------------------------------
def test_streams_are_fixed_children_of_the_run_generator():
    rng = np.random.default_rng(9)
    a, b = protocol.Streams.from_rng(rng), protocol.Streams.from_rng(rng)
    assert a.train.random() == b.train.random() and a.init.random() == b.init.random()
    draws = {name: getattr(protocol.Streams.from_rng(rng), name).random() for name in protocol.STREAMS[:-1]}
    assert len(set(draws.values())) == len(draws)
    assert a.evaluation_rng(1).random() == a.evaluation_rng(1).random() != a.evaluation_rng(2).random()


def test_randomised_tasks_are_drawn_without_puddle_filtering():
    rng = np.random.default_rng(0)
    tasks = protocol.sample_randomised_tasks("navigation-v3", 200, rng)
    assert tasks.shape == (200, 8) and np.all(np.abs(tasks) <= 0.5)
    illegal = [t for t in tasks if not _legal(3, t)]
    assert len(illegal) > 20  # about 45% of U[-0.5, 0.5]^8 put the start or goal in a puddle
    env = protocol.randomisation_env("navigation-v3")
    protocol.set_task(env, illegal[0])  # taken, and stepped by the same dynamics
    env.reset()
    env.step(np.zeros(2))
    with pytest.raises(ValueError):
        protocol.set_task(protocol.make_env("navigation-v3"), illegal[0])
    legal = protocol.sample_randomised_tasks("navigation-v3", 50, rng, legal_only=True)
    assert all(_legal(3, t) for t in legal)
    hopper = protocol.sample_randomised_tasks("hopper", 100, rng)
    assert hopper.shape == (100, 1) and 0 <= hopper.min() and hopper.max() <= 1


def _legal(version, task):
    try:
        validate_tasks(version, [task])
        return True
    except ValueError:
        return False


def test_learner_for_picks_the_domains_learner():
    env = protocol.make_env(ENV)
    policy = protocol.new_policy(env, np.random.default_rng(0), (4,))
    assert isinstance(protocol.learner_for("navigation", policy), protocol.ReinforceLearner)
    learner = protocol.learner_for("locomotion", policy)
    assert isinstance(learner, protocol.PPOLearner) and learner.adam.params is policy.params
    assert learner.adam.lr == 1e-3 and protocol.learner_for("navigation", policy).lr == 0.02
    with pytest.raises(ValueError):
        protocol.learner_for("atari", policy)


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="tasks"):
        small_run("pg-naive", tasks=np.zeros(2))
    with pytest.raises(ValueError, match="iterations"):
        small_run("pg-naive", iterations=0)


# -- MuJoCo: the PPO path -------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
def test_two_hopper_tasks_on_the_ppo_path(method, monkeypatch):
    pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install -e '.[mujoco]')")
    updates = []
    real = ppo.ppo_update
    monkeypatch.setattr(ppo, "ppo_update", lambda *a, **k: updates.append(1) or real(*a, **k))
    tasks = get_preset("hopper").sample_tasks(2, 0)
    kwargs = dict(env="hopper", tasks=tasks, iterations=1, env_kwargs={"max_episode_steps": 20})
    a, b = small_run(method, **kwargs), small_run(method, **kwargs)
    assert a.curves.shape == (2, 1)
    for name, value in a.arrays().items():
        assert np.all(np.isfinite(value)) and same_bits(value, b.arrays()[name]), name
    pretraining = 1 if method in ("robust", "adaptive") else 0
    assert len(updates) == 2 * (2 + pretraining)  # one PPO update per iteration, two runs


@pytest.mark.parametrize("env", ["navigation-v2", "navigation-v3"])
@pytest.mark.parametrize("method", ["robust", "maml", "llirl"])
def test_the_puddle_versions_run(method, env):
    """Domain randomisation and MAML's tasks without puddle filtering, LLIRL's models of the next
    states (v2) and of both (v3)."""
    result = small_run(method, env=env, tasks=get_preset(env).sample_tasks(2, 1))
    assert all(np.all(np.isfinite(value)) for value in result.arrays().values())
