#!/usr/bin/env bash
# The navigation-v3 reproduction (issue #14) as three sweeps, in the order that gives the most per
# hour: the dgcrl/itr/etr main runs, the reference and naive baselines, then the studies. Run it
# from the repository root in the project's environment; run it again and each sweep resumes
# where it stopped. python results/harvest.py SWEEP DEST then copies the finished runs into results/.
set -u
S=${SWEEPS:-runs/sweeps}
python -m dgcrl_ref sweep --envs navigation-v3 --methods dgcrl itr etr --seeds 6 14 20 202 405 \
    --demos paper-level --no-reference --out $S/nav3-main --jobs 2 --quiet
python -m dgcrl_ref sweep --envs navigation-v3 --methods reference naive --seeds 6 14 20 202 405 \
    --out $S/nav3-baselines --jobs 2 --quiet
python -m dgcrl_ref sweep ablation-reset sensitivity-demos curriculum --envs navigation-v3 \
    --seeds 6 14 20 --demos paper-level --out $S/nav3-studies --jobs 2 --quiet
