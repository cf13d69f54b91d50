#!/usr/bin/env bash
# Commit the finished points of the campaign (those with run.done): the files that
# yarnmd analyze and a resumed sweep need, not restarts, data files or trajectories.
#   bash validation/collapse/commit_done.sh "message"
set -euo pipefail
cd "$(dirname "$0")"
for point in runs/points/*/; do
  [ -f "$point/run.done" ] || continue
  git add -f -- "$point"{run.done,result.json,state.json,config.toml,build.json,in.yarn,settings.lmp} \
             "$point"history_*.csv "$point"{twist_end.lammpstrj,separate_end.lammpstrj,separate_end_bonds.dump} \
             "$point"log.lammps "runs/logs/$(basename "$point").log"
done
git add -- sweep*.toml summarize.py commit_done.sh
for f in summary.json series_table.md RESULTS.md analysis; do [ -e "$f" ] && git add -- "$f"; done
git commit -q -m "${1:-Collapse campaign: finished points}" && echo "committed $(ls runs/points/*/run.done | wc -l) finished points"
