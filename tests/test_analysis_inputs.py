"""yarnmd analyze on damaged run folders, on nothing, on untwisted yarns, and its figures.

No LAMMPS: each test copies a committed run folder of validation/ (gunzipped), damages one
file as a disk, a kill or a hand edit would, and checks that analyze refuses the run in one
line naming the file, the line or field and the value, writes nothing, and exits 1.
"""

import gzip
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
POINTS = ROOT / "validation" / "fig2c" / "runs" / "points"
FORCE = POINTS / "n_fibres=10_friction=0.5_twist_turns=2.14_f2957227"        # force mode, twisted
UNTWISTED = POINTS / "n_fibres=10_friction=0.5_twist_turns=0_9258de14"       # force mode, zero twist
DISPLACEMENT = ROOT / "validation" / "optimal_radius" / "runs" / "points" / "n_fibres=4_twist_turns=2.01_e7c17588"


@pytest.fixture(autouse=True)
def close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def copy_run(source: Path, folder: Path) -> Path:
    """``source`` copied to ``folder`` with every .gz file gunzipped, so a test can edit it."""
    shutil.copytree(source, folder)
    for packed in folder.glob("*.gz"):
        packed.with_suffix("").write_bytes(gzip.decompress(packed.read_bytes()))
        packed.unlink()
    return folder


def analyze(*args, cwd):
    """``yarnmd analyze ARGS`` run in the folder ``cwd`` (not the checkout, whose yarnmd/ would shadow
    the installed one)."""
    return subprocess.run([sys.executable, "-m", "yarnmd.cli", "analyze", *map(str, args)], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def refused(folder: Path) -> str:
    """The one line of why analyze skips the run in ``folder``."""
    from yarnmd.analysis import Analysis

    a = Analysis([folder]).compute()
    assert a.rows == [], f"{folder.name} was analysed"
    ((run, why),) = a.skipped
    assert run == str(folder) and "\n" not in why
    return why


def test_analyze_refuses_a_damaged_run_in_one_line_exits_1_and_writes_nothing(tmp_path):
    folder = copy_run(FORCE, tmp_path / "run")
    edit_lines(folder / "history_separate.csv", lambda lines: with_cell(lines, -1, "t", "nan"))
    out = tmp_path / "out"
    proc = analyze(folder, "-o", out, cwd=tmp_path)
    assert proc.returncode == 1 and proc.stdout == "" and not out.exists()
    assert proc.stderr.splitlines()[0] == (f"skipped {folder}: history_separate.csv: line "
                                          f"{len((folder / 'history_separate.csv').read_text().splitlines())}: "
                                          "t = 'nan', not a finite number")


def edit_lines(path: Path, edit) -> None:
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(edit(lines)))


def last_row_times(lines, column, factor):
    header = lines[0].strip().split(",")
    cells = lines[-1].strip().split(",")
    k = header.index(column)
    cells[k] = repr(float(cells[k]) * factor)
    return lines + [",".join(cells) + "\n"]


def with_cell(lines, row, column, value):
    row %= len(lines)
    header = lines[0].strip().split(",")
    cells = lines[row].strip().split(",")
    cells[header.index(column)] = value
    return lines[:row] + [",".join(cells) + "\n"] + lines[row + 1:]


# ---------------------------------------------------------------------------------------
# point 2: results that damaged files could forge

def test_a_row_appended_with_ten_times_the_tension_is_refused_not_a_tenfold_T_M(tmp_path):
    folder = copy_run(FORCE, tmp_path / "run")
    history = folder / "history_separate.csv"
    n = len(history.read_text().splitlines())
    edit_lines(history, lambda lines: last_row_times(lines, "t", 10))
    why = refused(folder)
    assert why == (f"history_separate.csv: T_M/T_0 = 28.90238413 from line {n + 1}, but result.json has "
                   "2.890238412: the history is not the one this run wrote")


@pytest.mark.parametrize("damage, why", [
    (lambda lines: lines + ["hello,world\n"], "line {n1}: has 2 of 12 cells: 'hello,world'"),
    (lambda lines: with_cell(lines, -1, "t", "nan"), "line {n}: t = 'nan', not a finite number"),
    (lambda lines: with_cell(lines, 3, "kinetic_energy", "inf"), "line 4: kinetic_energy = 'inf', not a finite number"),
    (lambda lines: lines[:-1] + [lines[-1][:20]], "is truncated: its last line is cut short"),
    (lambda lines: [lines[0].replace(",t,", ",tension,")] + lines[1:], "has no column 't'"),
    (lambda lines: lines[:1], "has no rows"),
], ids=["hello_world", "nan_t", "inf_cell", "cut_last_line", "no_t_column", "no_rows"])
def test_a_damaged_force_history_is_refused_naming_the_file_line_and_value(tmp_path, damage, why):
    folder = copy_run(FORCE, tmp_path / "run")
    history = folder / "history_separate.csv"
    n = len(history.read_text().splitlines())
    edit_lines(history, damage)
    got = refused(folder)
    assert got.startswith("history_separate.csv")
    assert why.format(n=n, n1=n + 1).replace(": has", " has") in got


