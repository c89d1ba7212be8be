"""Q4: build a hopper initial set with E episodes x K default tasks, time it, measure its ITR AP.

usage: python q4_build.py E K   -> OUT/sets/E{E}_K{K}/ (repository) and OUT/q4_E{E}_K{K}.json
(OUT: common.py's output folder, default runs/hopper-analysis/out)
"""
import sys, time, json
import numpy as np
import common as c
import dgcrl_ref.initial_demos as idm
from dgcrl_ref.progress import Progress

E, K = int(sys.argv[1]), int(sys.argv[2])
log = dict(eval_ret=[], eval_len=[], train_len=[], task_t=[])
_run, _train = idm.run_episode, idm.training_episode
def run_wrap(*a, **kw):
    ep = _run(*a, **kw); log["eval_ret"].append(ep.ret); log["eval_len"].append(len(ep.rewards)); return ep
def train_wrap(*a, **kw):
    ep = _train(*a, **kw); log["train_len"].append(len(ep.rewards)); return ep
idm.run_episode, idm.training_episode = run_wrap, train_wrap
class P(Progress):
    def episode(self, seed, task, tasks, episode, episodes, h, ret):
        if episode + 1 == episodes:
            log["task_t"].append(time.monotonic() - t0)
            print(f"task {task + 1}/{tasks} done at {time.monotonic() - t0:.0f}s, last eval L {log['eval_len'][-1]}", flush=True)
t0 = time.monotonic()
repo = idm.build_initial_repository("hopper", episodes=E, seed=0, tasks=K, progress=P(K * E, enabled=False))
build_s = time.monotonic() - t0
repo.save(f"{c.OUT}/sets/E{E}_K{K}")
t1 = time.monotonic()
ap, sels = c.itr_ap(repo)
eval_s = time.monotonic() - t1
L = np.array([d.length for d in repo]); R = np.array([d.stored_return for d in repo])
vg = c.eval_tasks()[:, 0]
out = dict(E=E, K=K, build_s=build_s, eval_s=eval_s, n=len(repo), itr_ap=ap,
           train_steps=int(sum(log["train_len"])),
           L=dict(min=int(L.min()), median=float(np.median(L)), mean=float(L.mean()), max=int(L.max()),
                  n_full_100=int((L == 100).sum())),
           stored_return=dict(median=float(np.median(R)), max=float(R.max())),
           eval_len_by_episode_mean=np.array(log["eval_len"]).reshape(K, E).mean(0).tolist(),
           eval_ret_by_episode_mean=np.array(log["eval_ret"]).reshape(K, E).mean(0).tolist(),
           best_eval_len_per_task=np.array(log["eval_len"]).reshape(K, E).max(1).tolist(),
           chosen_len_mean=float(np.mean([repo[s.index].length for s in sels])),
           per_task=[float(s.threshold) for s in sels], task_times=log["task_t"],
           eval_len=np.array(log["eval_len"]).reshape(K, E).tolist(), eval_ret=np.array(log["eval_ret"]).reshape(K, E).tolist(),
           train_len=np.array(log["train_len"]).reshape(K, E).tolist())
json.dump(out, open(f"{c.OUT}/q4_E{E}_K{K}.json", "w"), indent=1)
print(json.dumps({k: v for k, v in out.items() if k not in ("eval_len", "eval_ret", "train_len", "per_task", "task_times", "eval_ret_by_episode_mean", "eval_len_by_episode_mean", "best_eval_len_per_task")}, indent=1))
