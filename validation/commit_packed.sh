#!/usr/bin/env bash
# Commit the finished runs under a validation folder compressed: for every run folder with a
# result.json (done or failed), its result.json, config.toml and run.done as they are, and
# gzipped copies (name.gz, which yarnmd analyze reads) of its histories and LAMMPS log
# (benchmarks/chunk_cost.py reads its loop times); never restarts, data files, end frames or
# trajectories: the summary reads the folder's analysed-runs cache (write it first with
# python validation/cache_runs.py NAME), which is committed, with the one end frame it reads
# (the most twisted run's, gzipped). Then the folder's own files.
#   python validation/cache_runs.py fig2c && bash validation/commit_packed.sh validation/fig2c runs/points "message"
set -euo pipefail
cd "$1"
for run in "$2"/*/; do
  [ -f "$run/result.json" ] || continue
  # a run committed before (and unchanged since) is left as it was committed
  if git ls-files --error-unmatch "$run/result.json" > /dev/null 2>&1 && git diff --quiet -- "$run/result.json"; then
    continue
  fi
  for f in "$run"history_*.csv "$run"log.lammps; do
    [ -f "$f" ] || continue
    [ -f "$f.gz" ] && [ "$f.gz" -nt "$f" ] || gzip -9 -n -c "$f" > "$f.gz"
    git add -f -- "$f.gz"
  done
  git add -f -- "$run"result.json "$run"config.toml
  [ -f "$run/run.done" ] && git add -f -- "$run/run.done"
done
if [ -f analysed_runs.jsonl.gz ]; then
  git add -- analysed_runs.jsonl.gz
  frame=$(python -c "from yarnmd import campaign; print(campaign.frame_needed('.') or '')")
  if [ -n "$frame" ]; then
    case "$frame" in
      *.gz) ;;
      *) gzip -9 -n -c "$frame" > "$frame.gz"; frame="$frame.gz" ;;
    esac
    git add -f -- "$frame"
  fi
fi
for f in sweep*.toml *.py RESULTS.md table.md table.csv series_table.md summary.json summary.csv fig*.png fig*.pdf; do
  [ -e "$f" ] && git add -- "$f"
done
[ -d analysis ] && git add -f -- analysis
git commit -q -m "${3:-$1: finished runs}" && echo "committed $(ls "$2"/*/result.json | wc -l) runs of $1"
