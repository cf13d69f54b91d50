"""yarnmd build: the files it writes, and that LAMMPS reads them as the physics intends."""

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import yarnmd
from yarnmd.build import BUILD_FILE, CONFIG_FILE, DATA_FILE, INPUT_FILE, SETTINGS_FILE, build
from yarnmd.cli import main
from yarnmd.config import Config, load_config
from yarnmd.errors import YarnmdError
from yarnmd.lammps_data import ATOM_STYLE
from yarnmd.lammps_input import read_template

SMALL = ["yarn.n_fibres=4", "yarn.length=0.02"]


def test_build_writes_data_input_resolved_config_and_versions(in_tmp):
    cfg = load_config(overrides=SMALL)
    b = build(cfg, "out")
    files = [BUILD_FILE, CONFIG_FILE, DATA_FILE, INPUT_FILE, SETTINGS_FILE]
    assert sorted(p.name for p in b.directory.iterdir()) == sorted(files)
    text = (b.directory / CONFIG_FILE).read_text()
    assert f"# yarnmd {yarnmd.__version__}" in text and "# lammps 20" in text
    assert load_config(b.directory / CONFIG_FILE) == cfg
    assert not [p for p in in_tmp.iterdir() if p.name.startswith(".")]  # no staging folder left


def test_build_refuses_a_folder_in_use_and_replaces_it_with_force(in_tmp):
    cfg = load_config(overrides=SMALL)
    build(cfg, "out")
    with pytest.raises(YarnmdError, match="already exists and is not empty"):
        build(cfg, "out")
    build(cfg.replace(yarn={"seed": 2}), "out", force=True)
    assert "seed = 2" in (in_tmp / "out" / CONFIG_FILE).read_text()


@pytest.mark.parametrize("overrides, says", [
    (SMALL, "already holds this yarn; to run or resume it: yarnmd run 'my yarn'"),
    (SMALL + ["yarn.seed=2"], "already holds another yarn (its own config.toml); to run or resume that one: "
                              "yarnmd run 'my yarn'; for this config choose another -o DIR"),
])
def test_run_into_an_existing_build_folder_points_to_resuming_it(in_tmp, capsys, overrides, says):
    b = build(load_config(overrides=SMALL), "my yarn")
    before = {p.name: p.stat().st_mtime_ns for p in b.directory.iterdir()}
    assert main(["run", "-o", "my yarn", *[a for o in overrides for a in ("--set", o)]]) == 2
    err = capsys.readouterr().err
    assert err == f"yarnmd: run: 'my yarn' {says}\n" and "--force" not in err
    assert {p.name: p.stat().st_mtime_ns for p in b.directory.iterdir()} == before  # left as it was


def test_run_into_a_folder_that_is_not_a_build_is_refused_without_touching_it(in_tmp, capsys):
    (in_tmp / "notes").mkdir()
    (in_tmp / "notes" / "todo.txt").write_text("x")
    assert main(["run", "-o", "notes", "--set", "yarn.n_fibres=4"]) == 2
    assert "'notes' already exists and is not a build folder; choose another -o DIR" in capsys.readouterr().err
    assert [p.name for p in (in_tmp / "notes").iterdir()] == ["todo.txt"]


def test_build_without_output_names_the_folder_by_the_config_hash(in_tmp, capsys):
    assert main(["build", "--set", "yarn.n_fibres=4", "--set", "yarn.length=0.02"]) == 0
    (folder,) = [p for p in in_tmp.iterdir() if p.name.startswith("yarn-")]
    assert (folder / INPUT_FILE).exists()
    assert "4 fibres" in capsys.readouterr().out


def test_packaged_template_is_found_and_a_user_template_wins(tmp_path):
    assert "@{contact_commands}" in read_template("in.yarn.lmp")
    (tmp_path / "in.yarn.lmp").write_text("# my lab's own\n")
    assert read_template("in.yarn.lmp", tmp_path) == "# my lab's own\n"


