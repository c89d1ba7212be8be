#!/usr/bin/env bash
# The paper's navigation tables with all three versions side by side (issue #25), from the
# committed runs, byte for byte. Run from the repository root in the project's environment.
# Every dgcrl run here ran the default reading of Algorithm 1 (--curriculum released-code):
# navigation-v1 and -v2 from their campaigns, navigation-v3 from results/navigation-v3/released-loop;
# navigation-v3's reference, naive and itr runs (which never consult a curriculum) from its campaign.
# Runs made before 2026-12-21 ran --noise-scale bound (labelled so); navigation-v1's seed-6 runs of
# that scale are in results/navigation-v1/noise-bound, its campaign's runs are the default scale's
# (itr, which has no learner, is the same under both). The policy-gradient baselines (issue #26)
# come from results/baselines-navigation.
set -euo pipefail
N=results/navigation
V3=results/navigation-v3
RUNS=""
B1=results/navigation-v1/noise-bound   # its etr carries its dgcrl run's noise-scale=bound label
# results/navigation-v1/gate/gate-off: v1 without the released code's gate (--no-navigation-gate),
# reported as dgcrl [navigation-gate=off]; gate/gated-noise-initial: its gated tasks explore with
# 0.05 after a guided one too (--gated-noise initial), dgcrl [gated-noise=initial].
for d in results/navigation-v1/campaign $B1/nav1-main $B1/nav1-baselines results/navigation-v1/gate/gate-off \
         results/navigation-v1/gate/gated-noise-initial \
         results/navigation-v2/campaign \
         $V3/campaign/nav3-baselines \
         $V3/campaign/nav3-main/navigation-v3/itr $V3/released-loop/nav3-faithful $V3/released-loop/nav3-reset-none \
         $V3/released-loop/nav3-released-studies $V3/released-loop/nav3-released-studies-b \
         results/baselines-navigation/baselines-navigation \
         results/baselines-navigation/baselines-navigation-adaptive; do
    if [ -d $d ]; then RUNS="$RUNS $d"; fi   # a campaign with no finished run yet has no folder
done
python -m dgcrl_ref report $RUNS --paper --out $N/table.md   # also table_returns.png/.pdf
python -m dgcrl_ref report $RUNS --paper --forgetting last-episode > $N/table_last-episode.md
python -m dgcrl_ref report $RUNS --paper --layout replay > $N/table_replay.md
python -m dgcrl_ref report $RUNS --paper --layout sensitivity > $N/table_sensitivity.md
python -m dgcrl_ref report $RUNS --paper --layout ablation-reset > $N/table_ablation.md
python -m dgcrl_ref report $RUNS --paper --layout curriculum > $N/table_curriculum.md   # the readings of Algorithm 1
python -m dgcrl_ref.report.figure $RUNS --out $N/returns
python -m dgcrl_ref.report.curriculum $RUNS --out $N/curriculum
G=results/navigation-v1/gated-ft.md   # navigation-v1's FT by task group, with the table's FT_i
python results/navigation-v1/gated_ft.py $RUNS > $G.tmp && mv $G.tmp $G
F=$N/few-tasks.md   # how few tasks make the differences in AP between runs
python results/navigation/few_tasks.py $RUNS > $F.tmp && mv $F.tmp $F
