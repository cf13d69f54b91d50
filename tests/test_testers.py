"""Tester exports as Zwick, MTS, Instron and Shimadzu software write them (issue 26), and bad
samples in them (issue 24, point 2): yarnmd.testers, yarnmd.curves, ``yarnmd experiment``.

The files are synthetic imitations (tests/fixtures/testers/README.md), written from curves
of known shape, so every number read is checked against the curve that was written."""

import importlib.util
import json
import math
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from yarnmd.curves import CurveError, read_curve
from yarnmd.experiments import Experiments
from yarnmd.peaks import find_peak, isolated_spikes

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "testers"
EXAMPLE = ROOT / "examples" / "experiments"

spec = importlib.util.spec_from_file_location("make_fixtures", FIXTURES / "make_fixtures.py")
MAKE = importlib.util.module_from_spec(spec)
spec.loader.exec_module(MAKE)

#: file: (displacement name, force name, extra read_curve arguments, curve(...) arguments,
#: the encoding and the software the file should be read with, sign of the force in the file)
FORMATS = {
    "zwick_testxpert3.txt": ("Traversenweg absolut", "Standardkraft", {"displacement_unit": "mm", "force_unit": "N"},
                             {"T": 4.2, "seed": 1}, "cp1252", "testXpert III V1.61", 1),
    "mts_testsuite_en.csv": ("Crosshead", "Load", {}, {"T": 3.1, "seed": 2}, "utf-8 with BOM",
                             "MTS TestSuite TW 4.1", 1),
    "mts_testsuite_en_tab.txt": ("Axial Displacement", "Axial Force", {}, {"T": 3.1, "seed": 2}, "utf-8 with BOM",
                                 "MTS TestSuite TW 4.1", 1),
    "mts_testsuite_fr.csv": ("Déplacement", "Force", {}, {"T": 2.7, "seed": 3}, "utf-8 with BOM",
                             "MTS TestSuite TW 4.1", 1),
    "bluehill_pl_cp1250.csv": ("Przemieszczenie", "Obciążenie", {"specimen": 2}, {"T": 5.9, "seed": 5}, "cp1250",
                               "Bluehill 3 wersja 3.61", 1),
    "shimadzu_trapezium_sjis.csv": ("ストローク", "試験力", {"specimen": "試料2"}, {"T": 0.55, "n": 260, "seed": 7},
                                    "cp932 (Shift-JIS)", "TRAPEZIUM X Ver.1.5.6", 1),
    "mts793_blocks.dat": ("Axial Displacement", "Axial Force", {}, {"T": 8.4, "seed": 8}, "utf-8", "MTS793", 1),
    "instron_negative.csv": ("Extension", "Load", {}, {"T": 0.108, "seed": 10}, "utf-8", "Bluehill Universal 4.25",
                             -1),
}


def test_the_committed_fixtures_are_what_their_script_writes(tmp_path):
    MAKE.main(tmp_path)
    for name in FORMATS:
        assert (tmp_path / name).read_bytes() == (FIXTURES / name).read_bytes(), name


@pytest.mark.parametrize("name", list(FORMATS))
def test_every_format_reads_the_curve_written_with_named_columns_and_with_none(name):
    dname, fname, extra, made, encoding, software, sign = FORMATS[name]
    _, x, f = MAKE.curve(**made)
    named = read_curve(FIXTURES / name, dname, fname, **extra)
    found = read_curve(FIXTURES / name, **extra)
    assert named.columns == found.columns == (dname, fname)
    assert np.array_equal(named.force, found.force) and np.array_equal(named.displacement, found.displacement)
    # the numbers written, to the digits the file keeps, in m and N, with tension positive
    assert np.allclose(found.displacement, x * 1e-3, rtol=0, atol=1e-9)
    assert np.allclose(found.force, f, rtol=0, atol=5.01e-5)  # the coarsest file keeps 4 decimals
    assert found.encoding.startswith(encoding) and found.software == software
    note = found.notes[0]
    assert note.startswith(f"{name}: ") and f"{dname!r} (mm) and {fname!r} (N), found by their names" in note
    assert (sign < 0) == any("negative throughout" in n and "sign flipped" in n for n in found.notes)
    # a smooth curve: T_M within 1 % of the largest sample (measured: 0.07 to 0.20 % under it)
    p = find_peak(found.displacement, found.force)
    assert p.failure_mode == "sliding" and 0.99 * found.force.max() < p.T_M <= found.force.max()


