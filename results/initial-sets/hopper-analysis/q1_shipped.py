"""Q1: the shipped hopper set: stored returns, lengths, replay fidelity, eval-task best demos."""
import time, json
import numpy as np
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import common as c

t0 = time.time()
repo = c.shipped()
env = c.make_env()
base = env.unwrapped
L = np.array([d.length for d in repo]); R = np.array([d.stored_return for d in repo])
T = np.array([d.task for d in repo]); E = np.array([d.episode for d in repo])
out = {"n": len(repo), "tasks_covered": int(len(set(T)))}
out["L"] = dict(min=int(L.min()), median=float(np.median(L)), mean=float(L.mean()), max=int(L.max()),
                n_full_100=int((L == 100).sum()), hist=np.histogram(L, bins=[0,10,20,30,40,50,60,80,100,101])[0].tolist())
out["stored_return"] = dict(min=float(R.min()), median=float(np.median(R)), mean=float(R.mean()), max=float(R.max()),
                            n_positive=int((R > 0).sum()))
out["per_default_task_best"] = dict(mean=float(np.mean([R[T == k].max() for k in set(T)])))
out["episode_index_hist"] = np.bincount(E, minlength=10).tolist()
# demos per default task
out["demos_per_task_hist"] = np.bincount(np.bincount(T)).tolist()

# --- replay each demo on its own source default task, with zero continuation ---
dtasks = c.default_tasks(50)
diffs, rep_steps, rep_causes = [], [], {}
for d in repo:
    base.set_task(dtasks[d.task])
    r = c.rollout(env, d.actions, "zero")
    diffs.append(r["ret"] - d.stored_return); rep_steps.append(r["steps"])
    rep_causes[r["cause"]] = rep_causes.get(r["cause"], 0) + 1
diffs = np.array(diffs); rep_steps = np.array(rep_steps)
out["replay_source"] = dict(max_abs_diff=float(np.abs(diffs).max()), n_exact=int((diffs == 0).sum()),
                            steps_equal_L=int((rep_steps == L).sum()), causes=rep_causes)
# termination cause of each demonstration's own (recorded) episode = the replay's cause
# --- what zero actions do from the initial state ---
zero = {}
for vg in (0.0, 0.25, 0.5, 1.0):
    base.set_task(np.array([vg]))
    r = c.rollout(env, np.zeros((0, 3)), "zero")
    zero[vg] = dict(ret=r["ret"], steps=r["steps"], cause=r["cause"],
                    final_z=float(r["z"][-1]), final_angle=float(r["angle"][-1]),
                    mean_vx=float(r["vx"].mean()))
out["zero_from_start"] = zero
zr = c.rollout(env, np.zeros((0, 3)), "zero"); zero_trace = zr

# --- evaluation tasks: best demo (runner's selection) and its episode ---
ap, sels = c.itr_ap(repo, env=env)
out["itr_ap"] = ap
tasks = c.eval_tasks()
rows = []
for i, (task, s) in enumerate(zip(tasks, sels)):
    base.set_task(task)
    d = repo[s.index]
    r = c.rollout(env, d.actions, "zero")
    assert r["ret"] == s.threshold, (r["ret"], s.threshold)
    rows.append(dict(task=i, vg=float(task[0]), best=int(s.index), best_L=d.length, ret=r["ret"],
                     steps=r["steps"], seq_steps=r["seq_steps"], zero_steps=r["cont_steps"],
                     cause=r["cause"], n_pos_demos=int((s.returns > 0).sum()),
                     mean_vx=float(r["vx"].mean())))
steps = np.array([x["steps"] for x in rows]); zs = np.array([x["zero_steps"] for x in rows])
vg = np.array([x["vg"] for x in rows]); ret = np.array([x["ret"] for x in rows])
causes = {}
for x in rows: causes[x["cause"]] = causes.get(x["cause"], 0) + 1
out["eval"] = dict(ap=ap, ret_min=float(ret.min()), ret_max=float(ret.max()), ret_median=float(np.median(ret)),
                   steps_mean=float(steps.mean()), steps_median=float(np.median(steps)), steps_max=int(steps.max()),
                   n_full_100=int((steps == 100).sum()), zero_steps_mean=float(zs.mean()),
                   zero_frac_of_steps=float(zs.sum() / steps.sum()), causes=causes,
                   distinct_best=int(len(set(x["best"] for x in rows))),
                   best_L_mean=float(np.mean([x["best_L"] for x in rows])),
                   corr_ret_vg=float(np.corrcoef(vg, ret)[0, 1]),
                   ap_vg_lt_025=float(ret[vg < 0.25].mean()), ap_vg_ge_025=float(ret[vg >= 0.25].mean()),
                   n_vg_lt_025=int((vg < 0.25).sum()))
# reward structure: what a perfect-tracking / standing hopper would score
out["reward_structure"] = dict(
    standing_still_100_steps_mean_over_eval=float(np.mean(100 * (1 - 4 * vg))),
    n_eval_tasks_vg_gt_025=int((vg > 0.25).sum()))
out["wall_s"] = time.time() - t0
json.dump(dict(summary=out, rows=rows), open(f"{c.OUT}/q1.json", "w"), indent=1)
print(json.dumps(out, indent=1))
for x in rows[:50]:
    print(x)

# --- figures ---
fig, ax = plt.subplots(2, 3, figsize=(15, 8))
ax[0, 0].hist(R, bins=30); ax[0, 0].set_title("shipped set: stored returns (109)"); ax[0, 0].set_xlabel("return")
ax[0, 1].hist(L, bins=range(0, 102, 2)); ax[0, 1].set_title("shipped set: demo length L"); ax[0, 1].set_xlabel("L (steps)")
ax[0, 2].scatter(L, R, s=10); ax[0, 2].set_xlabel("L"); ax[0, 2].set_ylabel("stored return"); ax[0, 2].set_title("return vs length")
ax[1, 0].scatter(vg, ret, s=12); ax[1, 0].plot([0, 1], [0, 0], "k:"); ax[1, 0].set_xlabel("v_g (eval task)")
ax[1, 0].set_ylabel("ITR return (best demo + zeros)"); ax[1, 0].set_title(f"ITR per eval task, AP={ap:.2f}")
seq = np.array([x["seq_steps"] for x in rows])
o = np.argsort(vg)
ax[1, 1].bar(range(50), seq[o], label="demo actions"); ax[1, 1].bar(range(50), zs[o], bottom=seq[o], label="zero actions")
ax[1, 1].set_xlabel("eval task (sorted by v_g)"); ax[1, 1].set_ylabel("steps before termination"); ax[1, 1].legend()
ax[1, 1].set_title("episode length of ITR's best demo")
ax[1, 2].plot(zero_trace["z"], label="z"); ax[1, 2].plot(zero_trace["angle"], label="torso angle")
ax[1, 2].axhline(0.7, color="r", ls=":"); ax[1, 2].axhline(-0.2, color="g", ls=":"); ax[1, 2].axhline(0.2, color="g", ls=":")
ax[1, 2].set_title(f"all-zero actions from start: {zero_trace['steps']} steps, ends by {zero_trace['cause']}")
ax[1, 2].legend(); ax[1, 2].set_xlabel("step")
fig.tight_layout(); fig.savefig(f"{c.OUT}/q1_shipped.png", dpi=90)