@pytest.mark.filterwarnings("ignore:Unknown masses")
def test_data_file_reads_back_with_mdanalysis(in_tmp):
    import MDAnalysis as mda

    b = build(load_config(overrides=SMALL), "out")
    u = mda.Universe(str(b.data_file), format="DATA", atom_style=ATOM_STYLE)
    g = b.geometry
    assert len(u.atoms) == g.n_beads and len(u.bonds) == g.n_beads - 4
    assert np.array_equal(u.atoms.resids, g.fibre + 1)
    assert np.array_equal(u.atoms.types.astype(int), g.brush[g.fibre] + 1)
    # MDAnalysis shifts the box corner to 0; distances are what matter
    assert np.allclose(np.diff(u.atoms.positions[:, 2])[:10], g.bead_spacing * 1e0, atol=1e-9)


def _clean_env():
    env = dict(os.environ)
    env.pop("LD_LIBRARY_PATH", None)
    return env


@pytest.mark.lammps
def test_the_wheels_lmp_reads_the_build_and_runs_zero_steps(in_tmp):
    from yarnmd.engine import lmp_executable

    b = build(Config(), "out")  # the default yarn
    (b.directory / "in.check").write_text(f"include {INPUT_FILE}\nrun 0\n")
    proc = subprocess.run([lmp_executable(), "-in", "in.check", "-log", "none"], cwd=b.directory,
                          capture_output=True, text=True, env=_clean_env(), timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert f"{b.geometry.n_beads} atoms" in proc.stdout
    assert "ERROR" not in proc.stdout and "WARNING" not in proc.stdout


@pytest.mark.lammps
def test_lammps_loads_in_process_without_ld_library_path(tmp_path):
    code = ("import sys, yarnmd; assert 'lammps' not in sys.modules; "
            "from yarnmd.engine import new_lammps; print(new_lammps().version())")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_clean_env(),
                          timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout) >= 20250722


def _system(directory, edit_settings=None):
    from yarnmd.engine import new_lammps

    text = (directory / INPUT_FILE).read_text()
    if edit_settings:
        settings = edit_settings((directory / SETTINGS_FILE).read_text())
        text = text.replace(f"include         {SETTINGS_FILE}", settings)
    lmp = new_lammps()
    cwd = os.getcwd()
    os.chdir(directory)
    try:
        lmp.commands_string(text)
    finally:
        os.chdir(cwd)
    return lmp


@pytest.mark.lammps
def test_no_contact_forces_inside_fibres_and_none_between_touching_straight_fibres(in_tmp):
    # l = d/4: a bead overlaps its second neighbours too (at l = d/2 those just touch, and the
    # bonded first neighbours are excluded by special_bonds anyway)
    b = build(load_config(overrides=["yarn.n_fibres=10", "yarn.length=0.02", "yarn.bead_spacing=2.5e-4",
                                     "protocol.twist_turns=0"]), "out")
    lmp = _system(b.directory)
    lmp.command("run 0")
    f = lmp.numpy.extract_atom("f")
    # beads of one fibre overlap (l < d) but must not push each other; fibres start at >= d apart
    assert np.abs(f).max() == 0.0
    # The same system without the intra-fibre exclusion explodes: the exclusion is what does it.
    bad = _system(b.directory, lambda t: t.replace("exclude molecule/intra all", ""))
    bad.command("run 0")
    assert np.abs(bad.numpy.extract_atom("f")).max() > 1.0


@pytest.mark.lammps
def test_bead_masses_give_the_fibre_linear_density(in_tmp):
    cfg = load_config(overrides=SMALL)
    b = build(cfg, "out")
    lmp = _system(b.directory)
    lmp.command("run 0")
    mass = lmp.numpy.extract_atom("rmass")
    a = cfg.yarn.fibre_radius
    linear_density = cfg.material.density * math.pi * a * a
    assert mass.sum() == pytest.approx(linear_density * cfg.yarn.bead_spacing * b.geometry.n_beads, rel=1e-9)


