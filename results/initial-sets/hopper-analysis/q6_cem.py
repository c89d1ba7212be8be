"""Q5 support: is a 100-step open-loop sequence that tracks v_g physically possible on this body?
Cross-entropy search over open-loop 100-step sequences for a few target velocities, warm-started
from the best "push then zeros" sequence of q3 (constant action a in {-1,-.5,0,.5,1}^3 for k steps,
then zeros); CEM optimises a piecewise-constant residual (5-step blocks, 60 numbers) on top of it.
Then the ITR AP of a repository made of those few sequences."""
import itertools
import time, json
import numpy as np
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import common as c

t0 = time.time()
env = c.make_env(); envn = c.make_env(reset_noise_scale=1e-3)
vg_eval = c.eval_tasks()[:, 0]
BLOCK, NB = 5, 20
BASE = None
def seq(p): return np.clip(BASE + np.repeat(p.reshape(NB, 3), BLOCK, axis=0), -1, 1)
pushes = []
for k in (1, 2, 3, 5, 8, 12, 20):
    for a in itertools.product([-1, -0.5, 0, 0.5, 1], repeat=3):
        s_ = np.zeros((100, 3)); s_[:k] = a; pushes.append((s_, c.rollout(env, s_, "zero")))
def ret(t, g): return float(np.sum(1 - 4 * np.abs(t["vx"] - g)))
rng = np.random.default_rng(0)
targets = [0.1, 0.3, 0.5, 0.7, 0.9]
POP, ELITE, ITERS = 64, 8, 40
targets = [0.1, 0.3, 0.5, 0.7, 0.9, 1.0]
found, curves = {}, {}
nsteps = 0
for g in targets:
    w = int(np.argmax([ret(t, g) for _, t in pushes])); BASE = pushes[w][0]
    warm = ret(pushes[w][1], g)
    mu, sd = np.zeros(NB * 3), np.full(NB * 3, 0.3)
    best, bestp, curve = warm, np.zeros(NB * 3), [warm]
    for it in range(ITERS):
        P = mu + sd * rng.standard_normal((POP, NB * 3))
        if bestp is not None: P[0] = bestp
        R = []
        for p in P:
            t = c.rollout(env, seq(p), "zero"); nsteps += t["steps"]; R.append(ret(t, g))
        R = np.array(R); el = P[np.argsort(R)[-ELITE:]]
        if R.max() > best: best, bestp = float(R.max()), P[R.argmax()].copy()
        mu, sd = el.mean(0), el.std(0) + 0.02
        curve.append(best)
    t = c.rollout(env, seq(bestp), "zero")
    noisy = [c.rollout(envn, seq(bestp), "zero", seed=s) for s in range(5)]
    found[g] = dict(warm_start_ret=warm, ret=best, steps=t["steps"], mean_vx=float(t["vx"].mean()), actions=seq(bestp).tolist(),
                    noisy_ret=[ret(x, g) for x in noisy], noisy_steps=[x["steps"] for x in noisy])
    curves[g] = curve
    print(g, best, t["steps"], round(time.time() - t0), flush=True)
# repository of the 5 found sequences (plus a 1-step zero demo) -> ITR AP on the 50 eval tasks
trs = [c.rollout(env, np.array(found[g]["actions"]), "zero") for g in targets]
trs.append(c.rollout(env, np.zeros((1, 3)), "zero"))
M = np.array([[ret(t, g) for g in vg_eval] for t in trs])
out = dict(targets=targets, per_target={g: {k: v for k, v in found[g].items() if k != "actions"} for g in targets},
           itr_ap_cem=float(M[:len(targets)].max(0).mean()), itr_ap_cem_plus_zero=float(M.max(0).mean()),
           env_steps=nsteps, wall_s=time.time() - t0)
json.dump(out, open(f"{c.OUT}/q6.json", "w"), indent=1)
np.savez(f"{c.OUT}/q6_cem_sequences.npz", **{f"vg{g}": np.array(found[g]["actions"]) for g in targets})
print(json.dumps(out, indent=1))
fig, ax = plt.subplots(1, 2, figsize=(11, 4))
for g in targets: ax[0].plot(curves[g], label=f"v_g={g}")
ax[0].set_xlabel("CEM iteration"); ax[0].set_ylabel("best return"); ax[0].legend()
o = np.argsort(vg_eval); ax[1].plot(vg_eval[o], M.max(0)[o], ".-", label=f"ITR, 6 CEM sequences + zeros (AP {M.max(0).mean():.1f})")
ax[1].axhline(62.9, color="gray", ls="--", label="paper 62.90"); ax[1].set_xlabel("v_g"); ax[1].legend(fontsize=8)
fig.tight_layout(); fig.savefig(f"{c.OUT}/q6_cem.png", dpi=90)
