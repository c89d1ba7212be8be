#!/usr/bin/env bash
# The navigation-v1 reproduction (issue #25; navigation-v2 with V=2, which
# results/navigation-v2/campaign.sh sets) as sweeps, in the order that gives the most per
# hour: the reference and naive baselines first (they never consult a curriculum, so no change
# to the curriculum reading affects them), then the dgcrl/itr/etr main runs, then the studies.
# Run it from the repository root in the project's environment; run it again and each sweep
# resumes where it stopped (finished points are skipped). python results/harvest.py SWEEP DEST
# then copies the finished runs into results/navigation-v$V/campaign/.
# Every committed v1 and v2 run has the bits of an AVX2 machine; ../avx2-bits.sh pins them.
set -u
. "$(dirname "$0")/../avx2-bits.sh"
V=${V:-1}
S=${SWEEPS:-runs/sweeps}
python -m dgcrl_ref sweep --envs navigation-v$V --methods reference naive --seeds 6 14 20 202 405 \
    --out $S/nav$V-baselines --jobs 2 --quiet
python -m dgcrl_ref sweep --envs navigation-v$V --methods dgcrl itr etr --seeds 6 14 20 202 405 \
    --demos paper-level --no-reference --out $S/nav$V-main --jobs 2 --quiet
# The studies in two sweeps, so that two one-job drivers can run them side by side (two drivers
# cannot share a folder): the reset ablation and the curriculum study; the sensitivity study.
python -m dgcrl_ref sweep ablation-reset curriculum --envs navigation-v$V \
    --seeds 6 14 20 --demos paper-level --out $S/nav$V-studies --jobs 2 --quiet
python -m dgcrl_ref sweep sensitivity-demos --envs navigation-v$V \
    --seeds 6 14 20 --demos paper-level --out $S/nav$V-studies-b --jobs 2 --quiet
# Nothing reset between tasks: the setting the released code ran (its reset calls are commented out).
python -m dgcrl_ref sweep --envs navigation-v$V --methods dgcrl --reset none --seeds 6 14 20 \
    --demos paper-level --no-reference --out $S/nav$V-reset-none --jobs 2 --quiet