def test_the_manifest_of_every_format_needs_no_column_names(capsys):
    e = Experiments(FIXTURES / "tests.toml").compute()
    t = e.table.set_index("test")
    assert len(t) == 10 and (t["T_M"] > 0).all()
    for test, curve in e.curves.items():
        assert 0.99 * curve.force.max() < t.loc[test[1], "T_M"] <= curve.force.max(), test
    assert t.loc["instron_negative", "T_M"] == pytest.approx(0.108, rel=3e-3)
    assert t.loc["bluehill_2", "T_M"] == pytest.approx(5.9, rel=3e-3)
    assert t.loc["shimadzu_1", "T_M"] == pytest.approx(0.62, rel=3e-3)
    assert t.loc["shimadzu_2", "T_M"] == pytest.approx(0.55, rel=3e-3)
    assert any("specimen 2 of 2 ('Próbka 2')" in n for n in e.notes)


@pytest.mark.parametrize("name, message", [
    ("bluehill_pl_cp1250.csv", r"^bluehill_pl_cp1250.csv: holds 2 specimens with these columns \(1: 'Próbka 1', "
                               r"2: 'Próbka 2'\); choose one with specimen = 1 to 2 \(or its name\) in the manifest$"),
    ("shimadzu_trapezium_sjis.csv", r"^shimadzu_trapezium_sjis.csv: holds 2 specimens with these columns \(1: '試料1', "
                                    r"2: '試料2'\); choose one with specimen"),
])
def test_a_file_of_several_specimens_needs_the_specimen_key(name, message):
    with pytest.raises(CurveError, match=message):
        read_curve(FIXTURES / name)
    with pytest.raises(CurveError, match=rf"^{name}: specimen = 3: the file holds 2 specimens"):
        read_curve(FIXTURES / name, specimen=3)
    with pytest.raises(CurveError, match=rf"^{name}: specimen = 'nope': no specimens of that name; its specimens "):
        read_curve(FIXTURES / name, specimen="nope")


def test_the_block_of_an_mts_793_file_is_the_one_with_both_columns():
    c = read_curve(FIXTURES / "mts793_blocks.dat")
    assert len(c.force) == 300 and "block 1 of 2" in c.notes[0]
    # the 10-column block is a block of its own, not an error at its first line
    other = read_curve(FIXTURES / "mts793_blocks.dat", 2, 3, "mm", "N", specimen=2)
    assert len(other.force) == 30


