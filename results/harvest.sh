#!/usr/bin/env bash
# results/harvest.sh SWEEP DEST: copy a sweep's finished runs into results/ (sweep.json, each run's
# config.json, summary.json, results.npz, tasks.npz, and the grown repository of dgcrl runs;
# never checkpoints, buffers or logs). Runs without a summary.json (unfinished) are left out.
set -euo pipefail
src=$1; dest=$2
mkdir -p "$dest"
rsync -a --prune-empty-dirs \
  --exclude='checkpoint/***' --exclude='progress.csv' --exclude='run.log' --exclude='sweep.lock' \
  --include='*/' \
  --include='sweep.json' --include='config.json' --include='summary.json' --include='results.npz' \
  --include='tasks.npz' --include='*/dgcrl/seed_*/repository/***' \
  --exclude='*' "$src/" "$dest/"
find "$dest" -name config.json | while read -r c; do
  d=$(dirname "$c"); [ -f "$d/summary.json" ] || rm -rf "$d"
done
du -sh "$dest"
