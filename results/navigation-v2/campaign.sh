#!/usr/bin/env bash
# The navigation-v2 reproduction (issue #25) as sweeps, in the order that gives the most per
# hour: the reference and naive baselines first (they never consult a curriculum, so no change
# to the curriculum reading affects them), then the dgcrl/itr/etr main runs, then the studies.
# Run it from the repository root in the project's environment; run it again and each sweep
# resumes where it stopped (finished points are skipped). python results/harvest.py SWEEP DEST
# then copies the finished runs into results/navigation-v2/campaign/. The paper-level v2 set is
# 9.1 short of the paper's ITR (issue #25): rebuild it first, before the dgcrl/itr/etr sweeps.
set -u
S=${SWEEPS:-runs/sweeps}
python -m dgcrl_ref sweep --envs navigation-v2 --methods reference naive --seeds 6 14 20 202 405 \
    --out $S/nav2-baselines --jobs 2 --quiet
python -m dgcrl_ref sweep --envs navigation-v2 --methods dgcrl itr etr --seeds 6 14 20 202 405 \
    --demos paper-level --no-reference --out $S/nav2-main --jobs 2 --quiet
python -m dgcrl_ref sweep ablation-reset sensitivity-demos curriculum --envs navigation-v2 \
    --seeds 6 14 20 --demos paper-level --out $S/nav2-studies --jobs 2 --quiet
# Nothing reset between tasks: the setting the released code ran (its reset calls are commented out).
python -m dgcrl_ref sweep --envs navigation-v2 --methods dgcrl --reset none --seeds 6 14 20 \
    --demos paper-level --no-reference --out $S/nav2-reset-none --jobs 2 --quiet
