"""Issue 6: does each speed-up leave ln(T_M/T_0) where it was? Reads the sweep's points.

    python validation/speedups/summarize.py

writes results.csv and table.md beside this file: for every point its levers, ln(T_M/T_0),
the steps and wall time of each stage, and the change of ln against the reference of its
yarn (pair_style granular, constant loading rate, timestep 0.3 sqrt(m/k)).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent


def main():
    rows = []
    for result_file in sorted((HERE / "runs" / "points").glob("*/result.json")):
        r = json.loads(result_file.read_text())
        if r.get("status") != "done":
            print(f"{result_file.parent.name}: {r.get('status')}: {r.get('error')}")
            continue
        c = r["config"]
        rows.append({
            "yarn": f"N={c['yarn']['n_fibres']} L/R={c['yarn']['length_over_radius']:g} "
                    f"l={c['yarn']['bead_spacing'] * 1e3:g}mm mu_m={c['material']['friction']:g} "
                    f"turns={c['protocol']['twist_turns']:g}",
            "contact_model": c["numerics"]["contact_model"],
            "loading_schedule": c["protocol"]["loading_schedule"],
            "timestep_fraction": c["numerics"]["timestep_fraction"],
            "loading_rate": c["protocol"]["loading_rate"],
            "beads": r["geometry"]["n_beads"],
            "ln_T_M_over_T0": r["ln_T_M_over_T0"], "theta": r["theta"],
            **{f"steps_{k}": v for k, v in r["steps"].items()},
            **{f"wall_{k}_s": v for k, v in r["wall_time_s"].items()},
            "wall_s": sum(r["wall_time_s"].values()),
        })
    table = pd.DataFrame(rows)
    is_ref = ((table.contact_model == "granular") & (table.loading_schedule == "constant")
              & (table.timestep_fraction == 0.3) & (table.loading_rate == 0.02))
    refs = table[is_ref].set_index("yarn")
    table["reference_ln"] = table.yarn.map(refs["ln_T_M_over_T0"])
    table["change_of_ln"] = table.ln_T_M_over_T0 / table.reference_ln - 1
    table["reference_wall_s"] = table.yarn.map(refs["wall_s"])
    table["speed_up"] = table.reference_wall_s / table.wall_s
    table = table.sort_values(["yarn", "wall_s"], ascending=[True, False])
    table.to_csv(HERE / "results.csv", index=False, float_format="%.6g")
    cols = ["yarn", "contact_model", "loading_schedule", "loading_rate", "timestep_fraction", "ln_T_M_over_T0", "change_of_ln",
            "steps_separate", "wall_twist_s", "wall_separate_s", "wall_s", "speed_up"]
    text = table[cols].to_markdown(index=False, floatfmt=".3g") if rows else "(no finished points)"
    (HERE / "table.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
