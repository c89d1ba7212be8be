#!/usr/bin/env bash
# The paper's five policy-gradient baselines on the three navigation versions (issue #26): the
# table settings (50 tasks, 100 iterations of 16 episodes; SPEC.md section 2, "Policy-gradient
# learners"), seeds 6, 14, 20, 202 and 405, the `authors` reward (the environment every other
# row of the tables runs; v1 is the same under LLIRL's). Adaptive, about 10 times the cost of
# the others in its float32 default (python -m dgcrl_ref.pg.bench: about 48 min a run), runs in a
# sweep of its own, harvested into baselines-navigation-adaptive/. The TD3 reference
# runs that FT needs are the navigation campaigns' (--no-reference). Run it from the repository
# root in the project's environment; run it again and each sweep resumes where it stopped.
# python results/harvest.py SWEEP DEST then copies the finished runs into this folder.
# Every committed run has the bits of an AVX2 machine; ../avx2-bits.sh pins them.
set -u
. "$(dirname "$0")/../avx2-bits.sh"
S=${SWEEPS:-runs/sweeps}
ENVS="navigation-v1 navigation-v2 navigation-v3"
python -m dgcrl_ref sweep --envs $ENVS --methods pg-naive robust llirl maml --seeds 6 14 20 202 405 \
    --no-reference --out $S/baselines-navigation --jobs 2 --quiet
python -m dgcrl_ref sweep --envs $ENVS --methods adaptive --seeds 6 14 20 202 405 \
    --no-reference --out $S/baselines-navigation-adaptive --jobs 2 --quiet
