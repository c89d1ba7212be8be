"""Q10: can this TD3 setup learn a fast 100-step hop at all? One fresh learner, one hopper task
with v_g = 0.9, E training episodes exactly as build-demos trains each default task (same
learner, buffer, noise, batch and update schedule); after every episode the noiseless
evaluation rollout's length and mean velocity error (from r_t = 1 - 4 |v_x - v_g|).

Run from the repository root with the project installed (current main, not the ff35b4b
checkout of q1-q9): python results/initial-sets/hopper-analysis/q10_one_fast_task.py [E]
Writes q10.json to HOPPER_ANALYSIS_OUT (relative to the repository root unless absolute;
default runs/hopper-analysis/out, as common.py); the report's copy is out/q10.json beside this file.
"""
import json
import os
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import dgcrl_ref  # noqa: F401  (registers the environments)
from dgcrl_ref.curriculum import training_episode
from dgcrl_ref.learner import action_bound, make_learner
from dgcrl_ref.presets import get_preset
from dgcrl_ref.replay import ReplayBuffer
from dgcrl_ref.rollout import run_episode

V_G = 0.9
E = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
preset = get_preset("hopper")
env = gym.make(preset.env_id)
env.unwrapped.set_task(np.array([V_G]))
obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
learner_seq, batch_seq = np.random.SeedSequence(0).spawn(2)
learner = make_learner("numpy", obs_dim, act_dim, action_bound(env.action_space), preset.td3,
                       np.random.default_rng(learner_seq))
buffer = ReplayBuffer(obs_dim, act_dim, preset.buffer_size)
batch_rng = np.random.default_rng(batch_seq)
rows, steps, start = [], 0, time.monotonic()
for e in range(E):
    steps += len(training_episode(env, learner, buffer, batch_rng, preset.batch_size,
                                  preset.exploration_noise).actions)
    ev = run_episode(env, learner.act)
    L, ret = len(ev.actions), float(ev.rewards.sum())
    rows.append({"episode": e + 1, "train_steps": steps, "length": L, "return": ret,
                 "mean_velocity_error": (L - ret) / (4 * L)})
    if (e + 1) % 50 == 0:
        best = max(rows, key=lambda r: r["return"])
        print(f"episode {e + 1}: steps {steps}, eval L {L} return {ret:.1f}; best so far "
              f"L {best['length']} return {best['return']:.1f}", flush=True)
full = [r for r in rows if r["length"] == 100]
summary = {"v_g": V_G, "episodes": E, "train_steps": steps, "wall_s": round(time.monotonic() - start, 1),
           "best_return": max(r["return"] for r in rows),
           "full_length_rollouts": len(full),
           "best_full_length": max(full, key=lambda r: r["return"]) if full else None}
out = (Path(__file__).resolve().parents[3]
       / os.environ.get("HOPPER_ANALYSIS_OUT", "runs/hopper-analysis/out") / "q10.json")
out.parent.mkdir(parents=True, exist_ok=True)
out.write_text(json.dumps({"summary": summary, "rows": rows}, indent=1) + "\n")
print(json.dumps(summary))
