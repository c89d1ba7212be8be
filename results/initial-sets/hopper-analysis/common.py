"""Shared helpers for the hopper analysis (imports dgcrl_ref from the frozen checkout).

Paths, both relative to the repository root unless given absolute (report.md, "Code"):
HOPPER_ANALYSIS_SRC, the folder holding the package dgcrl_ref of commit ff35b4b (default
runs/hopper-analysis/src, made by ``git archive ff35b4b dgcrl_ref | tar -x -C
runs/hopper-analysis/src``), and HOPPER_ANALYSIS_OUT, where the scripts write (default
runs/hopper-analysis/out; the outputs of the report are in out/ beside this file).
"""
import os, sys, time
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
SRC = REPO / os.environ.get("HOPPER_ANALYSIS_SRC", "runs/hopper-analysis/src")
OUT = str(REPO / os.environ.get("HOPPER_ANALYSIS_OUT", "runs/hopper-analysis/out"))
if not (SRC / "dgcrl_ref" / "__init__.py").is_file():
    sys.exit(f"{SRC}: no dgcrl_ref of commit ff35b4b; from the repository root: mkdir -p {SRC} && "
             f"git archive ff35b4b dgcrl_ref | tar -x -C {SRC}")
os.makedirs(OUT, exist_ok=True)
sys.path.insert(0, str(SRC))
import numpy as np
import gymnasium as gym
import dgcrl_ref
assert Path(dgcrl_ref.__file__).resolve().is_relative_to(SRC.resolve()), dgcrl_ref.__file__
from dgcrl_ref.presets import PRESETS, EVALUATION_TASK_SEED, DEFAULT_TASK_SEED
from dgcrl_ref.repository import Repository
from dgcrl_ref.rollout import zero_policy
from dgcrl_ref.runner import shipped_demos_dir

PRESET = PRESETS["hopper"]
H = 100


def eval_tasks():
    return PRESET.sample_tasks(50, EVALUATION_TASK_SEED)


def default_tasks(k=50):
    return PRESET.sample_tasks(k, DEFAULT_TASK_SEED)


def shipped():
    return Repository.load(shipped_demos_dir("hopper"))


def make_env(**kw):
    return gym.make(PRESET.env_id, **kw)


def health(base):
    """Which Hopper-v5 health conditions fail now: (z_bad, angle_bad, state_bad)."""
    z, angle = base.data.qpos[1:3]
    state = base.state_vector()[2:]
    lo, hi = base._healthy_state_range
    zlo, zhi = base._healthy_z_range
    alo, ahi = base._healthy_angle_range
    return (not (zlo < z < zhi), not (alo < angle < ahi),
            not bool(np.all((lo < state) & (state < hi))))


def rollout(env, actions, continuation="zero", seed=None, H=H):
    """Replay `actions`, then continuation ('zero', 'hold' = last action, or callable obs->a).

    Returns a dict with return, steps, terminated, cause, seq_steps, cont_steps, traces."""
    base = env.unwrapped
    obs, _ = env.reset(seed=seed)
    L = len(actions) if actions is not None else 0
    act_dim = env.action_space.shape[0]
    rewards, zs, angles, vx = [], [], [], []
    terminated = False
    cause = None
    for t in range(H):
        if t < L:
            a = actions[t]
        elif continuation == "zero":
            a = np.zeros(act_dim)
        elif continuation == "hold":
            a = actions[L - 1] if L else np.zeros(act_dim)
        else:
            a = continuation(obs)
        obs, r, terminated, truncated, info = env.step(np.asarray(a, dtype=np.float64))
        rewards.append(r); vx.append(info["x_velocity"])
        zs.append(base.data.qpos[1]); angles.append(base.data.qpos[2])
        if terminated:
            zb, ab, sb = health(base)
            cause = "+".join(n for n, b in (("z", zb), ("angle", ab), ("state", sb)) if b)
            break
        if truncated:
            break
    steps = len(rewards)
    return dict(ret=float(np.sum(rewards)), steps=steps, terminated=bool(terminated), cause=cause,
                seq_steps=min(L, steps), cont_steps=max(0, steps - L),
                rewards=np.array(rewards), z=np.array(zs), angle=np.array(angles), vx=np.array(vx))


def itr_ap(repo, tasks=None, env=None):
    """ITR AP exactly as the runner computes it: mean over tasks of select(...).threshold."""
    env = env or make_env()
    tasks = eval_tasks() if tasks is None else tasks
    act = zero_policy(env.action_space.shape[0])
    sels = []
    for task in tasks:
        env.unwrapped.set_task(task)
        sels.append(repo.select(env, act))
    return float(np.mean([s.threshold for s in sels])), sels
