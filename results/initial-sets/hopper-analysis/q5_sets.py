"""Q4/Q5 analysis of the built sets: ITR AP vs K (first-K-tasks subsets = a K-task build),
full-length demos and their velocities, robustness of long demos to reset noise."""
import sys, time, json, glob, os
import numpy as np
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import common as c
from dgcrl_ref.repository import Repository

t0 = time.time()
vg = c.eval_tasks()[:, 0]
env = c.make_env(); envn = c.make_env(reset_noise_scale=1e-3)
names = sys.argv[1:] or sorted(os.path.basename(p) for p in glob.glob(f"{c.OUT}/sets/E*_K*"))
res = {}
fig, ax = plt.subplots(1, 3, figsize=(16, 4.5))
for name in names:
    repo = Repository.load(f"{c.OUT}/sets/{name}")
    E = int(name.split("_")[0][1:]); Kmax = int(name.split("_")[1][1:])
    dt = c.default_tasks(Kmax)[:, 0]
    trs = [c.rollout(env, d.actions, "zero") for d in repo]
    M = np.array([[np.sum(1 - 4 * np.abs(t["vx"] - g)) for g in vg] for t in trs])
    T = np.array([d.task for d in repo])
    Ks = sorted(set([1, 2, 3, 5, 10, 20, 30, 40, 50, Kmax]) & set(range(1, Kmax + 1)))
    apK = {k: float(M[T < k].max(0).mean()) for k in Ks}
    full = [i for i, t in enumerate(trs) if t["steps"] == 100]
    fullinfo = [dict(demo=i, src_task=int(T[i]), src_vg=float(dt[T[i]]), mean_vx=float(trs[i]["vx"].mean()),
                     mean_vx_last50=float(trs[i]["vx"][50:].mean()), stored=float(repo[i].stored_return),
                     reaches_zeros=bool(repo[i].length < 100)) for i in full]
    # reset-noise robustness of the long (>= 50 steps) demos
    longd = [i for i, t in enumerate(trs) if t["steps"] >= 50]
    rob = []
    for i in longd:
        st = [c.rollout(envn, repo[i].actions, "zero", seed=2000 + s)["steps"] for s in range(5)]
        rob.append(dict(demo=i, nominal=trs[i]["steps"], noisy=st))
    # ITR AP under reset noise 1e-3 (one seed per replay, 3 seeds)
    noisy_ap = []
    for s in range(3):
        tn = [c.rollout(envn, d.actions, "zero", seed=3000 + 7919 * s + j) for j, d in enumerate(repo)]
        noisy_ap.append(float(np.array([[np.sum(1 - 4 * np.abs(t["vx"] - g)) for g in vg] for t in tn]).max(0).mean()))
    best = M.argmax(0)
    res[name] = dict(E=E, K=Kmax, n=len(repo), itr_ap=float(M.max(0).mean()), ap_vs_K=apK,
                     n_full=len(full), n_src_tasks_with_full=len(set(T[full])), full=fullinfo,
                     chosen_steps_mean=float(np.mean([trs[b]["steps"] for b in best])),
                     long_demo_noise=rob, itr_ap_noise_1e_3=noisy_ap,
                     ap_by_vg_third={f"[{a:.2f},{b:.2f})": float(M.max(0)[(vg >= a) & (vg < b)].mean())
                                     for a, b in ((0, 1/3), (1/3, 2/3), (2/3, 1.01))})
    ax[0].plot(list(apK), list(apK.values()), "o-", label=f"E={E}")
    o = np.argsort(vg); ax[1].plot(vg[o], M.max(0)[o], ".-", label=f"E={E}, K={Kmax} (AP {M.max(0).mean():.1f})")
    ax[2].hist([d.length for d in repo], bins=range(0, 102, 4), histtype="step", label=f"E={E}, K={Kmax}", density=True)
ax[0].axhline(62.9, color="gray", ls="--", label="paper 62.90"); ax[0].set_xscale("log")
ax[0].set_xlabel("K default tasks (first K of the build)"); ax[0].set_ylabel("ITR AP (50 eval tasks)"); ax[0].legend()
ax[1].axhline(62.9, color="gray", ls="--"); ax[1].set_xlabel("v_g"); ax[1].set_ylabel("ITR return"); ax[1].legend(fontsize=7)
ax[2].set_xlabel("demo length L"); ax[2].set_title("length distribution (density)"); ax[2].legend(fontsize=7)
fig.tight_layout(); fig.savefig(f"{c.OUT}/q5_sets.png", dpi=90)
res["wall_s"] = time.time() - t0
json.dump(res, open(f"{c.OUT}/q5.json", "w"), indent=1)
print(json.dumps(res, indent=1))
