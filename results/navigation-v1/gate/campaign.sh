#!/usr/bin/env bash
# navigation-v1 without the released code's navigation gate (--no-navigation-gate: every task
# guided), the paper's protocol, the paper-level set, seeds 6, 14 and 20, with the etr of each
# run: the test of whether the gate is what separates the released loop (AP about -30) from the
# paper's v1 AP (-6.74) (results/README.md, "The gate, measured"). Run it from the repository
# root in the project's environment; run it again and it resumes where it stopped.
# python results/harvest.py SWEEP results/navigation-v1/gate/nav1-gate-off copies the finished runs.
set -u
. "$(dirname "$0")/../../avx2-bits.sh"
S=${SWEEPS:-runs/sweeps}
python -m dgcrl_ref sweep --envs navigation-v1 --methods dgcrl etr --navigation-gate off --seeds 6 14 20 \
    --demos paper-level --no-reference --out $S/nav1-gate-off --jobs 2 --quiet
# The gate kept, its gated tasks after a guided one exploring with table A.1's 0.05 as the reference
# does (--gated-noise initial), not the 0.01 the released code's agent carries out of a guided task:
# the direct test of why v1's FT is negative (results/README.md, navigation-v1). Seed 6 was made
# with the run command its summary.json records; harvest into results/navigation-v1/gate/gated-noise-initial.
python -m dgcrl_ref sweep --envs navigation-v1 --methods dgcrl --gated-noise initial --seeds 6 14 20 \
    --demos paper-level --no-reference --out $S/nav1-gated-noise --jobs 2 --quiet
