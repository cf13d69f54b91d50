"""Convergence and twist checks of yarnmd run on the default yarn (issue 3).

Each case is the default config with a few fields changed, run in its own folder under
runs/ (not committed). A case whose result.json says done is not run again, and a killed
case resumes from its last completed stage, so this script can be stopped and restarted.

    python validation/run_checks/run_checks.py [--jobs 2]

writes results.csv and prints the comparisons: halving the loading rate, halving the
timestep, and three twists.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
COMMON = ["numerics.dump_interval=0"]
CASES = {
    "rate_0.02": [],
    "rate_0.01": ["protocol.loading_rate=0.01"],
    "rate_0.005": ["protocol.loading_rate=0.005"],
    "timestep_half": ["numerics.timestep_fraction=0.15"],
    "twist_0": ["protocol.twist_turns=0"],
    "twist_1": ["protocol.twist_turns=1"],
    "twist_3": ["protocol.twist_turns=3"],
    "friction_0_twist_2": ["material.friction=0"],
}


def run_case(name: str) -> dict:
    import yarnmd
    from yarnmd.simulation import run

    folder = HERE / "runs" / name
    result_file = folder / "result.json"
    if result_file.exists() and json.loads(result_file.read_text()).get("status") == "done":
        return json.loads(result_file.read_text())
    if not folder.exists():
        yarnmd.build(yarnmd.load_config(overrides=COMMON + CASES[name]), folder)
    return run(folder, quiet=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    start = time.time()
    with ProcessPoolExecutor(args.jobs) as pool:
        results = dict(zip(CASES, pool.map(run_case, CASES)))
    import pandas as pd

    rows = []
    for name, r in results.items():
        rows.append({"case": name, "changed": " ".join(CASES[name]) or "(default)",
                     "theta_nominal": r["theta_nominal"], "theta": r["theta"], "theta_spread": r["theta_spread"],
                     "R_mm": r["R"] * 1e3, "gamma": r["gamma"], "mu_m": r["mu_m"], "H": r["H"],
                     "T_M_over_T0": r["T_M_over_T0"], "ln_T_M_over_T0": r["ln_T_M_over_T0"],
                     "eq2_ln": math.log(r["eq2_T_M_over_T0"]), "eq6b_ln": math.log(r["eq6b_T_M_over_T0"]),
                     "steps": sum(r["steps"].values()), "wall_s": sum(r["wall_time_s"].values())})
    table = pd.DataFrame(rows)
    table.to_csv(HERE / "results.csv", index=False, float_format="%.5g")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    ln = table.set_index("case")["ln_T_M_over_T0"]
    print(f"rate 0.02 -> 0.01: ln moves {(ln['rate_0.01'] / ln['rate_0.02'] - 1):+.1%}; "
          f"0.01 -> 0.005: {(ln['rate_0.005'] / ln['rate_0.01'] - 1):+.1%}")
    print(f"timestep halved: ln moves {(ln['timestep_half'] / ln['rate_0.02'] - 1):+.1%}")
    print(f"wall time of this invocation: {time.time() - start:.0f} s")


if __name__ == "__main__":
    main()
