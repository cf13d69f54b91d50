#!/usr/bin/env bash
# Commit the finished points of a validation sweep (those with run.done): results, configs
# and histories, which the summaries read; not restarts, data files or end frames (a
# point's config.toml makes them again: validation/README.md). Then the sweep's own files.
# The root is runs/ unless a third argument names another (runs_preset: its histories gzipped).
#   bash validation/commit_points.sh validation/staple "message" [runs_preset]
set -euo pipefail
cd "$1"
root=${3:-runs}
for point in "$root"/points/*/; do
  [ -f "$point/run.done" ] || continue
  if [ "$root" = runs ]; then
    git add -f -- "$point"{run.done,result.json,config.toml} "$point"history_*.csv
  else
    for h in "$point"history_*.csv; do gzip -n -k -9 -f "$h"; done
    git add -f -- "$point"{run.done,result.json,config.toml} "$point"history_*.csv.gz
  fi
done
[ -d "$root"/analysis ] && git add -f -- "$root"/analysis
for f in sweep*.toml summarize.py RESULTS.md table.md summary.csv fig*.png fig*.pdf; do
  [ -e "$f" ] && git add -- "$f"
done
git commit -q -m "${2:-$1: finished points}" && echo "committed $(ls "$root"/points/*/run.done | wc -l) finished points of $1/$root"