@pytest.mark.lammps
def test_a_stretched_fibre_has_the_axial_stiffness_e_pi_a2(in_tmp):
    # Two fibres, no contacts between them, each pulled by +-t at its ends: strain = t / (E pi a^2).
    cfg = load_config(overrides=["yarn.n_fibres=2", "yarn.length=0.01", "protocol.prestrain=1e-3"])
    b = build(cfg, "out")
    lmp = _system(b.directory)
    t = b.beads.stretching_tension
    z0 = lmp.numpy.extract_atom("x")[:, 2].copy()
    lmp.commands_string(f"""
        fix pull_top top_ends addforce 0 0 {t}
        fix pull_bottom bottom_ends addforce 0 0 {-t}
        fix calm all viscous {b.beads.bond_damping * 0.5}
        run 30000
    """)
    x = lmp.numpy.extract_atom("x")
    ids = lmp.numpy.extract_atom("id")
    z = x[np.argsort(ids), 2]
    top, bottom = b.geometry.top_ends, b.geometry.bottom_ends
    # the end beads carry the load; the spans between them measure the strain
    strain = ((z[top] - z[bottom]) / (z0[top] - z0[bottom]) - 1.0).mean()
    assert strain == pytest.approx(cfg.protocol.prestrain, rel=0.02)


def test_lammps_path_quotes_what_lammps_would_split_and_refuses_what_no_quote_saves():
    from yarnmd.engine import EngineError, lammps_path

    assert lammps_path("yarn.data") == "yarn.data"
    assert lammps_path("r é"[:2] + "x #$y") == '"r x #$y"'
    assert lammps_path('say "hi"!') == '"""say "hi"!"""'
    for name in ("ü.restart", "a*b.restart", "a%b.lammpstrj", 'ends in "'):
        with pytest.raises(EngineError, match="LAMMPS cannot take the file name"):
            lammps_path(name)


_HANGING_BUILD = """
import importlib, sys, time
from yarnmd.config import load_config
def hang(folder, *args, **kwargs):
    print(folder, flush=True)
    time.sleep(600)
b = importlib.import_module("yarnmd.build")
b.write_build_files = hang
b.build(load_config(overrides=["yarn.n_fibres=4", "yarn.length=0.02"]), sys.argv[1])
"""


def _hanging_build(parent, name):
    """A yarnmd build into parent/name stopped while it writes its files; returns (process, staging folder)."""
    proc = subprocess.Popen([sys.executable, "-c", _HANGING_BUILD, str(parent / name)], stdout=subprocess.PIPE,
                            text=True)
    staging = Path(proc.stdout.readline().strip())
    assert staging.parent == parent and staging.name.startswith(f".{name}.") and staging.name.endswith(".building")
    return proc, staging


def test_the_next_build_removes_what_a_killed_build_left_and_keeps_a_live_one(in_tmp):
    killed, stale = _hanging_build(in_tmp, "a")
    live, running = _hanging_build(in_tmp, "b")
    try:
        killed.kill()
        killed.wait()
        old = in_tmp / ".c.x1y2z3.building"  # left by a yarnmd without the staging lock
        old.mkdir()
        young = in_tmp / ".d.x1y2z3.building"
        young.mkdir()
        hours_ago = time.time() - 2 * 3600
        for folder in (stale, running, old):
            os.utime(folder, (hours_ago, hours_ago))
        build(load_config(overrides=SMALL), "out")
        assert not stale.exists() and not old.exists()
        assert running.is_dir() and young.is_dir()  # a build still running, and one too young to tell
        assert live.poll() is None
    finally:
        live.kill()
        live.wait()
    assert (in_tmp / "out" / CONFIG_FILE).exists() and not (in_tmp / "out" / ".building.lock").exists()


def _ghost_cutoff(settings: str) -> float:
    """The ghost cutoff (m) a settings script gives on several MPI ranks: comm_modify's
    cutoff, or else LAMMPS's own, the contact cutoff d plus the neighbour skin."""
    words = next(line.split() for line in settings.splitlines() if line.startswith("comm_modify"))
    return float(words[words.index("cutoff") + 1]) if "cutoff" in words else None


