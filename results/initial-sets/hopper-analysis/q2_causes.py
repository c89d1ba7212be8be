"""Q2: short sequences vs initial-state sensitivity vs reward structure."""
import time, json
import numpy as np
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import common as c

t0 = time.time()
repo = c.shipped()
tasks = c.eval_tasks(); vg = tasks[:, 0]
out = {}

# (a) dynamics are task-independent: one rollout per demo gives its vx trace and length;
# the return on any task is sum_t (1 - 4|vx_t - vg|). Check against the runner's selection.
env = c.make_env()
traces = [c.rollout(env, d.actions, "zero") for d in repo]
def ret_matrix(trs):  # (n_demos, n_tasks)
    return np.array([[np.sum(1 - 4 * np.abs(t["vx"] - g)) for g in vg] for t in trs])
M = ret_matrix(traces)
ap, sels = c.itr_ap(repo, env=env)
out["trace_trick_check"] = dict(ap_runner=ap, ap_trace=float(M.max(0).mean()),
                                max_abs_diff=float(np.abs(M - np.array([s.returns for s in sels]).T).max()))
# reward decomposition of ITR's choice: alive bonus (= episode length) vs velocity penalty
best = M.argmax(0)
lens = np.array([traces[b]["steps"] for b in best])
pen = np.array([4 * np.abs(traces[b]["vx"] - g).sum() for b, g in zip(best, vg)])
out["decomposition"] = dict(mean_alive_bonus=float(lens.mean()), mean_velocity_penalty=float(pen.mean()),
                            ap=float((lens - pen).mean()),
                            upper_bound_perfect_tracking_same_lengths=float(lens.mean()),
                            mean_abs_vel_error_per_step=float(pen.sum() / 4 / lens.sum()))
# what the paper's 62.90 implies: with 100 steps alive, mean |v_x - v_g| = (100 - 62.9)/400
out["paper_implies"] = dict(mean_abs_error_if_100_steps=(100 - 62.90) / 400,
                            min_mean_length=62.90)

# (b) short sequences: L of every demo, and does the hopper fall at L or later?
L = np.array([d.length for d in repo]); steps = np.array([t["steps"] for t in traces])
out["short"] = dict(L_median=float(np.median(L)), L_max=int(L.max()),
                    n_terminated_at_L=int((steps == L).sum()), n_reaching_zeros=int((steps > L).sum()))
# prefixes + zeros: is the hopper recoverable by zeros if the sequence is cut k steps before its end?
rec = {}
for back in (1, 2, 3, 5, 8):
    surv, alive = 0, []
    for d in repo:
        k = d.length - back
        if k < 1: continue
        t = c.rollout(env, d.actions[:k], "zero")
        alive.append(t["steps"]); surv += t["steps"] == 100
    rec[back] = dict(n=len(alive), n_survive_100=int(surv), mean_steps=float(np.mean(alive)))
out["prefix_then_zeros"] = rec
# prefixes that do survive: what ITR AP would a set of all first-k prefixes (+zeros) give?
pref = []
for d in repo:
    for k in range(1, d.length + 1):
        pref.append(c.rollout(env, d.actions[:k], "zero"))
P = ret_matrix(pref)
out["all_prefixes_plus_zeros"] = dict(n=len(pref), n_survive_100=int(sum(t["steps"] == 100 for t in pref)),
                                      itr_ap=float(P.max(0).mean()),
                                      itr_ap_with_original=float(np.maximum(P.max(0), M.max(0)).mean()))

# (c) sensitivity to the initial state: reset noise 1e-3 (and Gymnasium's default 5e-3)
noise = {}
chosen = sorted(set(int(b) for b in best))
for scale in (1e-6, 1e-3, 5e-3):
    envn = c.make_env(reset_noise_scale=scale)
    per_seed_ap, dL, per_demo = [], [], {}
    for seed in range(5):
        trs = [c.rollout(envn, d.actions, "zero", seed=1000 + seed) for d in repo]
        per_seed_ap.append(float(ret_matrix(trs).max(0).mean()))
        dL += [t["steps"] - s for t, s in zip(trs, steps)]
        for b in chosen:
            per_demo.setdefault(b, []).append(trs[b]["steps"])
    zs = [c.rollout(envn, np.zeros((0, 3)), "zero", seed=1000 + s)["steps"] for s in range(5)]
    noise[scale] = dict(itr_ap_per_seed=per_seed_ap, mean_abs_dL=float(np.mean(np.abs(dL))),
                        max_dL=int(np.max(dL)), min_dL=int(np.min(dL)),
                        chosen_demo_steps={str(b): per_demo[b] for b in chosen},
                        zero_actions_steps=zs)
out["reset_noise"] = noise
out["chosen_demo_nominal_steps"] = {str(b): int(steps[b]) for b in chosen}

# (d) reward structure: per-step reward of standing still vs falling
out["reward_structure"] = dict(
    standing_still_per_step="1 - 4 v_g: negative for v_g > 0.25 (40 of 50 eval tasks)",
    frac_eval_tasks_vg_gt_025=float((vg > 0.25).mean()),
    falling_ends_episode_with_no_penalty=True)
out["wall_s"] = time.time() - t0
json.dump(out, open(f"{c.OUT}/q2.json", "w"), indent=1)
print(json.dumps(out, indent=1))

fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
for b in chosen:
    t = traces[b]; ax[0].plot(t["angle"], label=f"demo {b} (L={repo[b].length})")
ax[0].axhline(-0.2, color="r", ls=":"); ax[0].axhline(0.2, color="r", ls=":")
ax[0].set_title("torso angle of ITR's chosen demos (nominal start)"); ax[0].set_xlabel("step"); ax[0].legend(fontsize=7)
for b in chosen:
    ax[1].plot(traces[b]["vx"], label=f"demo {b}")
ax[1].set_title("x velocity of chosen demos"); ax[1].set_xlabel("step")
g = np.linspace(0, 1, 101)
ax[2].plot(g, 100 * (1 - 4 * g), label="stand still 100 steps (v_x=0)")
ax[2].plot(g, 100 - 0 * g, label="perfect tracking 100 steps")
ax[2].plot(g, lens.mean() * np.ones_like(g), label=f"perfect tracking for {lens.mean():.0f} steps")
ax[2].scatter(vg, M.max(0), s=10, c="k", label="ITR shipped set")
ax[2].axhline(62.9, color="gray", ls="--", label="paper ITR AP 62.90"); ax[2].set_ylim(-320, 110)
ax[2].set_xlabel("v_g"); ax[2].set_ylabel("return"); ax[2].legend(fontsize=7); ax[2].set_title("reward structure")
fig.tight_layout(); fig.savefig(f"{c.OUT}/q2_causes.png", dpi=90)
