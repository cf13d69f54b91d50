"""Write or check the analysed-runs cache of validation campaigns (yarnmd.campaign).

    python validation/cache_runs.py fig2c collapse          # analyse every run, write the caches
    python validation/cache_runs.py --check fig2c collapse  # the caches against their runs

A campaign's summarize.py reads its cache, ``<campaign>/analysed_runs.jsonl.gz`` (one row
of ``yarnmd analyze`` per run folder, with its eq. 5 exponents and a fingerprint of its
config.toml and result.json), and not the run folders' end frames: those need
not be committed. Write the cache again after a run is added or rerun (the summaries refuse
a cache whose fingerprints do not match the runs). ``--check`` compares the fingerprints
and analyses again every run whose frames are here, listing any value that differs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from yarnmd import campaign

HERE = Path(__file__).resolve().parent
#: The campaigns whose summaries read a cache, and their run folders.
CAMPAIGNS = {"fig2c": campaign.POINTS, "collapse": campaign.POINTS}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaigns", nargs="*", default=list(CAMPAIGNS), help=f"of {', '.join(CAMPAIGNS)} (default: all)")
    ap.add_argument("--check", action="store_true", help="check the caches instead of writing them")
    a = ap.parse_args(argv)
    unknown = [c for c in a.campaigns if c not in CAMPAIGNS]
    if unknown:
        print(f"error: campaigns {unknown} unknown; allowed: {', '.join(CAMPAIGNS)}", file=sys.stderr)
        return 2
    bad = 0
    for name in a.campaigns:
        if not a.check:
            path = campaign.write_cache(HERE / name, CAMPAIGNS[name])
            print(f"{name}: wrote {path.relative_to(HERE)} ({path.stat().st_size} bytes)")
            continue
        problems = campaign.check_cache(HERE / name) + campaign.reanalyse(HERE / name)
        differ = [p for p in problems if "not checked" not in p]
        bad += len(differ)
        print(f"{name}: {len(differ)} runs differ from the cache; "
              f"{len(problems) - len(differ)} have no frames here (fingerprints only)")
        for p in differ:
            print(f"  {p}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
