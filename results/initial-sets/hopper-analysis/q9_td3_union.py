"""ITR AP of unions of the TD3-built sets only (no hand-made sequences)."""
import time, json, numpy as np, common as c
from dgcrl_ref.repository import Repository
t0 = time.time(); env = c.make_env(); vg = c.eval_tasks()[:, 0]
rows = {}
for name in ("E10_K50", "E30_K50", "E100_K30", "E300_K5"):
    trs = [c.rollout(env, d.actions, "zero") for d in Repository.load(f"{c.OUT}/sets/{name}")]
    rows[name] = np.array([[np.sum(1 - 4 * np.abs(t["vx"] - g)) for g in vg] for t in trs]).max(0)
out = {"E100_K30+E300_K5": float(np.maximum(rows["E100_K30"], rows["E300_K5"]).mean()),
       "all_four_td3_sets": float(np.max(list(rows.values()), axis=0).mean()),
       "top_third_all_four": float(np.max(list(rows.values()), axis=0)[vg >= 2/3].mean()), "wall_s": time.time() - t0}
json.dump(out, open(f"{c.OUT}/q9.json", "w"), indent=1); print(out)
