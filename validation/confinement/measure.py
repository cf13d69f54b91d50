"""Issue 23, point 2: the confinement at t_M in the layer that slides, against the fibre's own
t r / p^2 and against the paper's sqrt(N_c) estimate, from committed frames only.

For each committed fig. 2(c) point at mu_m = 0.5 (the base rate of each N, the twist held by
grips, validation/fig2c), the separation's end frame (at t_M) and the twist's end frame (under
t_0) give, bead by bead (yarnmd.confinement): the contact normal forces from the overlaps, per
unit length, the fibre's own line load t r theta^2 / L^2, and kappa = mu_m load_other / own,
the eq. 5 friction that the contacts with the other brush give, in units of 1 (the paper's
estimate: sqrt(N_c) / 2 mu_m, about mu_m for N_c = 4).

    python validation/confinement/measure.py      # writes table.md and layers.csv beside it
"""

import json
import sys
from pathlib import Path

import pandas as pd

from yarnmd.analysis import read_positions
from yarnmd.confinement import confinement, layer_summary
from yarnmd.config import load_config
from yarnmd.tension import read_bond_dump

HERE = Path(__file__).resolve().parent
POINTS = HERE.parent / "fig2c" / "runs" / "points"
#: the committed mu_m = 0.5 points of each N at its base rate (N = 100: 0.01 per L/c)
NAMES = [
    "n_fibres=10_friction=0.5_twist_turns=3.02_e8501be7",
    "n_fibres=20_friction=0.5_twist_turns=2.14_05143e09",
    "n_fibres=20_friction=0.5_twist_turns=3.02_c0a3837b",
    "n_fibres=20_friction=0.5_twist_turns=4.27_da431b88",
    "n_fibres=40_friction=0.5_twist_turns=2.14_fb28d72b",
    "n_fibres=40_friction=0.5_twist_turns=3.02_022ec517",
    "n_fibres=40_friction=0.5_twist_turns=4.27_c81a2a78",
    "n_fibres=100_friction=0.5_twist_turns=2.14_2a46bf8d",
    "n_fibres=100_friction=0.5_twist_turns=2.62_cd76d8d8",
    "n_fibres=100_friction=0.5_twist_turns=3.02_18661bdc",
]


def frame_file(folder: Path, name: str) -> Path:
    plain = folder / name
    return plain if plain.exists() else folder / (name + ".gz")


def measure_point(folder: Path) -> list[dict]:
    result = json.loads((folder / "result.json").read_text())
    cfg = load_config(folder / "config.toml")
    rows = []
    for frame, theta_key, when in (("twist_end", "theta", "after the twist (t_0)"),
                                   ("separate_end", "theta_at_t_M", "at t_M")):
        positions, fibre, brush = read_positions(frame_file(folder, frame + ".lammpstrj"))
        bonds_file = frame_file(folder, frame + "_bonds.dump")
        if bonds_file.exists():
            bonds = read_bond_dump(bonds_file)
        else:  # the twist's end frame has no bond dump: every fibre is at t_0 there
            ids = pd.Series(range(1, len(positions)))
            same = fibre[ids - 1] == fibre[ids]
            bonds = pd.DataFrame({"atom1": ids[same], "atom2": ids[same] + 1, "tension": result["t0"]})
        table = confinement(positions, fibre, brush, bonds, cfg.yarn.fibre_diameter, cfg.yarn.bead_spacing,
                            cfg.material.contact_modulus, cfg.material.poisson_ratio,
                            result[theta_key], result["L"], result["mu_m"])
        for layer in layer_summary(table, result["R"]).to_dict("records"):
            rows.append({"N": result["N"], "turns": cfg.protocol.twist_turns, "H": result["H"],
                         "ln_T_M_over_T0": result["ln_T_M_over_T0"], "frame": when, **layer})
    return rows


def main(names=NAMES) -> None:
    rows = []
    for name in names:
        folder = POINTS / name
        print(f"{name} ...", file=sys.stderr, flush=True)
        rows += measure_point(folder)
        write(rows)  # after each point, so a stop keeps what was measured


def write(rows: list[dict]) -> None:
    df = pd.DataFrame(rows)
    df.to_csv(HERE / "layers.csv", index=False, float_format="%.6g")
    with open(HERE / "table.md", "w") as out:
        out.write("| N | turns | H (mu = 1.13 mu_m) | ln(T_M/T_0) | frame | layer | beads | own t r/p^2 (N/m) | contact load (N/m) "
                  "| from the other brush (N/m) | other fibres touched | kappa = mu_m load_other / own | of the sums "
                  "| all contacts / own |\n")
        out.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            out.write(f"| {r['N']} | {r['turns']} | {r['H']:.2f} | {r['ln_T_M_over_T0']:.3f} | {r['frame']} | "
                      f"{r['layer']} | {r['beads']} | {r['own']:.4g} | {r['load']:.4g} | {r['load_other']:.4g} | "
                      f"{r['contacts']:.0f} | {r['kappa']:.3f} | {r['kappa_of_sums']:.3f} | {r['load_over_own']:.2f} |\n")


if __name__ == "__main__":
    main(sys.argv[1:] or NAMES)
