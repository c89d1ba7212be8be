#!/usr/bin/env bash
# Regenerates every table and figure of the navigation-v3 campaign (results/README.md) from the
# committed runs, byte for byte. Run from the repository root in the project's environment.
set -euo pipefail
C=results/navigation-v3/campaign
# Every dgcrl run here ran the per-episode reading (made before 2026-12-19): it is the plain one.
P="--plain-curriculum per-episode"
python -m dgcrl_ref report $C $P --paper --out $C/table.md   # also table_returns.png/.pdf
python -m dgcrl_ref report $C $P --paper --forgetting last-episode > $C/table_last-episode.md
python -m dgcrl_ref.report.figure $C $P --out $C/returns
python -m dgcrl_ref.report.curriculum $C $P --out $C/curriculum
# The studies ran on seeds 6, 14 and 20: their tables compare them with the main runs of those seeds.
if [ -d $C/nav3-studies ]; then
    for layout in ablation-reset sensitivity curriculum; do
        python -m dgcrl_ref report $C $P --paper --layout $layout --seeds 6 14 20 > $C/table_$layout.md
    done
fi
