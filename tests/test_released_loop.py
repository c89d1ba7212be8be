"""``--curriculum released-code``: the released code's loop (dgcrl_ref.released_loop).

Two kinds of checks: a mirror of the released code's ``js_train`` / ``js_train_navi`` loop,
written here in that code's own shape (one while-loop over environment steps, a global step
counter, a guide pointer, a demo record whose horizon the loop edits) and compared with our
loop bit for bit on random tasks; and hand-worked single tests for each rule.
"""
import gymnasium as gym
import json
from pathlib import Path

import numpy as np
import pytest
from fakes import LinearLearner, make_point_env
from gymnasium.wrappers import TimeLimit
from hypothesis import given, settings
from hypothesis import strategies as st

from dgcrl_ref import released_loop
from dgcrl_ref.curriculum import CurriculumConfig
from dgcrl_ref.released_loop import Guide
from dgcrl_ref.replay import ReplayBuffer
from dgcrl_ref.repository import Repository

H = 15


def task_repository(rng, goal):
    """Random sequences, and a few that walk to the goal in k equal steps (they terminate)."""
    repo = Repository(act_dim=2, horizon=H)
    for k in range(4):
        repo.add(rng.uniform(-0.3, 0.3, (int(rng.integers(1, H + 1)), 2)), "initial", k, 0, 0.0)
    for k in range(3):
        steps = int(rng.integers(2, 8))
        walk = np.repeat(goal[None] / steps, steps + int(rng.integers(0, 4)), axis=0)
        repo.add(walk + rng.normal(0, 0.003, walk.shape), "initial", 4 + k, 0, 0.0)
    return repo


def play(env, policy, demo):
    """The released code's play_one_episode: the demo for ``horizon`` steps, then the actor."""
    obs, _ = env.reset()
    actions, rewards, pointer = [], [], 0
    while True:
        if pointer < demo["horizon"]:
            action = np.asarray(demo["actions"][pointer], dtype=np.float64)
            pointer += 1
        else:
            action = np.asarray(policy(obs), dtype=np.float64)
        obs, reward, terminated, truncated, _ = env.step(action)
        actions.append(action)
        rewards.append(float(reward))
        if terminated or truncated or len(actions) >= H:
            return np.array(actions), float(np.sum(rewards))


def mirror(branch, env, eval_env, learner, buffer, repo, rng, E, delta_h, batch_size, every):
    """The released code's loop for one task, in its own shape. Returns the learning curve,
    every demonstration it would add (duplicates included), and whether each was the guide's
    own replay."""
    selection = repo.select(env, learner.act)
    thr = selection.threshold
    demo = {"actions": repo[selection.index].actions, "horizon": repo[selection.index].length}
    demo["horizon"] -= delta_h
    noise = 0.08 if branch == "navigation" else 0.3
    episode, global_step, step, pointer = 1, 0, 0, 0
    obs, _ = env.reset()
    curve, adds = [], []
    while episode < E + 1:
        global_step += 1
        if demo["horizon"] > 0 and pointer < demo["horizon"]:
            action = np.asarray(demo["actions"][:demo["horizon"]][pointer], dtype=np.float64)
            pointer += 1
        else:
            action = np.asarray(learner.act(obs, noise_std=noise), dtype=np.float64)
        obs_, reward, terminated, truncated, _ = env.step(action)
        buffer.add(obs, action, float(reward), obs_, bool(terminated))
        if len(buffer) >= batch_size:
            learner.update(buffer.sample(batch_size, rng))
        obs = obs_
        step += 1
        if global_step % every == 0:
            new, R = play(eval_env, learner.act, demo)
            if branch == "navigation":
                factor = 1.2
            elif thr > 0:
                factor = min(1.0, 0.7 + 0.4 * episode / E)
            else:
                factor = max(1.0, 1.3 - 0.4 * episode / E)
            if np.round(R, 4) >= np.round(thr, 4) * factor:
                demo["horizon"] = max(demo["horizon"] - delta_h, 0)
                if np.round(R, 4) >= np.round(thr, 4):
                    same = new.shape == demo["actions"].shape and np.array_equal(new, demo["actions"])
                    if branch == "locomotion":
                        if demo["horizon"] <= 0:
                            thr = R
                        demo = {"actions": new, "horizon": len(new)}
                        adds.append((new, same))
                    else:
                        horizon = len(new) if len(new) < len(demo["actions"]) else demo["horizon"]
                        if len(new) < H:  # the code's 100, its H
                            demo = {"actions": new, "horizon": horizon}
                            adds.append((new, same))
                            thr = R
        if terminated or truncated or step >= H:
            step = 0
            if branch == "navigation":
                noise = 0.08 - 0.07 * episode / E
            obs, _ = env.reset()
            curve.append(play(eval_env, learner.act, demo)[1])
            pointer = 0
            episode += 1
    return np.array(curve), adds


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10**6), st.sampled_from(["navigation", "locomotion"]), st.integers(0, 4),
       st.integers(1, 12), st.integers(3, 10))
