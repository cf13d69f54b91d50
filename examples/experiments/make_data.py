"""Synthetic traction tests with known answers, written as tensile testers export them.

There are no public traction curves of the paper's yarns, so these are made from a model
whose answers are known, for the tests and the README's worked example (``tests.toml``):

- the yarns are the paper's (fig. 2 caption): N = 20 strings of d = 1 mm; cotton
  (mu_m = 0.35, R = 3.15 mm, L = 200, 400 and 800 mm) and flax (mu_m = 0.53, R = 4.15 mm,
  L = 400 mm at several twists; 2.5 turns at several L);
- the peak force is eq. 2 with the laboratory mu = 0.63 mu_m,
  T_M = T_0 exp(0.75 x 0.63 mu_m theta^2 R / L), times a test-to-test scatter exp(eps),
  eps ~ N(0, 0.04); T_0 is one value per fibre kind, the same at every L;
- the curve has the shape of fig. 1(d): F = T_M u^2 exp(2 (1 - u)) up to the peak at
  u = x / x_M = 1, then a slow decay F = T_M / (1 + (u - 1)^2) (the same curvature on
  both sides), with x_M = 5 mm + T_M / (4 N/mm); sampled at 10 Hz at 50 mm/min up to 3 x_M,
  with noise sigma = 0.5 % T_M + 5 mN;
- where that peak would exceed the strings' rupture force T_r (30 N cotton, 80 N flax),
  the yarn breaks on the rise at the first sample at or above T_r (the paper's point C) and the force falls to a
  third, then decays as the broken strings slide out.

Three export formats: an Instron-like CSV (quoted names, a units row), a European
semicolon file with decimal commas in cp1252, and a whitespace table in kN with the units
in the names. ``truth.csv`` holds the model's T_M, T_r and mu/mu_m per test.

    python examples/experiments/make_data.py [OUT]     # default: beside this script
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MU_OVER_MU_M = 0.63
SAMPLE = 50.0 / 60.0 / 10.0  # mm per sample: 50 mm/min at 10 Hz

FIBRES = {"cotton": dict(mu_m=0.35, radius_mm=3.15, T0=1.5, T_r=30.0),
          "flax": dict(mu_m=0.53, radius_mm=4.15, T0=2.5, T_r=80.0)}

#: (series name, fibre, format, [(length_mm, twist_turns), ...])
SERIES = [
    ("cotton L=800 mm", "cotton", "instron", [(800, t) for t in (0, 3, 5, 7, 9, 11)]),
    ("cotton L=400 mm", "cotton", "instron", [(400, t) for t in (0, 2, 4, 6, 7)]),
    ("cotton L=200 mm", "cotton", "semicolon", [(200, t) for t in (0, 1, 2, 3, 4, 5)]),
    ("flax L=400 mm", "flax", "whitespace", [(400, t) for t in (0, 2, 3, 4, 5, 6)]),
    ("flax 2.5 turns", "flax", "whitespace", [(400, 0)] + [(L, 2.5) for L in (100, 150, 200, 300, 400, 800)]),
]


def curve(T_M: float, T_r: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(displacement mm, force N, the measured peak's true value, the true T_r or NaN)."""
    x_M = 5.0 + T_M / 4.0
    x = np.arange(0.0, 3 * x_M, SAMPLE)
    u = x / x_M
    f = np.where(u <= 1, T_M * u ** 2 * np.exp(2 * (1 - u)), T_M / (1 + (u - 1) ** 2))
    peak, rupture = T_M, float("nan")
    if T_M > T_r:
        j = int(np.argmax(f >= T_r))  # the first sample at or above T_r: the strings break after it
        peak = rupture = float(f[j])
        f = np.where(x <= x[j], f, T_r / 3 * np.exp(-(x - x[j]) / 5.0))
    f = f + rng.normal(0.0, 0.005 * peak + 0.005, x.size)
    return x, f, peak, rupture


