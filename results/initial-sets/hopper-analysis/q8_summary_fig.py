"""Summary figure: ITR AP of every built set vs its build time, and vs K (from q4/q5/q7 json)."""
import json, os
from pathlib import Path
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
# the folder q4, q5 and q7 wrote to, as common.py names it (default runs/hopper-analysis/out)
OUT = str(Path(__file__).resolve().parents[3] / os.environ.get("HOPPER_ANALYSIS_OUT", "runs/hopper-analysis/out"))
q5 = json.load(open(f"{OUT}/q5.json")); q7 = json.load(open(f"{OUT}/q7.json"))
fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
for name in ("E10_K50", "E30_K50", "E100_K10", "E100_K30", "E300_K5"):
    b = json.load(open(f"{OUT}/q4_{name}.json"))
    ax[0].scatter(b["build_s"] / 60, b["itr_ap"]); ax[0].annotate(name, (b["build_s"] / 60, b["itr_ap"]))
for name in ("E10_K50", "E30_K50", "E100_K30", "E300_K5"):
    k = q5[name]["ap_vs_K"]; ax[1].plot([int(x) for x in k], list(k.values()), "o-", label=name.split("_")[0])
for a in ax:
    a.axhline(62.9, color="gray", ls="--", label="paper ITR 62.90")
    a.axhline(q7["union"]["itr_ap"], color="green", ls=":", label=f"union of all 1661 sequences found ({q7['union']['itr_ap']:.1f})")
ax[0].set_xlabel("build wall time (min, 1 thread, nice 15, shared 2-core host)"); ax[0].set_ylabel("ITR AP, 50 eval tasks")
ax[1].set_xscale("log"); ax[1].set_xlabel("K default tasks (first K of a build)"); ax[1].legend(fontsize=7)
fig.tight_layout(); fig.savefig(f"{OUT}/q8_summary.png", dpi=90)