def test_our_loop_is_the_released_codes(seed, branch, delta_h, episodes, every):
    rng = np.random.default_rng(seed)
    goal = rng.uniform(-1, 1, 2)
    repo = task_repository(rng, goal)

    def world():
        envs = [make_point_env(H), make_point_env(H)]
        for env in envs:
            env.unwrapped.set_task(goal)
        return envs, LinearLearner(2, 2, 1.0, rng=np.random.default_rng(seed + 1)), \
            ReplayBuffer(2, 2, 10_000), np.random.default_rng(seed + 2)

    (env, eval_env), learner, buffer, batch_rng = world()
    ours = _copy(repo)
    config = CurriculumConfig(
        episodes=episodes, delta_h=delta_h, batch_size=8, exploration_noise=0.3, reset="none",
        curriculum="released-code", branch=branch,
        beta_schedule="fixed" if branch == "navigation" else "paper",
        noise_schedule="schedule" if branch == "navigation" else "constant")
    original = released_loop.TEST_EVERY
    released_loop.TEST_EVERY = every
    try:
        record = released_loop.learn_task(0, env, eval_env, learner, buffer, ours, config, batch_rng)
    finally:
        released_loop.TEST_EVERY = original
    (env2, eval_env2), learner2, buffer2, batch_rng2 = world()
    curve, adds = mirror(branch, env2, eval_env2, learner2, buffer2, _copy(repo), batch_rng2,
                         episodes, delta_h, 8, every)
    np.testing.assert_array_equal(record.curve, curve)
    kept = [actions for actions, same in adds if not same]
    assert len(ours) == len(repo) + len(kept) == len(repo) + record.trace["additions"].sum()
    assert record.trace["repeats"].sum() == sum(same for _, same in adds)
    for k, actions in enumerate(kept):
        np.testing.assert_array_equal(ours[len(repo) + k].actions, actions)
    # Tests fall every ``every`` steps of the task, whatever the episodes' lengths.
    assert record.trace["tests"].sum() == record.trace["train_lengths"].sum() // every


def _copy(repo):
    out = Repository(repo.act_dim, repo.horizon)
    for k in range(len(repo)):
        out.add(repo[k].actions, "initial", k, 0, 0.0)
    return out


# --------------------------------------------------------------------------- single tests, by hand


