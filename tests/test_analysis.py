"""yarnmd analyze: the fit on synthetic data, eq. 5 on synthetic tensions, the command on real runs."""

import json
import math
import shutil
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from yarnmd import model
from yarnmd.analysis import JSON_KEYS, PAPER_ALPHA, Analysis, fit_twist_law
from yarnmd.report import write_analysis
from yarnmd.tension import local_exponents, tension_profiles


def synthetic_table(alpha, noise=0.0, seed=0, n=8):
    rng = np.random.default_rng(seed)
    theta = np.linspace(0, 20, n)
    R, L, mu = 2e-3, 0.12, 0.5
    x = mu * theta ** 2 * R / L
    ln = alpha * x + rng.normal(scale=noise, size=n)
    H = model.hercules_number(1.13 * mu, theta, R, L)
    return pd.DataFrame({"mu_m": mu, "theta": theta, "R": R, "L": L, "ln_T_M_over_T0": ln,
                         "eq2_ln": np.log(model.amplification_eq2(H)),
                         "eq6b_ln": np.log(model.amplification_continuous(H))})


def test_fit_recovers_a_known_alpha_with_an_honest_uncertainty():
    estimates = []
    for seed in range(20):
        fit = fit_twist_law(synthetic_table(0.6, noise=0.05, seed=seed))
        estimates.append((fit.alpha, fit.stderr))
    alphas = np.array([a for a, _ in estimates])
    assert alphas.mean() == pytest.approx(0.6, abs=0.01)
    # the quoted standard error matches the scatter of the estimates
    assert np.mean([s for _, s in estimates]) == pytest.approx(alphas.std(), rel=0.5)


def test_verdict_agrees_only_when_the_numbers_do():
    exact = fit_twist_law(synthetic_table(PAPER_ALPHA))
    assert exact.agrees and exact.verdict.startswith("agrees with eq. 2")
    assert exact.rms_eq2 < 0.01  # data on eq. 2 have no residual against it
    low = fit_twist_law(synthetic_table(0.5, noise=0.02))
    assert not low.agrees and low.verdict.startswith("disagrees")
    assert low.ratio_to_paper == pytest.approx(0.5 / PAPER_ALPHA, abs=0.02)
    noisy = fit_twist_law(synthetic_table(PAPER_ALPHA * 1.3, noise=0.5))
    assert not noisy.agrees  # 30 % off: never "agrees", however wide the error bar
    one = fit_twist_law(synthetic_table(PAPER_ALPHA, n=2))
    assert one.n_twisted == 1 and one.verdict.startswith("cannot tell")
    untwisted = fit_twist_law(synthetic_table(PAPER_ALPHA, n=8).assign(theta=1e-9))
    assert untwisted.n_twisted == 0 and math.isnan(untwisted.alpha) and not untwisted.agrees


