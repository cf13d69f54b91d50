#!/usr/bin/env bash
# Commit the finished points of a validation sweep (those with run.done): results, configs
# and histories, which the summaries read; not restarts, data files or end frames (a
# point's config.toml makes them again: validation/README.md). Then the sweep's own files.
#   bash validation/commit_points.sh validation/staple "message"
set -euo pipefail
cd "$1"
for point in runs/points/*/; do
  [ -f "$point/run.done" ] || continue
  git add -f -- "$point"{run.done,result.json,config.toml} "$point"history_*.csv
done
[ -d runs/analysis ] && git add -f -- runs/analysis
for f in sweep*.toml summarize.py RESULTS.md table.md summary.csv fig*.png fig*.pdf; do
  [ -e "$f" ] && git add -- "$f"
done
git commit -q -m "${2:-$1: finished points}" && echo "committed $(ls runs/points/*/run.done | wc -l) finished points of $1"