class ScriptedEnv(gym.Env):
    """Rewards from a script whatever the actions; terminates after ``length`` steps."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float64)

    def __init__(self, rewards, length):
        self.rewards, self.length = rewards, length

    def reset(self, *, seed=None, options=None):
        self.t = 0
        return np.zeros(1), {}

    def step(self, action):
        reward = self.rewards[self.t]
        self.t += 1
        return np.zeros(1), reward, self.t >= self.length, False, {}


def one_test(branch, rewards, length, guide_actions, h, r_thr, horizon=10, delta_h=2):
    """Run one test with a scripted test rollout; returns the guide, the repository and the row."""
    env = TimeLimit(ScriptedEnv(rewards, length), max_episode_steps=horizon)
    repo = Repository(1, horizon)
    repo.add(guide_actions, "initial", 0, 0, r_thr)
    guide = Guide(repo[0].actions, 0, h, r_thr)
    learner = LinearLearner(1, 1, 1.0)
    config = CurriculumConfig(episodes=10, delta_h=delta_h, batch_size=8, exploration_noise=0.1,
                              curriculum="released-code", branch=branch,
                              beta_schedule="fixed" if branch == "navigation" else "paper")
    row = {"tests": 0, "passes": 0, "additions": 0, "repeats": 0}
    released_loop._test(guide, env, learner, repo, config, 0, 0, horizon, row)
    return guide, repo, row


def test_returns_are_compared_rounded_to_four_decimals():
    # R = -8.00003 < r_thr = -8, but both round to -8.0: the adding test passes (DGTD3.py 511).
    guide, repo, row = one_test("navigation", [-8.00003] + [0.0] * 9, 5, np.zeros((9, 1)), 6, -8.0)
    assert row == {"tests": 1, "passes": 1, "additions": 1, "repeats": 0, "test_returns": -8.00003,
                   "betas": 1.2}
    assert guide.r_thr == -8.00003 and len(repo) == 2


def test_navigation_keeps_only_rollouts_that_end_before_the_horizon():
    guide, repo, row = one_test("navigation", [-1.0] * 10, 10, np.zeros((9, 1)), 6, -12.0)
    assert (row["passes"], row["additions"], len(repo)) == (1, 0, 1)
    assert (guide.h, guide.r_thr) == (4, -12.0)  # rolled back, nothing else changes


def test_navigation_horizon_grows_to_a_shorter_new_guide():
    # guide of 9 with h = 2: rolled back to 0; the new rollout of 5 < 9 gets h = 5 (lines 516-519).
    guide, repo, row = one_test("navigation", [-1.0] * 10, 5, np.zeros((9, 1)), 2, -6.0)
    assert row["additions"] == 1 and (guide.h, guide.r_thr, len(guide.actions)) == (5, -5.0, 5)


def test_navigation_a_rollout_as_long_as_the_guide_keeps_the_rolled_back_horizon():
    guide, repo, row = one_test("navigation", [-1.0] * 10, 5, np.zeros((5, 1)), 5, -6.0)
    assert (guide.h, len(guide.actions)) == (3, 5)


def test_locomotion_new_guide_is_followed_in_full_and_the_threshold_waits_for_h_zero():
    # h = 6 rolls back to 4 > 0: r_thr stays; the new guide's h is its full length (line 437).
    guide, repo, row = one_test("locomotion", [1.0] * 10, 7, np.zeros((9, 1)), 6, 5.0)
    assert (guide.h, guide.r_thr, len(guide.actions), len(repo)) == (7, 5.0, 7, 2)
    # h = 2 rolls back to 0: r_thr <- R (lines 428-430).
    guide, repo, row = one_test("locomotion", [1.0] * 10, 7, np.zeros((9, 1)), 2, 5.0)
    assert (guide.h, guide.r_thr) == (7, 7.0)


def test_the_guides_own_full_replay_is_a_repeat_not_a_second_copy():
    # The test rollout follows the 5-step guide in full and ends with it: the same actions.
    guide, repo, row = one_test("locomotion", [1.0] * 10, 5, np.full((5, 1), 0.25), 5, 5.0)
    assert (row["additions"], row["repeats"], len(repo), guide.index) == (0, 1, 1, 0)
    assert guide.h == 5


def test_a_failed_rollback_test_changes_nothing():
    guide, repo, row = one_test("navigation", [-2.0] * 10, 5, np.zeros((9, 1)), 6, -5.0)
    assert (row["passes"], guide.h, guide.r_thr, len(repo)) == (0, 6, -5.0, 1)  # -10 < 1.2 * -5


def test_the_first_guided_horizon_is_the_guide_length_less_delta_h():
    rng = np.random.default_rng(3)
    goal = np.array([0.4, 0.2])
    repo = task_repository(rng, goal)
    env, eval_env = make_point_env(H), make_point_env(H)
    for e in (env, eval_env):
        e.unwrapped.set_task(goal)
    config = CurriculumConfig(episodes=2, delta_h=3, batch_size=8, exploration_noise=0.1,
                              curriculum="released-code", branch="navigation",
                              beta_schedule="fixed", noise_schedule="schedule")
    record = released_loop.learn_task(0, env, eval_env, LinearLearner(2, 2, 1.0), ReplayBuffer(2, 2, 100),
                                      repo, config, np.random.default_rng(0))
    t = record.trace
    assert t["horizons"][0] == t["guide_length"][0] - 3


def test_navigation_tasks_below_the_gate_train_without_a_guide():
    env, eval_env = make_point_env(H), make_point_env(H)
    for e in (env, eval_env):
        e.unwrapped.set_task(np.array([30.0, 30.0]))  # far away: every return is far below -25
    repo = task_repository(np.random.default_rng(0), np.array([0.5, 0.5]))
    config = CurriculumConfig(episodes=3, delta_h=3, batch_size=8, exploration_noise=0.1,
                              curriculum="released-code", branch="navigation")
    record = released_loop.learn_task(0, env, eval_env, LinearLearner(2, 2, 1.0), ReplayBuffer(2, 2, 100),
                                      repo, config, np.random.default_rng(0))
    assert record.initial_threshold <= released_loop.NAVIGATION_GATE
    assert np.all(record.trace["guide_index"] == -1) and record.trace["tests"].sum() == 0
    assert np.all(record.horizons == 0) and len(repo) == 7
    # The same task on the locomotion branch is guided: the gate is navigation's alone.
    config = CurriculumConfig(episodes=3, delta_h=3, batch_size=8, exploration_noise=0.1,
                              curriculum="released-code", branch="locomotion")
    record = released_loop.learn_task(0, env, eval_env, LinearLearner(2, 2, 1.0), ReplayBuffer(2, 2, 100),
                                      repo, config, np.random.default_rng(0))
    assert np.all(record.trace["guide_index"] >= 0)
    # --no-navigation-gate: the navigation branch guides it too.
    config = CurriculumConfig(episodes=3, delta_h=3, batch_size=8, exploration_noise=0.1,
                              curriculum="released-code", branch="navigation", navigation_gate=False)
    record = released_loop.learn_task(0, env, eval_env, LinearLearner(2, 2, 1.0), ReplayBuffer(2, 2, 100),
                                      repo, config, np.random.default_rng(0))
    assert record.initial_threshold <= released_loop.NAVIGATION_GATE
    assert np.all(record.trace["guide_index"] >= 0) and np.all(record.horizons > 0)


def test_the_gate_is_an_option_of_the_released_loop_on_navigation_only():
    from dgcrl_ref.config import RunConfig, RunError, resolve_config
    from dgcrl_ref.report.variants import label, variant_of

    config = resolve_config("navigation-v1", "dgcrl", 6, navigation_gate=False)
    assert config.navigation_gate is False and config.to_json()["navigation_gate"] is False
    assert RunConfig.from_json(config.to_json()) == config
    saved = json.loads(json.dumps(config.to_json()))  # as config.json holds it
    assert label("dgcrl", variant_of(Path("config.json"), saved)) == "dgcrl [navigation-gate=off]"
    plain = json.loads(json.dumps(resolve_config("navigation-v1").to_json()))
    assert label("dgcrl", variant_of(Path("config.json"), plain)) == "dgcrl"
    legacy = {k: v for k, v in resolve_config("navigation-v1").to_json().items() if k != "navigation_gate"}
    assert RunConfig.from_json(legacy).navigation_gate is True  # runs made before the option had the gate
    with pytest.raises(RunError, match="--no-navigation-gate applies to the released code's loop"):
        resolve_config("navigation-v1", "dgcrl", 6, navigation_gate=False, curriculum="per-episode")
    with pytest.raises(RunError, match="--no-navigation-gate does not apply to --method reference"):
        resolve_config("navigation-v1", "reference", 6, navigation_gate=False)


def test_the_gated_noise_is_an_option_of_the_gated_loop_only():
    from dgcrl_ref.config import RunConfig, RunError, resolve_config
    from dgcrl_ref.report.variants import label, variant_of

    config = resolve_config("navigation-v1", "dgcrl", 6, gated_noise="initial")
    assert config.gated_noise == "initial" and RunConfig.from_json(config.to_json()) == config
    saved = json.loads(json.dumps(config.to_json()))  # as config.json holds it
    assert label("dgcrl", variant_of(Path("config.json"), saved)) == "dgcrl [gated-noise=initial]"
    carried = json.loads(json.dumps(resolve_config("navigation-v1", gated_noise="carried").to_json()))
    assert label("dgcrl", variant_of(Path("config.json"), carried)) == "dgcrl"
    legacy = {k: v for k, v in resolve_config("navigation-v1").to_json().items() if k != "gated_noise"}
    assert RunConfig.from_json(legacy).gated_noise == "carried"  # runs made before the option
    for refused in ({"curriculum": "per-episode"}, {"navigation_gate": False}):
        with pytest.raises(RunError, match="--gated-noise applies to the released code's loop"):
            resolve_config("navigation-v1", "dgcrl", 6, gated_noise="initial", **refused)
    with pytest.raises(RunError, match="--gated-noise applies to the released code's loop"):
        resolve_config("hopper", "dgcrl", 6, gated_noise="initial")
    with pytest.raises(RunError, match="--gated-noise does not apply to --method reference"):
        resolve_config("navigation-v1", "reference", 6, gated_noise="initial")
    with pytest.raises(RunError, match="unknown gated noise 'loud'"):
        resolve_config("navigation-v1", "dgcrl", 6, gated_noise="loud")
    from dgcrl_ref import cli
    args = cli.run_parser().parse_args(["navigation-v1", "--gated-noise", "initial"])
    assert [c.gated_noise for c in cli._configs(args)] == ["initial"]
    args = cli.run_parser().parse_args(["navigation-v1", "--method", "pg-naive", "--gated-noise", "initial"])
    with pytest.raises(RunError, match="pg-naive is a policy-gradient method: it takes no --gated-noise"):
        cli._configs(args)


class NoiseRecorder(LinearLearner):
    """LinearLearner that remembers every exploration std it is asked for."""

    def act(self, obs, noise_std=0.0):
        if noise_std > 0:
            self.stds.add(noise_std)
        return super().act(obs, noise_std)

    def reset(self, actor=True, critic=True):
        self.stds = set()
        super().reset(actor, critic)


@pytest.mark.parametrize("guided_before, gated_noise, expected",
                         [(False, "carried", 0.05), (True, "carried", 0.01),
                          (False, "initial", 0.05), (True, "initial", 0.05)])
@pytest.mark.parametrize("noise_unit", [1.0, 10.0])
def test_a_gated_task_explores_with_the_noise_the_agent_holds(guided_before, gated_noise, expected,
                                                               noise_unit):
    """DGTD3 starts with action_noise = 0.05 (table A.1) and js_train_navi leaves it at its
    schedule's last value, 0.08 - 0.07 = 0.01: a gated task's TD3 explores with 0.05 until a task
    of the sequence has been guided, with 0.01 after (in the run's noise scale). The diagnostic
    ``gated_noise="initial"`` keeps 0.05 after a guided task too."""
    env, eval_env = make_point_env(H), make_point_env(H)
    for e in (env, eval_env):
        e.unwrapped.set_task(np.array([30.0, 30.0]))  # every return far below the gate
    config = CurriculumConfig(episodes=2, delta_h=3, batch_size=8, exploration_noise=0.05,
                              curriculum="released-code", branch="navigation", noise_schedule="schedule",
                              noise_unit=noise_unit, gated_noise=gated_noise)
    learner = NoiseRecorder(2, 2, 1.0)
    record = released_loop.learn_task(0, env, eval_env, learner, ReplayBuffer(2, 2, 100),
                                      task_repository(np.random.default_rng(0), np.array([0.5, 0.5])),
                                      config, np.random.default_rng(0), guided_before=guided_before)
    assert np.all(record.trace["guide_index"] == -1)
    assert len(learner.stds) == 1 and learner.stds.pop() == pytest.approx(expected * noise_unit)


def test_the_per_episode_loop_refuses_the_released_reading():
    config = CurriculumConfig(episodes=3, delta_h=3, batch_size=8, exploration_noise=0.1)
    from dgcrl_ref.curriculum import learn_task
    with pytest.raises(ValueError, match="released_loop"):
        learn_task(0, make_point_env(H), LinearLearner(2, 2, 1.0), ReplayBuffer(2, 2, 100),
                   Repository(2, H), config, np.random.default_rng(0))