def _write(path: Path, fmt: str, x: np.ndarray, f: np.ndarray, label: str) -> None:
    t = x / (50.0 / 60.0)  # s
    if fmt == "instron":
        lines = [f'"Specimen label","{label}"', '"Test speed","50","mm/min"', '"Sample rate","10","Hz"', "",
                 '"Time","Extension","Load"', '"(s)","(mm)","(N)"']
        lines += [f"{a:.2f},{b:.4f},{c:.5f}" for a, b, c in zip(t, x, f)]
        path.write_text("\n".join(lines) + "\n")
    elif fmt == "semicolon":
        lines = [f"Prüfung;{label}", "Prüfgeschwindigkeit;50;mm/min", "Zeit;Weg;Standardkraft", "s;mm;N"]
        lines += [f"{a:.2f};{b:.4f};{c:.5f}".replace(".", ",") for a, b, c in zip(t, x, f)]
        path.write_bytes(("\r\n".join(lines) + "\r\n").encode("cp1252"))
    else:
        lines = [f"# {label}", "# 50 mm/min, 10 Hz", "Time[s]  Displacement[mm]  Force[kN]"]
        lines += [f"{a:8.2f}  {b:9.4f}  {c / 1e3:.8f}" for a, b, c in zip(t, x, f)]
        path.write_text("\n".join(lines) + "\n")


COLUMNS = {"instron": ('"Extension"', '"Load"'), "semicolon": ('"Weg"', '"Standardkraft"'),
           "whitespace": ('"Displacement"', '"Force"')}


def main(out: Path = HERE, seed: int = 20220218) -> None:
    """Write the data files, truth.csv, tests.toml and bad/ into ``out`` (seed: the paper's date)."""
    rng = np.random.default_rng(seed)
    out = Path(out)
    (out / "data").mkdir(parents=True, exist_ok=True)
    truth = ["series,file,twist_turns,length_mm,H,T_M_model,T_M_true,T_r_true,capped"]
    manifest = ['# Synthetic traction tests with known answers (examples/experiments/make_data.py):',
                '# eq. 2 with mu = 0.63 mu_m, 4 % scatter, curves of the shape of fig. 1(d).',
                '# Run: yarnmd experiment examples/experiments/tests.toml', '',
                '[defaults]', 'n_fibres = 20', 'fibre_diameter_mm = 1.0', 'speed_mm_per_min = 50', '']
    written = set()
    for name, fibre, fmt, tests in SERIES:
        p = FIBRES[fibre]
        dcol, fcol = COLUMNS[fmt]
        manifest += ['[[series]]', f'name = "{name}"', f'fibre = "{fibre}"', f'radius_mm = {p["radius_mm"]}',
                     f'friction = {p["mu_m"]}', f'displacement_column = {dcol}', f'force_column = {fcol}', 'tests = [']
        for length, turns in tests:
            file = f"{fibre}_L{length}_{turns:g}turns.{'txt' if fmt == 'whitespace' else 'csv'}"
            manifest.append(f'  {{file = "data/{file}", length_mm = {length}, twist_turns = {turns:g}}},')
            if file in written:  # one test may serve two series (flax's zero-twist test at L = 400 mm)
                continue
            written.add(file)
            theta = 2 * math.pi * turns
            H = MU_OVER_MU_M * p["mu_m"] * theta ** 2 * p["radius_mm"] / length
            T_model = p["T0"] * math.exp(0.75 * H)
            T_M = T_model * math.exp(rng.normal(0.0, 0.04))
            x, f, peak, rupture = curve(T_M, p["T_r"], rng)
            _write(out / "data" / file, fmt, x, f, f"{name}, {turns:g} turns")
            truth.append(f"{name},{file},{turns:g},{length},{H:.6g},{T_model:.6g},{peak:.6g},{rupture:.6g},"
                         f"{int(T_M > p['T_r'])}")
        manifest += [']', '']
    (out / "truth.csv").write_text("\n".join(truth) + "\n")
    (out / "tests.toml").write_text("\n".join(manifest))
    # a file with its force column missing, and the manifest that asks for it
    (out / "bad").mkdir(exist_ok=True)
    x, f, _, _ = curve(5.0, 40.0, rng)
    lines = ['"Time","Extension"', '"(s)","(mm)"'] + [f"{a / (50 / 60):.2f},{a:.4f}" for a in x]
    (out / "bad" / "missing_column.csv").write_text("\n".join(lines) + "\n")
    (out / "bad" / "tests.toml").write_text(
        '# A manifest whose file has no force column: yarnmd experiment says so in one line.\n'
        '[[series]]\nname = "bad"\nn_fibres = 20\nradius_mm = 3.15\nlength_mm = 200\nfriction = 0.35\n'
        'displacement_column = "Extension"\nforce_column = "Load"\n'
        'tests = [{file = "missing_column.csv", twist_turns = 2}]\n')


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
