#!/usr/bin/env bash
# Commit the finished points of a validation sweep (those with run.done) with the files
# that yarnmd analyze needs to redo its analysis (results, histories, the end frames), not
# restarts or data files; then the sweep's own files and its analysis.
#   bash validation/commit_points.sh validation/staple "message"
set -euo pipefail
cd "$1"
for point in runs/points/*/; do
  [ -f "$point/run.done" ] || continue
  git add -f -- "$point"{run.done,result.json,config.toml} "$point"history_*.csv \
             "$point"{twist_end.lammpstrj,separate_end.lammpstrj}
  [ -f "$point/separate_end_bonds.dump" ] && git add -f -- "$point/separate_end_bonds.dump"
done
[ -d runs/analysis ] && git add -f -- runs/analysis
for f in sweep*.toml summarize.py RESULTS.md table.md summary.csv fig*.png fig*.pdf; do
  [ -e "$f" ] && git add -- "$f"
done
git commit -q -m "${2:-$1: finished points}" && echo "committed $(ls runs/points/*/run.done | wc -l) finished points of $1"