def _table(path, names, units, rows):
    lines = [";".join(names)] + ([";".join(units)] if units else []) + [";".join(r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def _rows(n=60, force=None):
    x = np.linspace(0, 10, n)
    f = np.sin(x / 4) if force is None else force
    return [[f"{a:.3f}".replace(".", ","), f"{b:.5f}".replace(".", ","), f"{b:.5f}".replace(".", ",")]
            for a, b in zip(x, f)]


def test_ambiguous_or_unnamed_columns_are_refused_in_one_line(tmp_path):
    two = _table(tmp_path / "two.csv", ["Weg", "Load", "Force"], ["mm", "N", "N"], _rows())
    with pytest.raises(CurveError, match=r"^two.csv: 2 columns could be the force: 'Load', 'Force'; give force_column "
                                         r"in the manifest$"):
        read_curve(two)
    assert read_curve(two, force="Force").columns == ("Weg", "Force")
    none = _table(tmp_path / "none.csv", ["Zeit", "Spannung", "Dehnung"], ["s", "MPa", "%"], _rows())
    with pytest.raises(CurveError, match=r"^none.csv: no column is named like a displacement \(extension, "
                                         r"displacement, crosshead, stroke, traversenweg, ...\); its columns are "
                                         r"'Zeit', 'Spannung', 'Dehnung'; give displacement_column in the manifest$"):
        read_curve(none)
    bare = tmp_path / "bare.txt"
    bare.write_text("\n".join(f"{i * 0.1:.2f} {math.sin(i / 9):.4f}" for i in range(40)) + "\n")
    with pytest.raises(CurveError, match=r"^bare.txt: no row of column names above the numbers; give "
                                         r"displacement_column in the manifest by its position \(1 to 2\)$"):
        read_curve(bare)


def _xlsx(path):
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("xl/workbook.xml", "<workbook/>")


@pytest.mark.parametrize("name, write, layout", [
    ("test.xlsx", _xlsx, "an xlsx workbook or zip archive, not a text export"),
    ("test.xls", lambda p: p.write_bytes(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + bytes(600)),
     r"an Excel 97-2003 \(.xls\) workbook"),
    ("test.raw", lambda p: p.write_bytes(bytes(range(256)) * 8), "a binary file"),
    ("test.xml", lambda p: p.write_text('<?xml version="1.0"?>\n<test><point x="0" f="1"/></test>\n'),
     "an XML or HTML document"),
    ("test.json", lambda p: p.write_text(json.dumps({"Load": [0.1] * 50, "Extension": [0.2] * 50})),
     "a JSON document"),
    ("test.csv", lambda p: p.write_text("Extension;" + ";".join(f"{i},0" for i in range(50)) + "\nLoad;"
                                        + ";".join(f"{i},5" for i in range(50)) + "\n"),
     r"a transposed table \(one quantity per row, 51 fields across\)"),
    ("index.csv", lambda p: p.write_text(";".join(map(str, range(40))) + "\nExtension;" + ";".join(["0,1"] * 39)
                                         + "\nLoad;" + ";".join(["2,5"] * 39) + "\n"),
     r"a transposed table \(one quantity per row, 40 fields across\)"),  # under a row of sample numbers
])
def test_each_unsupported_layout_is_refused_in_one_line_naming_it(tmp_path, name, write, layout):
    write(tmp_path / name)
    with pytest.raises(CurveError, match=rf"^{name}: {layout}") as info:
        read_curve(tmp_path / name, 1, 2, "mm", "N")
    assert "\n" not in str(info.value)


# --- bad samples (issue 24, point 2) -------------------------------------------------------

SRC = EXAMPLE / "data" / "cotton_L800_3turns.csv"


def _with_row(tmp_path, row: int, force: str, src: Path = SRC) -> Path:
    """``src`` with the force of one row replaced (written in the file's decimal mark)."""
    lines = src.read_bytes().decode("cp1252").splitlines()
    sep = ";" if ";" in lines[row] else ","
    cells = lines[row].split(sep)
    cells[2] = force.replace(".", ",") if sep == ";" else force
    lines[row] = sep.join(cells)
    path = tmp_path / "edited.csv"
    path.write_bytes(("\n".join(lines) + "\n").encode("cp1252"))
    return path


@pytest.mark.parametrize("value, said", [("nan", "nan N"), ("inf", "inf N"), ("-inf", "-inf N"), ("", "an empty cell"),
                                         ("1e309", "inf N")])
def test_a_non_finite_sample_is_refused_naming_the_file_line_and_value(tmp_path, value, said):
    path = _with_row(tmp_path, 120, value)
    with pytest.raises(CurveError, match=rf"^edited.csv: line 121: the force is {said}: every sample must be a "
                                         r"finite number \(1 such sample in the file\)$"):
        read_curve(path, "Extension", "Load")


def _manifest(tmp_path, csv: Path, extra: str = "") -> Path:
    (tmp_path / "m.toml").write_text(f'[[series]]\nname = "s"\nn_fibres = 20\nradius_mm = 3.15\nlength_mm = 800\n'
                                     f'{extra}tests = [{{file = "{csv}", twist_turns = 3}}]\n')
    return tmp_path / "m.toml"


@pytest.mark.parametrize("value", ["1e300", "46.9", "-50"])
def test_an_isolated_spike_is_refused_naming_its_line(tmp_path, value):
    """One row at 1e300 gave a "breaking" peak, one at 46.9 N moved T_M from 7.47 N to 46.9."""
    src = EXAMPLE / "data" / "cotton_L200_4turns.csv"
    clean = Experiments(_manifest(tmp_path, src)).compute().table.iloc[0]
    path = _with_row(tmp_path, 120, value, src)
    with pytest.raises(CurveError, match=rf"^edited.csv: line 121: the force {re.escape(f'{float(value):.6g}')} N is an isolated "
                                         r"spike \(its neighbours are near \d"):
        Experiments(_manifest(tmp_path, path)).compute()
    assert clean["T_M"] == pytest.approx(7.467, abs=0.03) and clean["failure_mode"] == "sliding"


def test_no_spike_is_found_on_clean_curves_with_or_without_ruptures():
    spec = importlib.util.spec_from_file_location("make_data", EXAMPLE / "make_data.py")
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    for seed in range(200):
        for T_M, T_r in ((1.5, 1e9), (30.0, 1e9), (35.0, 30.0), (10.0, 8.0)):
            _, f, _, _ = make.curve(T_M, T_r, np.random.default_rng(seed))
            assert isolated_spikes(f).size == 0, (seed, T_M, T_r)
    for name, (_, _, extra, *_) in FORMATS.items():
        assert isolated_spikes(read_curve(FIXTURES / name, **extra).force).size == 0, name
    Experiments(EXAMPLE / "tests.toml").compute()  # its 30 curves, 2 of them broken: none refused


def test_a_spike_is_found_where_it_is_and_nowhere_else():
    x = np.linspace(0, 1, 400)
    f = np.sin(3 * x) + np.random.default_rng(0).normal(0, 0.01, x.size)
    g = f.copy()
    g[200] += 0.5
    g[310:312] -= 0.4  # two samples
    assert isolated_spikes(f).tolist() == [] and isolated_spikes(g).tolist() == [200, 310, 311]
    step = np.where(x < 0.5, 1.0, 0.3) + np.random.default_rng(1).normal(0, 0.01, x.size)
    assert isolated_spikes(step).tolist() == []  # a rupture is a step, not a spike


# --- the manifest (issue 24, points 2 and 4, and "Smaller") ---------------------------------

@pytest.mark.parametrize("key, value", [("friction", "inf"), ("radius_mm", "nan"), ("twist_turns", "nan"),
                                        ("length_mm", "inf"), ("T0_N", "-inf"), ("rupture_drop", "nan")])
def test_a_non_finite_manifest_value_is_refused_in_one_line(tmp_path, key, value):
    values = {"n_fibres": "20", "radius_mm": "3.15", "length_mm": "800", "friction": "0.3", key: value}
    turns = values.pop("twist_turns", "3")
    text = '[[series]]\nname = "s"\n' + "".join(f"{k} = {v}\n" for k, v in values.items()) + \
        f'tests = [{{file = "{SRC}", twist_turns = {turns}}}]\n'
    (tmp_path / "m.toml").write_text(text)
    r = subprocess.run([sys.executable, "-m", "yarnmd.cli", "experiment", "m.toml", "-o", "out", "--no-figures"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{key} = {float(value)!r}: must be a finite number" in lines[0], r.stderr
    assert not (tmp_path / "out").exists()


def test_the_hint_for_a_series_without_tests_has_single_braces(tmp_path):
    (tmp_path / "m.toml").write_text('[[series]]\nname = "s"\ntests = []\n')
    from yarnmd.experiments import ManifestError, read_manifest

    with pytest.raises(ManifestError) as info:
        read_manifest(tmp_path / "m.toml")
    assert str(info.value).endswith("no tests; give tests = [{file = ..., twist_turns = ...}, ...]")


def test_the_cli_prints_the_columns_chosen_and_a_flipped_sign(tmp_path):
    shutil.copytree(FIXTURES, tmp_path / "f")
    r = subprocess.run([sys.executable, "-m", "yarnmd.cli", "experiment", "f/tests.toml", "-o", "out",
                        "--no-figures", "--json"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 10
    assert "zwick_testxpert3.txt: columns 'Traversenweg absolut' (mm) and 'Standardkraft' (N), found by their " \
           "names; read as cp1252" in r.stderr
    assert "instron_negative.csv: the force 'Load' is negative throughout" in r.stderr


# --- the peak rule's bias (issue 26, point 7) -----------------------------------------------

def _shapes(u, shape):
    if shape == "smooth":
        return np.where(u <= 1, u ** 2 * np.exp(2 * (1 - u)), 1 / (1 + (u - 1) ** 2))
    return np.where(u <= 1, u, np.maximum(1 - 2 * (u - 1), 0.3))  # "sharp": a corner at the peak


@pytest.mark.parametrize("shape, noise, bias", [
    # measured over 100 curves of 200 samples to the peak, peak 1: mean (T_M - 1) per rule,
    # +- 0.01 to 0.2 % (the standard error of the mean); the tolerances are 3 of those
    ("smooth", 0.01, {"parabola": (0.0004, 0.0007), "running_mean": (0.0024, 0.0006), "max": (0.0183, 0.0012)}),
    ("smooth", 0.03, {"parabola": (0.0066, 0.0024), "running_mean": (0.0112, 0.0015), "max": (0.0631, 0.0033)}),
    ("sharp", 0.001, {"parabola": (-0.0079, 0.0003), "running_mean": (-0.0182, 0.0003), "max": (-0.0002, 0.0003)}),
    ("sharp", 0.03, {"parabola": (-0.0069, 0.0039), "running_mean": (-0.0151, 0.0024), "max": (0.0331, 0.0051)}),
])
def test_the_bias_of_each_peak_rule(shape, noise, bias):
    """The parabola is unbiased on a smooth peak and 0.8 % low on a corner; the largest
    sample ('max') is high by the noise's largest excursion (1.8 % at 1 % noise, 6.3 % at 3 %)."""
    x = np.arange(0, 2.5, 1 / 200)
    for rule, (mean, tol) in bias.items():
        got = [find_peak(x * 1e-3, _shapes(x, shape) + np.random.default_rng(s).normal(0, noise, x.size),
                         peak=rule).T_M - 1 for s in range(100)]
        assert abs(np.mean(got) - mean) < tol, (rule, np.mean(got))
    p = find_peak(x * 1e-3, _shapes(x, shape), peak="max")
    assert p.method == "max" and p.T_M == pytest.approx(_shapes(x, shape).max())