@pytest.mark.parametrize("damage, why", [
    (lambda lines: with_cell(lines, 40, "T", repr(1e3)), "history_separate.csv: T_M/T_0 = 25.99258858 from lines "
                                                              "41 to 44, but result.json has 6.047860851"),
    (lambda lines: with_cell(lines, 5, "T", "nan"), "history_separate.csv: line 6: T = 'nan', not a finite number"),
    (lambda lines: lines + ["1,2,3\n"], "history_separate.csv: line {n1} has 3 of 10 cells"),
], ids=["spike", "nan_T", "short_row"])
def test_a_damaged_displacement_history_is_refused(tmp_path, damage, why):
    folder = copy_run(DISPLACEMENT, tmp_path / "run")
    history = folder / "history_separate.csv"
    n = len(history.read_text().splitlines())
    edit_lines(history, damage)
    assert refused(folder).startswith(why.format(n1=n + 1))


@pytest.mark.parametrize("name", ["twist_end.lammpstrj", "separate_end.lammpstrj", "separate_end_bonds.dump"])
def test_a_nan_in_a_dump_is_refused_naming_the_file_and_line(tmp_path, name):
    folder = copy_run(FORCE, tmp_path / "run")
    dump = folder / name

    def nan_on_line_12(lines):
        cells = lines[11].split()
        cells[-2] = "nan"
        return lines[:11] + [" ".join(cells) + "\n"] + lines[12:]

    edit_lines(dump, nan_on_line_12)
    assert refused(folder) == f"{name}: line 12: 'nan' is not a finite number"


@pytest.mark.parametrize("key, value, why", [
    ("steps", "many", "result.json: steps = 'many': must be an object of step counts per stage, as yarnmd writes"),
    ("steps", {"stretch": "5500"}, "result.json: steps = {'stretch': '5500'}: must be an object of step counts"),
    ("wall_time_s", [1, 2], "result.json: wall_time_s = [1, 2]: must be an object of wall times in s"),
    ("beads", None, "result.json: beads = None: must be the object of bead parameters yarnmd writes"),
    ("T_M_over_T0", "28", "result.json: T_M_over_T0 = '28': must be a positive number"),
    ("versions", "0.3.0", "result.json: versions = '0.3.0': must be an object, as yarnmd writes"),
], ids=["steps_string", "steps_of_strings", "wall_time_list", "beads_null", "ratio_string", "versions_string"])
def test_a_result_json_field_of_the_wrong_type_is_refused_in_one_line(tmp_path, key, value, why):
    folder = copy_run(FORCE, tmp_path / "run")
    result = json.loads((folder / "result.json").read_text())
    result[key] = value
    (folder / "result.json").write_text(json.dumps(result))
    assert refused(folder).startswith(why)


def test_the_stretching_tension_must_be_a_positive_number(tmp_path):
    folder = copy_run(FORCE, tmp_path / "run")
    result = json.loads((folder / "result.json").read_text())
    result["beads"]["stretching_tension"] = "0.785"
    (folder / "result.json").write_text(json.dumps(result))
    assert refused(folder) == ("result.json: beads.stretching_tension = '0.785': must be a positive number "
                                         "(t_0, in N)")


def test_the_committed_runs_pass_the_checks_unchanged(tmp_path):
    # the checks refuse damage, not the runs yarnmd wrote: both modes, gzipped as committed
    proc = analyze(FORCE, DISPLACEMENT, UNTWISTED, "-o", tmp_path / "out", "--no-figures", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    records = [json.loads(line) for line in proc.stdout.splitlines()]
    for record, source in zip(records, (FORCE, DISPLACEMENT, UNTWISTED)):
        assert record["T_M_over_T0"] == pytest.approx(json.loads((source / "result.json").read_text())["T_M_over_T0"],
                                                      rel=1e-9)


# ---------------------------------------------------------------------------------------
# point 3: a failed analyze does not overwrite a good one

def test_a_pattern_matching_nothing_leaves_a_good_analysis_as_it_was(tmp_path):
    out = tmp_path / "analysis"
    assert analyze(FORCE, "-o", out, cwd=tmp_path).returncode == 0
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in out.iterdir()}
    proc = analyze("typo*", "-o", out, cwd=tmp_path)
    assert proc.returncode == 1
    assert "skipped typo*: not a folder" in proc.stderr
    assert f"no run analysed (1 skipped); nothing written in {out}/" in proc.stderr
    assert {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in out.iterdir()} == before


# ---------------------------------------------------------------------------------------
# point 6: zero twist is shown as 0, not as roundoff

