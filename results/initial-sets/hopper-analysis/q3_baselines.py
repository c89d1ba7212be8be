"""Q3: trivial open-loop baselines on the 50 evaluation tasks (ITR-style: one sequence, then zeros)."""
import time, json, itertools
import numpy as np
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import common as c

t0 = time.time()
repo = c.shipped(); env = c.make_env()
vg = c.eval_tasks()[:, 0]
def rets(t):  # returns of one rollout on every eval task (dynamics do not depend on the task)
    return np.array([np.sum(1 - 4 * np.abs(t["vx"] - g)) for g in vg])
out = {}
# check the trick once against a real env with set_task
t = c.rollout(env, np.full((100, 3), 0.3), "zero"); env.unwrapped.set_task(vg[:1])
chk = c.rollout(env, np.full((100, 3), 0.3), "zero")["ret"]
assert abs(chk - rets(t)[0]) < 1e-9

# 1. all-zero actions for 100 steps
z = c.rollout(env, np.zeros((100, 3)), "zero"); zr = rets(z)
out["zeros_100"] = dict(ap=float(zr.mean()), steps=z["steps"], mean_vx=float(z["vx"].mean()),
                        ap_vg_lt_025=float(zr[vg < 0.25].mean()))
# 2. constant actions for 100 steps, grid {-1,-0.5,0,0.5,1}^3
grid = [np.array(a) for a in itertools.product([-1, -0.5, 0, 0.5, 1], repeat=3)]
C = []; Cst = []
for a in grid:
    t = c.rollout(env, np.tile(a, (100, 1)), "zero"); C.append(rets(t)); Cst.append(t["steps"])
C = np.array(C); Cst = np.array(Cst)
b = int(C.mean(1).argmax())
out["constant_100"] = dict(n=len(grid), best_single_action=grid[b].tolist(), best_single_ap=float(C[b].mean()),
                           best_single_steps=int(Cst[b]), per_task_oracle_ap=float(C.max(0).mean()),
                           n_survive_100=int((Cst == 100).sum()), steps_median=float(np.median(Cst)))
# 3. constant action for k steps, then zeros (a "push")
K = (1, 2, 3, 5, 8, 12, 20)
PK = {}; allp = []
for k in K:
    rows = []
    for a in grid:
        t = c.rollout(env, np.tile(a, (k, 1)), "zero"); rows.append(rets(t)); allp.append((k, a, t["steps"]))
    rows = np.array(rows); PK[k] = rows
    out.setdefault("push_then_zeros", {})[k] = dict(best_single_ap=float(rows.mean(1).max()),
                                                    per_task_oracle_ap=float(rows.max(0).mean()))
Pall = np.concatenate([PK[k] for k in K])
out["push_then_zeros_repository_ap"] = float(Pall.max(0).mean())  # ITR over a set of 875 push sequences
# 4. best demo followed by zeros vs followed by holding its last action
ap0, sels = c.itr_ap(repo, env=env)
hold = []; hold_steps = []; zero_steps = []
for d in repo:
    th = c.rollout(env, d.actions, "hold"); hold.append(rets(th)); hold_steps.append(th["steps"])
hold = np.array(hold)
out["best_demo"] = dict(zeros_ap=ap0, hold_last_ap=float(hold.max(0).mean()),
                        note="every demo terminates at its own last step, so the continuation never runs",
                        n_demos_reaching_continuation=int(sum(s > d.length for s, d in zip(hold_steps, repo))))
# 5. shipped set plus a one-step zero demo (= all zeros under ITR's zero continuation)
out["shipped_plus_zero_demo_ap"] = float(np.maximum(np.array([s.threshold for s in sels]), zr).mean())
out["wall_s"] = time.time() - t0
json.dump(out, open(f"{c.OUT}/q3.json", "w"), indent=1)
print(json.dumps(out, indent=1))

o = np.argsort(vg)
fig, ax = plt.subplots(figsize=(8, 4.5))
ax.plot(vg[o], np.array([s.threshold for s in sels])[o], "k.-", label=f"ITR shipped set (AP {ap0:.1f})")
ax.plot(vg[o], zr[o], label=f"all zeros (AP {zr.mean():.1f})")
ax.plot(vg[o], C[b][o], label=f"best constant action (AP {C[b].mean():.1f})")
ax.plot(vg[o], C.max(0)[o], label=f"per-task best constant (AP {C.max(0).mean():.1f})")
ax.plot(vg[o], Pall.max(0)[o], label=f"push k steps then zeros, best per task (AP {Pall.max(0).mean():.1f})")
ax.axhline(62.9, color="gray", ls="--", label="paper ITR AP 62.90")
ax.set_ylim(-120, 105); ax.set_xlabel("v_g"); ax.set_ylabel("return"); ax.legend(fontsize=7)
ax.set_title("trivial open-loop baselines on the 50 eval tasks")
fig.tight_layout(); fig.savefig(f"{c.OUT}/q3_baselines.png", dpi=90)
