#!/usr/bin/env bash
# Commit the finished points of the campaign (those with run.done): the files a resumed
# sweep needs and the analysed-runs cache that summarize.py reads (write it first:
# python validation/cache_runs.py collapse), not restarts, data files, end frames or
# trajectories (a point's config.toml makes them again: validation/README.md).
#   bash validation/collapse/commit_done.sh "message"
set -euo pipefail
cd "$(dirname "$0")"
for point in runs/points/*/; do
  [ -f "$point/run.done" ] || continue
  git add -f -- "$point"{run.done,result.json,state.json,config.toml,build.json,in.yarn,settings.lmp} \
             "$point"history_*.csv "$point"log.lammps "runs/logs/$(basename "$point").log"
done
git add -- sweep*.toml summarize.py commit_done.sh
for f in summary.json series_table.md RESULTS.md analysis analysed_runs.jsonl.gz; do [ -e "$f" ] && git add -- "$f"; done
git commit -q -m "${1:-Collapse campaign: finished points}" && echo "committed $(ls runs/points/*/run.done | wc -l) finished points"
