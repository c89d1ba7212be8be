#!/usr/bin/env bash
# The navigation-v3 reproduction (issue #14) as sweeps, in the order that gives the most per
# hour: the dgcrl/itr/etr main runs, the reference and naive baselines, then the studies. Run it
# from the repository root in the project's environment; run it again and each sweep resumes
# where it stopped. python results/harvest.py SWEEP DEST then copies the finished runs into results/.
#
# The committed campaign (results/navigation-v3/campaign/) was made before --curriculum
# released-code became the released code's own loop: its dgcrl runs are the per-episode reading,
# which --curriculum per-episode gives again bit for bit. The released code's loop (the default
# now) is the last three sweeps, committed under results/navigation-v3/released-loop/.
# Every committed navigation-v3 run was made before the default noise scale became the released
# code's action units (2026-12-21), so each sweep names the scale they ran, --noise-scale bound.
set -u
. "$(dirname "$0")/../avx2-bits.sh"
S=${SWEEPS:-runs/sweeps}
python -m dgcrl_ref sweep --envs navigation-v3 --methods dgcrl itr etr --seeds 6 14 20 202 405 \
    --demos paper-level --curriculum per-episode --no-reference --out $S/nav3-main --noise-scale bound --jobs 2 --quiet
python -m dgcrl_ref sweep --envs navigation-v3 --methods reference naive --seeds 6 14 20 202 405 \
    --out $S/nav3-baselines --noise-scale bound --jobs 2 --quiet
python -m dgcrl_ref sweep ablation-reset sensitivity-demos --envs navigation-v3 --seeds 6 14 20 \
    --demos paper-level --curriculum per-episode --out $S/nav3-studies --noise-scale bound --jobs 2 --quiet
# The paper's reading (committed as nav3-studies/navigation-v3/dgcrl+curriculum=paper).
python -m dgcrl_ref sweep --envs navigation-v3 --methods dgcrl --curriculum paper --seeds 6 14 20 \
    --demos paper-level --no-reference --out $S/nav3-paper --noise-scale bound --jobs 2 --quiet
# The released code's loop, the default reading (issue #24).
python -m dgcrl_ref sweep --envs navigation-v3 --methods dgcrl etr --seeds 6 14 20 202 405 \
    --demos paper-level --no-reference --out $S/nav3-faithful --noise-scale bound --jobs 2 --quiet
# Nothing reset between tasks (issue #25), the setting the released code ran (its reset calls are
# commented out), under the released loop, beside nav3-faithful's reset of both.
python -m dgcrl_ref sweep --envs navigation-v3 --methods dgcrl --reset none --seeds 6 14 20 \
    --demos paper-level --no-reference --out $S/nav3-reset-none --noise-scale bound --jobs 2 --quiet
# The studies under the released loop (issue #25), so that the three versions' sensitivity and
# ablation tables compare one reading: nav3-studies above ran the per-episode one. Two sweeps
# (the reset ablation; the sensitivity study), so that two one-job drivers can run them side by
# side (two drivers cannot share a folder).
python -m dgcrl_ref sweep ablation-reset --envs navigation-v3 --seeds 6 14 20 \
    --demos paper-level --out $S/nav3-released-studies --noise-scale bound --jobs 2 --quiet
python -m dgcrl_ref sweep sensitivity-demos --envs navigation-v3 --seeds 6 14 20 \
    --demos paper-level --out $S/nav3-released-studies-b --noise-scale bound --jobs 2 --quiet
