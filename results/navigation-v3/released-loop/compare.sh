#!/usr/bin/env bash
# The released code's loop (--curriculum released-code, the default) beside the per-episode
# reading of the committed campaign, navigation-v3, paper-level set, seeds 6, 14, 20, 202 and 405
# (results/README.md, "The released code's loop on navigation-v3"). Regenerates every table and
# figure of that section from the committed runs. Run from the repository root.
set -euo pipefail
R=results/navigation-v3/released-loop
C=results/navigation-v3/campaign
# The faithful dgcrl and etr runs; the campaign's reference, naive and itr (they do not depend on
# the reading) and its per-episode dgcrl runs, which report as dgcrl [curriculum=per-episode].
RUNS="$R/nav3-faithful $C/nav3-baselines $C/nav3-main/navigation-v3/itr $C/nav3-main/navigation-v3/dgcrl"
# SEEDS="6 14 20" bash compare.sh: only those seeds (every seed by default).
S=${SEEDS:+--seeds $SEEDS}
python -m dgcrl_ref report $RUNS $S --paper --out $R/table.md   # also table_returns.png/.pdf
python -m dgcrl_ref report $RUNS $S --paper --forgetting last-episode > $R/table_last-episode.md
python -m dgcrl_ref.report.figure $RUNS $S --out $R/returns
python -m dgcrl_ref.report.curriculum $R/nav3-faithful $C/nav3-main/navigation-v3/dgcrl $S --out $R/curriculum
python $R/counts.py $R/nav3-faithful $C/nav3-main/navigation-v3/dgcrl > $R/counts.md
python $R/late_drops.py > $R/late_drops.md
