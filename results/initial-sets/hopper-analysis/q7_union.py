"""Q5 support: (a) 100-step evaluation rollouts that the build discarded (return did not improve),
(b) ITR AP of the union of every open-loop sequence found in this analysis (a lower bound on
what open-loop ITR can reach on this body), (c) what the v_g > 2/3 tasks would need for 62.90."""
import time, json, itertools
import numpy as np
import common as c
from dgcrl_ref.repository import Repository

t0 = time.time()
vg = c.eval_tasks()[:, 0]; env = c.make_env()
out = {}
# (a) discarded survivors: implied mean |v_x - v_g| of the best 100-step eval rollout per default task
for name in ("E100_K30", "E300_K5", "E30_K50"):
    d = json.load(open(f"{c.OUT}/q4_{name}.json"))
    if "eval_len" not in d: continue
    el, er = np.array(d["eval_len"]), np.array(d["eval_ret"])
    dt = c.default_tasks(d["K"])[:, 0]
    repo = Repository.load(f"{c.OUT}/sets/{name}")
    stored_full = {r.task for r in repo if r.length == 100}
    rows = []
    for k in range(d["K"]):
        i = np.where(el[k] == 100)[0]
        if len(i):
            r = er[k][i].max()
            rows.append(dict(task=k, vg=round(float(dt[k]), 3), n_100_step_evals=int(len(i)),
                             best_ret_100=round(float(r), 1), implied_mean_abs_err=round((100 - r) / 400, 3),
                             stored=k in stored_full, best_ret_any=round(float(er[k].max()), 1)))
    out[f"survivors_{name}"] = rows
# (b) union of everything
seqs = []
for name in ("E10_K50", "E30_K50", "E100_K30", "E300_K5"):
    seqs += [d.actions for d in Repository.load(f"{c.OUT}/sets/{name}")]
for k in (1, 2, 3, 5, 8, 12, 20):
    for a in itertools.product([-1, -0.5, 0, 0.5, 1], repeat=3):
        s = np.zeros((k, 3)); s[:] = a; seqs.append(s)
cem = np.load(f"{c.OUT}/q6_cem_sequences.npz"); seqs += [cem[f] for f in cem.files]
seqs.append(np.zeros((1, 3)))
trs = [c.rollout(env, s, "zero") for s in seqs]
M = np.array([[np.sum(1 - 4 * np.abs(t["vx"] - g)) for g in vg] for t in trs])
bm = M.max(0)
thirds = [(0, 1/3), (1/3, 2/3), (2/3, 1.01)]
out["union"] = dict(n_sequences=len(seqs), itr_ap=float(bm.mean()),
                    by_third={f"[{a:.2f},{b:.2f})": (int(((vg >= a) & (vg < b)).sum()), float(bm[(vg >= a) & (vg < b)].mean())) for a, b in thirds})
# (c) what the top third would need, given the E100_K30 set's low/mid thirds
q5 = json.load(open(f"{c.OUT}/q5.json"))["E100_K30"]["ap_by_vg_third"]
n = [int(((vg >= a) & (vg < b)).sum()) for a, b in thirds]
lo, mid, hi = q5.values()
out["need_top_third_for_62.90"] = dict(counts=n, E100_K30_thirds=[lo, mid, hi],
                                       top_third_needed=(62.90 * 50 - n[0] * lo - n[1] * mid) / n[2],
                                       if_mid_and_top_equal=(62.90 * 50 - n[0] * lo) / (n[1] + n[2]))
out["wall_s"] = time.time() - t0
json.dump(out, open(f"{c.OUT}/q7.json", "w"), indent=1)
print(json.dumps(out, indent=1))