def test_eq5_exponent_of_synthetic_helices_gives_back_mu():
    # helices at radius r, pitch p: tension t0 exp(mu r z / p^2) along z
    mu, L, theta, t0 = 0.6, 0.1, 12.0, 0.8
    p = L / theta
    radii = np.array([0.8e-3, 1.5e-3, 2.2e-3])
    z = np.linspace(0, L, 201)
    pos, fibre, atoms = [], [], []
    for k, r in enumerate(radii):
        phi = z / p + k
        pos.append(np.column_stack([r * np.cos(phi), r * np.sin(phi), z]))
        fibre.append(np.full(len(z), k))
    pos, fibre = np.concatenate(pos), np.concatenate(fibre)
    bonds = []
    for k, r in enumerate(radii):
        first = k * len(z)
        for j in range(len(z) - 1):
            zm = 0.5 * (z[j] + z[j + 1])
            bonds.append((first + j + 1, first + j + 2, t0 * math.exp(mu * r * zm / p ** 2)))
    bonds = pd.DataFrame(bonds, columns=["atom1", "atom2", "tension"])
    exps = local_exponents(tension_profiles(pos, fibre, bonds), np.full(3, theta), L)
    assert exps["mu_eq5"].to_numpy() == pytest.approx(mu, rel=0.01)
    # bond midpoints lie on chords, a hair inside the helix: r cos(dphi / 2)
    assert exps["r"].to_numpy() == pytest.approx(radii, rel=3e-3)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A twisted and an untwisted tiny run, a failed one, an unfinished one, one with a file lost."""
    from yarnmd.build import build
    from yarnmd.config import load_config
    from yarnmd.simulation import run

    tmp = tmp_path_factory.mktemp("analyze")
    tiny = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
            "numerics.calibrate_friction=false", "numerics.compress_dumps=false"]  # plain text, cut by the tests
    for name, extra in (("twisted", ["protocol.twist_turns=1"]), ("straight", ["protocol.twist_turns=0"])):
        run(build(load_config(overrides=tiny + extra), tmp / "runs" / name).directory, quiet=True)
    failed = build(load_config(overrides=tiny + ["numerics.timestep=3e-7"]), tmp / "runs" / "failed")
    with pytest.raises(Exception):
        run(failed.directory, quiet=True)
    build(load_config(overrides=tiny), tmp / "runs" / "unfinished")
    shutil.copytree(tmp / "runs" / "twisted", tmp / "runs" / "lost")
    (tmp / "runs" / "lost" / "twist_end.lammpstrj").unlink()
    return tmp


@pytest.mark.lammps
def test_analyze_recomputes_the_twist_from_the_dumps(runs):
    a = Analysis([runs / "runs" / "twisted"]).compute()
    (row,) = a.json_records()
    result = json.loads((runs / "runs" / "twisted" / "result.json").read_text())
    assert row["theta"] == pytest.approx(result["theta"], rel=1e-4)
    assert row["R"] == pytest.approx(result["R"], rel=1e-4)
    assert row["T_M_over_T0"] == pytest.approx(result["T_M_over_T0"], rel=1e-9)
    # the probe's settings as it ran with them: unset threshold = sliding_factor, unset cap = none
    assert row["probe_sliding_factor"] == 10.0 and math.isnan(row["probe_max_strain"])
    # eq. 5 measured on the fibres: the exponent is of the order of mu_m r / p^2. Measured 0.727
    # (seed 1, this run) and 0.458 (seed 2); rolling beads give 0.093 and 0.010, no friction 0.029, 0.021
    assert 0.4 < row["mu_eq5"] < 0.85


@pytest.mark.lammps
def test_a_run_whose_frames_and_histories_are_gzipped_analyses_the_same(runs, tmp_path):
    # validation/ commits the end frames, bond dump and histories gzipped, and nothing else of them
    import gzip

    packed = tmp_path / "packed"
    shutil.copytree(runs / "runs" / "twisted", packed)
    for name in ("twist_end.lammpstrj", "separate_end.lammpstrj", "separate_end_bonds.dump", "history_separate.csv"):
        (packed / (name + ".gz")).write_bytes(gzip.compress((packed / name).read_bytes()))
        (packed / name).unlink()
    (plain,) = Analysis([runs / "runs" / "twisted"]).compute().json_records()
    (row,) = Analysis([packed]).compute().json_records()
    for key in ("theta", "R", "T_M_over_T0", "mu_eq5"):
        assert row[key] == plain[key], key


@pytest.mark.lammps
def test_analyze_command_writes_table_fit_figures_report_and_lists_what_it_skipped(runs):
    out = runs / "out"
    proc = subprocess.run([sys.executable, "-m", "yarnmd.cli", "analyze", str(runs / "runs" / "*"), "-o", str(out),
                           "--json"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    records = [json.loads(line) for line in proc.stdout.splitlines()]
    assert sorted(r["run"].split("/")[-1] for r in records) == ["straight", "twisted"]
    for r in records:
        assert set(JSON_KEYS) <= set(r)
    assert "skipped" in proc.stderr
    for name, why in (("failed", "failed: stage stretch: "), ("unfinished", "not finished"),
                      ("lost", "twist_end.lammpstrj is missing")):
        assert f"{name}: {why}" in proc.stderr
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 2
    # the runs named by their paths from the analysis folder (the command was given absolute ones),
    # so a committed analysis reads the same on every clone
    assert sorted(table["run"]) == ["../runs/straight", "../runs/twisted"]
    skipped = json.loads((out / "fit.json").read_text())["skipped"]
    assert sorted(s["run"] for s in skipped) == ["../runs/failed", "../runs/lost", "../runs/unfinished"]
    assert "- skipped ../runs/lost: " in (out / "report.md").read_text()
    for fig in ("fig1d_histories", "fig1e_peak_vs_twist", "fig2a_ln_vs_gamma2", "fig2c_collapse", "fig2g_yarn",
                "eq5_tension_exponents"):
        assert (out / f"{fig}.png").stat().st_size > 1000 and (out / f"{fig}.pdf").exists()
    report = (out / "report.md").read_text()
    assert "verdict: cannot tell" in report  # one twisted run is not a twist law
    assert "![fig2c_collapse](fig2c_collapse.png)" in report


@pytest.mark.lammps
def test_the_same_runs_give_the_same_figure_bytes(runs, tmp_path):
    # a committed figure changes only when what it shows does
    first, second = Analysis([runs / "runs" / "twisted"]).compute(), Analysis([runs / "runs" / "twisted"]).compute()
    write_analysis(first, tmp_path / "a")
    time.sleep(1.1)  # a creation date in the PDF would differ
    write_analysis(second, tmp_path / "b")
    for name in ("fig2c_collapse.pdf", "fig2c_collapse.png", "fig2g_yarn.pdf"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


@pytest.mark.lammps
@pytest.mark.parametrize("name, cut, why", [
    ("twist_end.lammpstrj", lambda lines: lines[:200], "twist_end.lammpstrj is truncated: frame 1 has 191 of its 360 "
                                                       "lines of atoms"),
    ("separate_end.lammpstrj", lambda lines: lines[:-1] + [lines[-1][:9]], "separate_end.lammpstrj is truncated: "
                                                                         "its last line is cut short"),
    ("separate_end_bonds.dump", lambda lines: lines[:5], "separate_end_bonds.dump is truncated: it ends inside the "
                                                         "header of frame 1"),
    ("twist_end.lammpstrj", lambda lines: [], "twist_end.lammpstrj is empty"),
], ids=["lines_missing", "last_line_cut", "header_cut", "empty"])
def test_a_truncated_dump_is_skipped_naming_the_file_and_what_is_wrong(runs, tmp_path, name, cut, why):
    folder = tmp_path / "cut"
    shutil.copytree(runs / "runs" / "twisted", folder)
    lines = (folder / name).read_text().splitlines(keepends=True)
    (folder / name).write_text("".join(cut(lines)))
    a = Analysis([folder]).compute()
    assert a.rows == [] and a.skipped == [(str(folder), why)]


@pytest.mark.lammps
def test_analyze_json_prints_strict_json_lines_and_nothing_else_on_stdout(runs, tmp_path):
    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    proc = subprocess.run([sys.executable, "-m", "yarnmd.cli", "analyze", str(runs / "runs" / "*"), "--json",
                           "--no-figures", "-o", str(tmp_path / "out")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    records = [json.loads(line, parse_constant=refuse) for line in proc.stdout.splitlines()]  # strict JSON only
    assert len(records) == 2 and all(isinstance(r, dict) for r in records)
    for r in records:
        assert r["eq7b_ln"] is None and r["mu_eff_chain"] is None  # no staple model, no calibration: null
        assert math.isfinite(r["T_M_over_T0"])
    assert "verdict: " in proc.stderr and "residuals of ln" in proc.stderr and "skipped " in proc.stderr


def test_a_run_of_yarnmd_0_1_0_is_labelled_with_the_physics_it_ran():
    from yarnmd.analysis import _numerics_used

    old = {"yarn": {"n_fibres": 10}, "numerics": {"timestep": 0.0}}  # no contact_model, no schedule
    later = {"prestrain": 1e-3, "twist_ramp_time": 0.0, "separation_damping": 0.0, "separation_criterion": "sliding"}
    assert _numerics_used(old) == {"contact_model": "granular", "loading_schedule": "constant", "twist_hold": "shear",
                                   **later}
    new = {"numerics": {"contact_model": "hertz/history"},
           "protocol": {"loading_schedule": "probe", "twist_hold": "grips", "twist_ramp_time": 10.0}}
    assert _numerics_used(new) == {"contact_model": "hertz/history", "loading_schedule": "probe", "twist_hold": "grips",
                                   **later, "twist_ramp_time": 10.0}
