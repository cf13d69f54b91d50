"""Measured traction tests (yarnmd.curves, yarnmd.experiments, ``yarnmd experiment``).

The curves come from a model with known answers (examples/experiments/make_data.py): the
tests check that T_M, T_r and mu/mu_m come back within the errors yarnmd states, that those
errors are neither too small nor too large over many noisy curves, and that each bad file
or manifest gets its one line."""

import importlib.util
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from yarnmd.curves import CurveError, read_curve, write_curve
from yarnmd.experiments import Experiments, ManifestError, find_peak, read_manifest, simulation_overrides

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "experiments"


def _make_data():
    spec = importlib.util.spec_from_file_location("make_data", EXAMPLE / "make_data.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


MAKE = _make_data()


def test_the_committed_example_is_what_its_script_writes(tmp_path):
    MAKE.main(tmp_path)
    for path in sorted(EXAMPLE.rglob("*")):
        if path.is_file() and path.suffix != ".py":
            rel = path.relative_to(EXAMPLE)
            assert (tmp_path / rel).read_bytes() == path.read_bytes(), rel


def _pulls(T_M, T_r, seeds=200, **kw):
    peak, rupture = [], []
    for seed in range(seeds):
        x, f, true_peak, true_rupture = MAKE.curve(T_M, T_r, np.random.default_rng(seed))
        p = find_peak(x * 1e-3, f, **kw)
        peak.append((p.T_M - true_peak) / p.T_M_error)
        if math.isfinite(true_rupture):
            rupture.append((p.T_r - true_rupture) / p.T_r_error)
    return np.array(peak), np.array(rupture)


@pytest.mark.parametrize("T_M", [1.5, 5.0, 30.0])
def test_the_stated_error_of_T_M_is_its_scatter_over_noisy_curves(T_M):
    """(T_M - true) / T_M_error over 200 curves: unbiased, and of unit spread (measured:
    std 1.07 to 1.11; the cap's selection adds a little)."""
    pulls, _ = _pulls(T_M, T_r=1e9)
    assert abs(pulls.mean()) < 0.2
    assert 0.85 < pulls.std() < 1.25


def test_a_yarn_broken_on_the_rise_has_T_M_equal_to_T_r_within_its_error():
    """Point C: the force reaches the rupture force before its friction peak."""
    pulls, rupture = _pulls(35.0, T_r=30.0)
    assert np.all(pulls == rupture)  # T_M is T_r
    assert abs(rupture.mean()) < 0.5 and 0.85 < rupture.std() < 1.3  # measured: 0.38 and 1.13
    x, f, _, _ = MAKE.curve(35.0, 30.0, np.random.default_rng(0))
    p = find_peak(x * 1e-3, f)
    assert p.failure_mode == "breaking" and p.capped_by_rupture and p.method == "rupture"


def test_a_rupture_after_a_sliding_peak_keeps_the_peak_and_finds_the_drop():
    x, f, true_peak, _ = MAKE.curve(10.0, 1e9, np.random.default_rng(3))
    x_M = 5.0 + 10.0 / 4
    after = np.flatnonzero(x > 1.4 * x_M)[0]  # strings break on the slow decay after the peak
    f = f.copy()
    f[after + 1:] *= 0.4
    p = find_peak(x * 1e-3, f)
    assert p.failure_mode == "breaking" and not p.capped_by_rupture and p.method == "parabola"
    assert abs(p.T_M - true_peak) < 4 * p.T_M_error
    assert p.displacement_at_rupture == pytest.approx(x[after] * 1e-3)
    noiseless = 10.0 / (1 + (x[after] / x_M - 1) ** 2)
    assert abs(p.T_r - noiseless) < 4 * p.T_r_error and p.T_r < p.T_M


@pytest.mark.parametrize("noise", [0.005, 0.02])
def test_sliding_curves_never_show_a_rupture(noise):
    for seed in range(100):
        rng = np.random.default_rng(seed)
        x = np.arange(0, 30, MAKE.SAMPLE)
        u = x / 10.0
        f = np.where(u <= 1, 8 * u ** 2 * np.exp(2 * (1 - u)), 8 / (1 + (u - 1) ** 2))
        p = find_peak(x * 1e-3, f + rng.normal(0, noise * 8, x.size))
        assert p.failure_mode == "sliding", seed


@pytest.fixture(scope="module")
def example():
    return Experiments(EXAMPLE / "tests.toml").compute()


def test_every_example_test_comes_back_within_its_error(example):
    truth = pd.read_csv(EXAMPLE / "truth.csv").drop_duplicates("file").set_index("file")
    t = example.table
    for _, r in t.iterrows():
        want = truth.loc[Path(r["file"]).name]
        assert abs(r["T_M"] - want["T_M_true"]) < 4 * r["T_M_error"], r["test"]
        assert r["capped_by_rupture"] == bool(want["capped"]), r["test"]
        if want["capped"]:
            assert abs(r["T_r"] - want["T_r_true"]) < 4 * r["T_r_error"]
    assert set(t.loc[t["capped_by_rupture"], "test"]) == {"cotton_L800_11turns", "flax_L400_6turns"}
    assert not t.loc[t["capped_by_rupture"], "in_fit"].any()


def test_the_fits_give_back_the_model_friction_ratio(example):
    """The model is eq. 2 with mu = 0.63 mu_m and 4 % scatter per test."""
    fits = {(f.series, f.law): f for f in example.fits}
    overall = example.fit
    assert overall.series == "all" and overall.n == 23
    assert overall.stderr < 0.02
    assert abs(overall.slope - 0.63) < 3 * overall.stderr
    two_b = fits[("flax 2.5 turns", "fig2b")]  # h = 0.75 mu from ln/gamma^2 against L/R
    assert abs(two_b.mu_over_mu_m - 0.63) < 3 * two_b.mu_over_mu_m_stderr
    for series in ("cotton L=800 mm", "cotton L=400 mm", "cotton L=200 mm", "flax L=400 mm"):
        a = fits[(series, "fig2a")]
        assert abs(a.mu_over_mu_m - 0.63) < 3 * a.mu_over_mu_m_stderr, series


def test_the_stated_error_of_mu_over_mu_m_is_its_scatter_over_datasets(tmp_path):
    """30 synthetic campaigns: (fit - 0.63) / stated error has the spread of a unit normal
    within what 30 draws allow (measured: 0.85 over all, 1.17 at fig. 2(b); with the
    residuals' error alone, fig. 2(b)'s spread was 3.6)."""
    pulls = {"all": [], "flax 2.5 turns": []}
    for seed in range(30):
        MAKE.main(tmp_path / str(seed), seed=seed)
        e = Experiments(tmp_path / str(seed) / "tests.toml").compute()
        for f in e.fits:
            if f.series in pulls and f.law in ("mu", "fig2b") and (f.series == "all") == (f.law == "mu"):
                pulls[f.series].append((f.mu_over_mu_m - 0.63) / f.mu_over_mu_m_stderr)
    for name, p in pulls.items():
        p = np.array(p)
        assert len(p) == 30 and abs(p.mean()) < 0.6 and 0.6 < p.std() < 1.4, (name, p.mean(), p.std())


def test_without_a_zero_twist_test_T0_is_fitted_and_says_so(tmp_path, example):
    manifest = (EXAMPLE / "tests.toml").read_text()
    text = manifest.replace('  {file = "data/cotton_L200_0turns.csv", length_mm = 200, twist_turns = 0},\n', "")
    text = text.replace('file = "data/', f'file = "{EXAMPLE}/data/')
    (tmp_path / "t.toml").write_text(text)
    t = Experiments(tmp_path / "t.toml").compute().table
    rows = t[t["series"] == "cotton L=200 mm"]
    assert rows["T0_source"].iloc[0].startswith("fitted")
    t0 = rows["T0"].iloc[0]
    assert abs(t0 - MAKE.FIBRES["cotton"]["T0"]) < 3 * rows["T0_error"].iloc[0] + 0.04 * t0
    given = example.table[example.table["series"] == "cotton L=200 mm"]
    assert given["T0_source"].iloc[0].startswith("zero-twist test (1), +- the series' scatter")


# --- file formats ------------------------------------------------------------------------

def _dot_copy(path: Path, out: Path) -> Path:
    """The semicolon, decimal-comma example rewritten with commas and decimal points."""
    raw = path.read_bytes().decode("cp1252").splitlines()
    lines = raw[:2] + [ln.replace(";", ",") for ln in raw[2:4]] + \
        [",".join(v.replace(",", ".") for v in ln.split(";")) for ln in raw[4:]]
    out.write_text("\n".join(lines) + "\n")
    return out


def test_a_decimal_comma_export_reads_as_its_decimal_point_copy(tmp_path):
    src = EXAMPLE / "data" / "cotton_L200_3turns.csv"
    a = read_curve(src, "Weg", "Standardkraft")
    b = read_curve(_dot_copy(src, tmp_path / "dot.csv"), "Weg", "Standardkraft")
    assert len(a.force) == len(b.force) > 100
    assert np.array_equal(a.force, b.force) and np.array_equal(a.displacement, b.displacement)
    assert a.units == ("mm", "N")


def test_units_from_the_file_are_converted_and_checked(tmp_path):
    c = read_curve(EXAMPLE / "data" / "flax_L400_3turns.txt", "Displacement", "Force")
    assert c.units == ("mm", "kN") and 5 < c.force.max() < 8  # read in kN, returned in N
    assert c.displacement.max() < 0.1  # mm to m
    with pytest.raises(CurveError, match=r"flax_L400_3turns.txt: column 'Force\[kN\]' is in kN by the file, but "
                                         r"the manifest says force_unit = 'N'"):
        read_curve(EXAMPLE / "data" / "flax_L400_3turns.txt", "Displacement", "Force", force_unit="N")
    with pytest.raises(CurveError, match="force_unit = 'kp' is not a force unit; allowed: N, kN"):
        read_curve(EXAMPLE / "data" / "flax_L400_3turns.txt", "Displacement", "Force", force_unit="kp")


def test_columns_by_position_need_units_from_somewhere(tmp_path):
    x = np.linspace(0, 0.01, 50)
    p = tmp_path / "bare.txt"
    p.write_text("\n".join(f"{a * 1e3:.4f} {b:.4f}" for a, b in zip(x, np.sin(x * 300))) + "\n")
    with pytest.raises(CurveError, match="bare.txt: the unit of column 'column 2' is not in the file; give "
                                         "force_unit"):
        read_curve(p, 1, 2, displacement_unit="mm")
    c = read_curve(p, 1, 2, displacement_unit="mm", force_unit="cN")
    assert c.force.max() == pytest.approx(0.01, rel=1e-3)


def test_bad_files_get_one_line_naming_the_file_and_the_line(tmp_path):
    src = (EXAMPLE / "data" / "cotton_L800_3turns.csv").read_text().splitlines()
    bad = src.copy()
    bad[40] = bad[40].split(",")[0] + ",abc," + bad[40].split(",")[2]
    (tmp_path / "nan.csv").write_text("\n".join(bad) + "\n")
    with pytest.raises(CurveError, match=r"^nan.csv: line 41: 'abc' is not a number"):
        read_curve(tmp_path / "nan.csv", "Extension", "Load")
    short = src.copy()
    short[50] = ",".join(short[50].split(",")[:2])
    (tmp_path / "short.csv").write_text("\n".join(short) + "\n")
    with pytest.raises(CurveError, match=r"^short.csv: line 51: has 2 fields, not 3"):
        read_curve(tmp_path / "short.csv", "Extension", "Load")
    with pytest.raises(CurveError, match=r"missing_column.csv: no force column 'Load'; its columns are "
                                         r"'Time', 'Extension'"):
        read_curve(EXAMPLE / "bad" / "missing_column.csv", "Extension", "Load")
    (tmp_path / "words.csv").write_text("a report\nnothing, to, read\n")
    with pytest.raises(CurveError, match="^words.csv: no line of numbers in it"):
        read_curve(tmp_path / "words.csv", 1, 2)
    (tmp_path / "ragged.csv").write_text("x;y\n" + "\n".join(f"{i};{i}" + ";1" * (i % 2) for i in range(30)) + "\n")
    with pytest.raises(CurveError, match="^ragged.csv: its last lines of numbers are not a table"):
        read_curve(tmp_path / "ragged.csv", 1, 2)


def test_a_trailer_below_the_numbers_is_ignored(tmp_path):
    text = (EXAMPLE / "data" / "cotton_L800_3turns.csv").read_text() + '"End of test"\n"Operator","x"\n'
    (tmp_path / "trailer.csv").write_text(text)
    a = read_curve(tmp_path / "trailer.csv", "Extension", "Load")
    b = read_curve(EXAMPLE / "data" / "cotton_L800_3turns.csv", "Extension", "Load")
    assert np.array_equal(a.force, b.force)


def test_a_written_curve_reads_back(tmp_path):
    x = np.linspace(0, 0.02, 300)
    f = 3 * np.exp(-((x - 0.01) / 0.004) ** 2)
    write_curve(tmp_path / "c.csv", x, f, header=['"Specimen label","x"'], time=x / 1e-3)
    c = read_curve(tmp_path / "c.csv", "Extension", "Load")
    assert np.allclose(c.displacement, x, rtol=1e-6, atol=1e-12) and np.allclose(c.force, f, rtol=1e-6, atol=1e-9)


# --- manifests ---------------------------------------------------------------------------

@pytest.mark.parametrize("edit, message", [
    (lambda s: s.replace("twist_turns = 3}", "twist = 3}", 1),
     r"tests.toml: series 'cotton L=800 mm', test 2 \(data/cotton_L800_3turns.csv\): unknown field 'twist'"),
    (lambda s: s.replace(", length_mm = 800, twist_turns = 5}", ", length_mm = 800}", 1),
     r"test 3 \(data/cotton_L800_5turns.csv\): twist_turns is missing"),
    (lambda s: s.replace("radius_mm = 3.15", "radius_mm = -3.15", 1),
     r"series 'cotton L=800 mm': radius_mm = -3.15: must be > 0"),
    (lambda s: s.replace("n_fibres = 20", 'n_fibres = "twenty"', 1),
     r"\[defaults\]: n_fibres = 'twenty': must be an integer"),
    (lambda s: s.replace("[defaults]", "[default]", 1), r"unknown top-level entry 'default'"),
])
def test_bad_manifests_get_one_line_naming_the_test_and_the_field(tmp_path, edit, message):
    (tmp_path / "tests.toml").write_text(edit((EXAMPLE / "tests.toml").read_text()))
    with pytest.raises(ManifestError, match=message):
        read_manifest(tmp_path / "tests.toml")


def test_the_cli_prints_one_json_object_per_test_and_writes_the_report(tmp_path):
    r = subprocess.run([sys.executable, "-m", "yarnmd.cli", "experiment", str(EXAMPLE / "tests.toml"), "--json",
                        "-o", str(tmp_path / "out"), "--no-figures"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    records = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(records) == 30 and all(rec["T_M"] > 0 for rec in records)
    assert "mu/mu_m = 0.62" in r.stderr
    report = (tmp_path / "out" / "report.md").read_text()
    assert "| mu | all |" in report


def test_the_cli_names_the_bad_file_in_one_line(tmp_path):
    shutil.copytree(EXAMPLE / "bad", tmp_path / "bad")
    r = subprocess.run([sys.executable, "-m", "yarnmd.cli", "experiment", "bad/tests.toml", "-o", "out"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        "yarnmd: missing_column.csv: no force column 'Load'; its columns are 'Time', 'Extension'"]
    assert not (tmp_path / "out").exists()
    # two bad files: one line each, each its own "yarnmd:"
    text = (tmp_path / "bad" / "tests.toml").read_text().replace(
        'tests = [{file = "missing_column.csv", twist_turns = 2}]',
        'tests = [{file = "missing_column.csv", twist_turns = 2}, {file = "absent.csv", twist_turns = 3}]')
    (tmp_path / "bad" / "two.toml").write_text(text)
    r = subprocess.run([sys.executable, "-m", "yarnmd.cli", "experiment", "bad/two.toml", "-o", "out"],
                       capture_output=True, text=True, cwd=tmp_path)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 2 and all(line.startswith("yarnmd: ") for line in lines)
    assert "absent.csv: no such file" in lines[1]


# --- the same test in simulation ----------------------------------------------------------

def test_a_test_becomes_a_yarnmd_config_of_the_experiments_protocol(example):
    from yarnmd.config import load_config

    test = next(t for t in example.tests if t.name == "cotton_L200_3turns")
    cfg = load_config(overrides=simulation_overrides(test))
    assert cfg.yarn.n_fibres == 20 and cfg.yarn.length_over_radius == pytest.approx(200 / 3.15, rel=1e-5)
    assert cfg.yarn.packing_fraction == pytest.approx(20 * 0.25 / 3.15 ** 2, rel=1e-3)
    assert cfg.protocol.twist_turns == 3 and cfg.material.friction == 0.35
    assert cfg.protocol.separation == "displacement" and cfg.protocol.twist_control == "clamps"
    kept_h = load_config(overrides=example.simulation_overrides("cotton_L200_3turns", match="hercules"))
    ratio = example.mu_over_mu_m("cotton L=200 mm")[0]
    # the same H = mu theta^2 R / L: 1.13 mu_m(sim) = ratio mu_m(test)
    assert 1.13 * kept_h.material.friction == pytest.approx(ratio * 0.35, rel=1e-4)
    with pytest.raises(ManifestError, match="no test 'nope'"):
        example.simulation_overrides("nope")


@pytest.mark.lammps
def test_a_simulated_traction_curve_reads_back_with_the_peak_yarnmd_analyze_finds(tmp_path):
    """Export a displacement-mode run as a tester's CSV, read it back as a measured test:
    the same T_M as yarnmd analyze, to 0.1 %."""
    from yarnmd.analysis import analyze_run
    from yarnmd.build import build
    from yarnmd.config import load_config
    from yarnmd.experiments import export_run_curve
    from yarnmd.simulation import run

    over = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=5e-4", "numerics.dump_interval=0",
            "numerics.calibrate_friction=false", "protocol.separation=displacement", "protocol.twist_control=clamps",
            "protocol.separation_slip=0.02", "protocol.twist_turns=1"]
    folder = build(load_config(overrides=over), tmp_path / "run").directory
    run(folder, quiet=True)
    curve, manifest = export_run_curve(folder)
    measured = Experiments(manifest).compute().table.iloc[0]
    simulated = analyze_run(folder, profiles=False)
    assert measured["T_M"] / measured["T0"] == pytest.approx(simulated["T_M_over_T0"], rel=1e-3)
    assert measured["peak_method"] == "running_mean"