def test_an_untwisted_yarn_is_printed_and_reported_with_zero_twist(tmp_path):
    from yarnmd.analysis import ZERO_TWIST

    measured = json.loads((UNTWISTED / "result.json").read_text())["theta"]
    assert 0 < abs(measured) < ZERO_TWIST  # the roundoff that used to be printed
    out = tmp_path / "out"
    proc = analyze(UNTWISTED, "-o", out, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    row = proc.stdout.splitlines()[1].split()
    header = proc.stdout.splitlines()[0].split()
    shown = dict(zip(header, row[1:]))
    assert shown["theta_turns"] == shown["gamma"] == shown["H"] == "0"
    assert "e-1" not in proc.stdout and "e-3" not in proc.stdout
    table_row = next(line for line in (out / "report.md").read_text().splitlines() if UNTWISTED.name in line)
    assert "e-" not in table_row and "| 0 | 0 | 0 | 0 |" in table_row  # turns, spread, gamma, H


def test_the_run_command_prints_an_untwisted_yarn_with_zero_twist(tmp_path, monkeypatch, capsys):
    # the printout of `yarnmd run` from the result.json of a committed untwisted run
    from yarnmd import cli

    folder = copy_run(UNTWISTED, tmp_path / "run")
    result = json.loads((folder / "result.json").read_text())
    import yarnmd.simulation

    monkeypatch.setattr(yarnmd.simulation, "run", lambda *a, **k: result)
    monkeypatch.setenv("YARNMD_LOCK_HELD", "1")
    assert cli.main(["run", str(folder)]) in (0, None)
    printed = capsys.readouterr().out
    assert "measured theta = 0 rad = 0 turns" in printed and "gamma = 0\n" in printed
    assert "  H = 0 (mu = 1.13 mu_m; 0 with mu_m)" in printed


# ---------------------------------------------------------------------------------------
# point 8: figures

def _figures(analysis, tmp_path, monkeypatch):
    """The figures analysis_figures draws, by file name, kept open."""
    from yarnmd import plots

    kept = {}
    monkeypatch.setattr(plots, "save", lambda ax, path, dpi=300: kept.setdefault(path.name, ax.figure) and
                        [path.with_suffix(".png")])
    plots.analysis_figures(analysis, tmp_path)
    return kept


def outside(fig) -> list[str]:
    """What of ``fig`` (each Axes with its tick labels, axis labels, title and legend) is drawn
    past its edges, by the renderer's bounding boxes."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    edge = fig.bbox
    bad = []
    for ax in fig.axes:
        parts = {"x label": ax.xaxis.label, "y label": ax.yaxis.label, "title": ax.title}
        if ax.get_legend():
            parts["legend"] = ax.get_legend()
        parts["axes with its ticks"] = ax
        for what, artist in parts.items():
            box = artist.get_tightbbox(renderer) if artist is ax else artist.get_window_extent(renderer)
            if box.width and (box.x0 < edge.x0 - 0.5 or box.x1 > edge.x1 + 0.5 or box.y0 < edge.y0 - 0.5
                              or box.y1 > edge.y1 + 0.5):
                bad.append(f"{what} {box.bounds} past {edge.bounds}")
    return bad


@pytest.fixture(scope="module")
def mixed():
    """A force run, a displacement run and two untwisted runs, one at a mu_m of its own."""
    from yarnmd.analysis import Analysis

    return Analysis([FORCE, UNTWISTED, POINTS / "n_fibres=20_friction=1_twist_turns=0_12c8241b",
                     DISPLACEMENT]).compute()


def test_every_figure_of_an_analysis_is_inside_its_edges(mixed, tmp_path, monkeypatch):
    figures = _figures(mixed, tmp_path, monkeypatch)
    assert len(figures) >= 8
    assert {name: outside(fig) for name, fig in figures.items() if outside(fig)} == {}


def test_fig1d_draws_each_separation_mode_on_its_own_axes(mixed, tmp_path, monkeypatch):
    figures = _figures(mixed, tmp_path, monkeypatch)
    force, displacement = figures["fig1d_histories"].axes[0], figures["fig1d_histories_displacement"].axes[0]
    assert force.get_xlabel() == "time since separation began $\\tau$ (ms)"
    assert displacement.get_xlabel() == "grip displacement (mm)"
    assert len(force.get_legend().get_texts()) == 3 and len(displacement.get_legend().get_texts()) == 1
    assert [t.get_text() for t in force.get_legend().get_texts()][1:] == ["0 turns, $\\mu_m$ = 0.5",
                                                                          "0 turns, $\\mu_m$ = 1"]


def test_the_eq5_legend_lists_only_friction_with_points(mixed, tmp_path, monkeypatch):
    ax = _figures(mixed, tmp_path, monkeypatch)["eq5_tension_exponents"].axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["$\\mu_m$ = 0.5, sliding half"]


def test_every_figure_of_the_experiments_is_inside_its_edges(tmp_path, monkeypatch):
    from yarnmd import plots
    from yarnmd.experiments import Experiments

    kept = {}
    monkeypatch.setattr(plots, "save", lambda ax, path, dpi=300: kept.setdefault(path.name, ax.figure) and
                        [path.with_suffix(".png")])
    plots.experiment_figures(Experiments(ROOT / "examples" / "experiments" / "tests.toml").compute(), tmp_path)
    assert len(kept) >= 4
    assert {name: outside(fig) for name, fig in kept.items() if outside(fig)} == {}
