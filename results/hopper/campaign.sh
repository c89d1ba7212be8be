#!/usr/bin/env bash
# The hopper reproduction (issue #27) as sweeps: the paper's protocol (50 tasks x 200 episodes,
# table A.1), the default reading of Algorithm 1, the shipped paper-level hopper set (ITR AP
# 55.29 against the paper's 62.90; results/README.md, "Initial demonstration sets"). The main
# runs first (dgcrl, itr, etr, reference, naive; 5 seeds), then the reset ablation and the
# sensitivity study (3 seeds). About 20 core-hours in all (python -m dgcrl_ref sweep ... --dry-run
# prints the estimate). Run it from the repository root in the project's environment (with the
# mujoco extra); run it again and each sweep resumes where it stopped (finished points are
# skipped). python results/harvest.py SWEEP DEST then copies the finished runs into
# results/hopper/campaign/. The runs are pinned to an AVX2 machine's bits (../avx2-bits.sh), as
# the shipped hopper set was made.
set -u
. "$(dirname "$0")/../avx2-bits.sh"
S=${SWEEPS:-runs/sweeps}
python -m dgcrl_ref sweep main-mujoco --envs hopper --demos paper-level \
    --out $S/hopper-main --jobs 2 --quiet
python -m dgcrl_ref sweep ablation-reset sensitivity-demos --envs hopper --seeds 6 14 20 \
    --demos paper-level --out $S/hopper-studies --jobs 2 --quiet