def test_the_ghost_cutoff_holds_the_longest_bond_a_run_can_reach(in_tmp):
    """Issue 24, point 1: on two ranks a bond of a fibre sliding out in the fast probe stretched
    to 2.54 l (N = 20, mu_m = 1, 3.02 turns, mean strain 54 %) and left the ghost region,
    1.1 mm = d + skin; a pulled fibre may reach the strain prestrain max_tension_ratio = 100 %."""
    for overrides in ([], ["protocol.max_tension_ratio=3000"], ["yarn.bead_spacing=2.5e-4"]):
        cfg = load_config(overrides=SMALL + overrides)
        b = build(cfg, "out", force=True)
        cutoff = _ghost_cutoff((b.directory / SETTINGS_FILE).read_text())
        y, p = cfg.yarn, cfg.protocol
        skin = cfg.numerics.neighbor_skin * y.fibre_diameter
        assert cutoff is not None, "no comm_modify cutoff: the ghost cutoff is d + skin"
        # the measured bond at 54 % mean strain, and three times the largest mean strain
        assert cutoff >= 2.54 * y.bead_spacing + skin
        assert cutoff >= y.bead_spacing * (1 + 3 * p.prestrain * p.max_tension_ratio) + skin
        assert cutoff >= y.fibre_diameter + skin  # never below LAMMPS's own
    assert _ghost_cutoff((build(load_config(overrides=SMALL), "d", force=True).directory
                          / SETTINGS_FILE).read_text()) == pytest.approx(2.1e-3)


def test_build_under_a_file_says_the_file_is_no_folder(in_tmp, capsys):
    (in_tmp / "afile").write_text("x")
    assert main(["build", "-o", "afile/x", *[a for o in SMALL for a in ("--set", o)]]) == 2
    err = capsys.readouterr().err
    assert err == "yarnmd: build: cannot make 'afile/x': 'afile' is a file, not a folder; choose another -o DIR\n"
    assert (in_tmp / "afile").read_text() == "x" and not [p for p in in_tmp.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("umask, file_mode, folder_mode", [(0o022, 0o644, 0o755), (0o027, 0o640, 0o750)])
def test_built_files_and_folders_follow_the_umask(in_tmp, umask, file_mode, folder_mode):
    """Issue 24, point 5: mkstemp and mkdtemp made every file 0600 and the folder 0700."""
    old = os.umask(umask)
    try:
        b = build(load_config(overrides=SMALL), "out")
    finally:
        os.umask(old)
    assert b.directory.stat().st_mode & 0o777 == folder_mode
    assert {p.name: p.stat().st_mode & 0o777 for p in b.directory.iterdir()} == \
        {p.name: file_mode for p in b.directory.iterdir()}


def test_run_prints_no_claim_that_the_committed_data_do_not_support(in_tmp, capsys, monkeypatch):
    """Issue 23, point 6: each run whose ln(T_M/T_0) exceeded 1.15 times eq. 2's told its user
    that "their contact forces add up like a pressure", which no committed number shows. The
    result printed is a committed fig. 2(c) run (N = 40, mu_m = 0.2, 3.38 turns: ln(T_M/T_0)
    is 224 % of eq. 2's); the simulation is not what this test is about."""
    import json

    from yarnmd.files import read_text, run_file

    root = Path(__file__).resolve().parent.parent / "validation" / "fig2c" / "runs" / "points"
    result = json.loads(read_text(run_file(root / "n_fibres=40_friction=0.2_twist_turns=3.38_1f1ea098", "result.json")))
    b = build(load_config(overrides=SMALL), "r")
    monkeypatch.setattr("yarnmd.simulation.run", lambda directory, quiet, ranks: result)
    assert main(["run", "r", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert f"{b.directory}/result.json: T_M/T_0 = {result['T_M_over_T0']:.4g} (ln = " in out
    assert "  (with the twist held, yarnmd's bead yarns amplify more than eq. 2; why is not settled: docs/results.md, \"Where it disagrees with the paper\")\n" in out
    assert "pressure" not in out and "README" not in out
