"""``--preset``: a named set of values replacing defaults, overridden by the file and by --set."""

import tomllib

import pytest

from yarnmd.build import config_hash
from yarnmd.cli import main
from yarnmd.config import load_config, parse_override
from yarnmd.errors import ConfigError
from yarnmd.presets import PRESETS
from yarnmd.sweep import load_sweep


def preset_value(cfg, text):
    section, key, value = parse_override(text)
    return getattr(getattr(cfg, section), key), value


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_a_preset_sets_each_of_its_values_and_only_those(name):
    cfg, default = load_config(preset=name), load_config()
    changed = {f"{s}.{k}" for s, keys in cfg.to_dict().items() for k, v in keys.items() if default.to_dict()[s][k] != v}
    named = {text.split("=")[0] for text in PRESETS[name].overrides}
    assert changed <= named and changed  # a preset value equal to the default changes nothing
    for text in PRESETS[name].overrides:
        got, wanted = preset_value(cfg, text)
        assert got == pytest.approx(wanted) if isinstance(wanted, float) else got == wanted, text


def test_config_preset_writes_the_whole_config_it_gives_with_each_reason(capsys):
    assert main(["config", "--preset", "paper"]) == 0
    out = capsys.readouterr().out
    for value, reason in PRESETS["paper"].values:
        assert f"#   {value}: {reason}\n" in out
    assert load_config_text(out) == load_config(preset="paper")


def load_config_text(text):
    from yarnmd.config import Config

    return Config.from_dict(tomllib.loads(text))


def test_set_and_a_config_file_override_the_preset(tmp_path):
    over = load_config(overrides=["yarn.bead_spacing=5e-4"], preset="paper")
    assert over.yarn.bead_spacing == 5e-4 and over.protocol.prestrain == 1e-4
    file = tmp_path / "my.toml"
    file.write_text("[protocol]\nprestrain = 1e-3\n")
    mine = load_config(file, preset="paper")
    assert mine.protocol.prestrain == 1e-3 and mine.yarn.bead_spacing == pytest.approx(1e-3 / 3)  # key by key
    assert mine.protocol.loading_schedule == "holds"


def test_the_folder_of_a_preset_is_named_by_its_values_not_by_the_preset():
    spelled = load_config(overrides=PRESETS["paper"].overrides)
    assert config_hash(load_config(preset="paper")) == config_hash(spelled)


def test_an_unknown_preset_is_refused_in_one_line(capsys):
    with pytest.raises(ConfigError, match=r"--preset = 'nope'.*must be one of paper"):
        load_config(preset="nope")
    with pytest.raises(SystemExit):
        main(["build", "--preset", "nope"])
    assert "invalid choice: 'nope' (choose from 'paper')" in capsys.readouterr().err


def test_run_refuses_a_preset_on_an_existing_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["build", "-o", "b", "--set", "yarn.n_fibres=4", "--set", "yarn.length_over_radius=20"]) == 0
    capsys.readouterr()
    assert main(["run", "b", "--preset", "paper"]) == 2
    assert capsys.readouterr().err == "yarnmd: run: --preset applies when building from a config, not to an existing folder\n"


def test_a_sweep_starts_from_its_preset(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\npreset = "paper"\nset = ["yarn.n_fibres=4"]\n'
                     '[vary]\n"protocol.twist_turns" = [0, 1]\n')
    points = load_sweep(sweep).points()
    assert [p.config.protocol.prestrain for p in points] == [1e-4, 1e-4]
    assert [p.config.yarn.bead_spacing for p in points] == [pytest.approx(1e-3 / 3)] * 2


def test_a_sweep_with_an_unknown_preset_is_refused_naming_its_field(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\npreset = "nope"\n[vary]\n"protocol.twist_turns" = [0, 1]\n')
    with pytest.raises(ConfigError, match=r"^config: sweep.preset = 'nope': must be one of paper$"):
        load_sweep(sweep)


def test_the_quick_numerics_note_quotes_the_committed_comparison():
    """issue 23, point 4: the numbers `yarnmd run` prints against the preset are the committed runs'."""
    import json
    from pathlib import Path

    from yarnmd.presets import QUICK_AGAINST_PAPER

    root = Path(__file__).resolve().parent.parent / "validation"
    runs = {"quick": root / "fig2c/runs/points/n_fibres=20_friction=0.5_twist_turns=2.14_05143e09",
            "paper": root / "convergence/runs/points/n_fibres=20_prestrain=0.0001_loading_schedule=holds_hold_time=40_"
                             "bead_spacing=0.000333333_twist_turns=2.14_4a00f6bd"}
    for which, folder in runs.items():
        r = json.loads((folder / "result.json").read_text())
        ln, h, minutes = QUICK_AGAINST_PAPER[which]
        assert f"{ln:.3f}" == f"{r['ln_T_M_over_T0']:.3f}"
        assert f"{h:.2f}" == f"{r['H_mu_m']:.2f}"
        assert f"{minutes:.0f}" == f"{sum(r['wall_time_s'].values()) / 60:.0f}"
    paper = load_config(preset="paper")
    assert paper.yarn.bead_spacing == pytest.approx(1e-3 / 3) and paper.protocol.loading_schedule == "holds"
    r = json.loads((runs["paper"] / "result.json").read_text())
    for key in ("bead_spacing", "prestrain", "loading_schedule", "hold_time"):
        section = "yarn" if key == "bead_spacing" else "protocol"
        assert r["config"][section][key] == getattr(getattr(paper, section), key)
    point = load_config(overrides=["numerics.dump_interval=0", "material.friction=0.5", "yarn.n_fibres=20",
                                   "protocol.twist_turns=2.14"], preset="paper")
    assert r["config_hash"] == config_hash(point)  # the committed point is the preset's, value by value


def test_run_prints_the_quick_numerics_note_only_off_the_preset():
    from yarnmd.cli import quick_numerics_note

    note = quick_numerics_note(load_config())
    assert all(key in note for key in ("bead_spacing", "prestrain", "loading_schedule", "hold_time"))
    assert "ln 1.900 at H = 1.53" in note and "ln 1.825 at H = 1.42" in note
    assert quick_numerics_note(load_config(preset="paper")) is None
    assert "bead_spacing" not in quick_numerics_note(load_config(overrides=["yarn.bead_spacing=3.333e-4"], preset=None))
    assert "bead_spacing" in quick_numerics_note(load_config(overrides=["yarn.bead_spacing=2.5e-4"], preset=None))


def test_the_ramp_prestrain_note_quotes_the_committed_probe_and_holds():
    """issue 23: at prestrain 1e-4 the probe's t_M is not the holds'; the numbers `yarnmd run` prints
    for it are the committed runs' (the probe's sweep and the holds' sweep, one change apart)."""
    import json
    from pathlib import Path

    from yarnmd.loading import PROBE_AGAINST_HOLDS_AT_1E4

    here = Path(__file__).resolve().parent.parent / "validation" / "convergence"
    by_turns = {}
    for column, sweep in enumerate(("sweep_prestrain.toml", "sweep_prestrain_holds.toml")):
        for point in load_sweep(here / sweep).points():
            result = here / "runs" / "points" / point.name / "result.json"
            if result.exists():
                assert point.config.protocol.prestrain == 1e-4 and point.config.yarn.bead_spacing == 5e-4
                by_turns.setdefault(point.config.protocol.twist_turns, {})[column] = json.loads(result.read_text())
    assert PROBE_AGAINST_HOLDS_AT_1E4
    for turns, (probe, holds) in PROBE_AGAINST_HOLDS_AT_1E4.items():
        runs = by_turns[turns]
        assert runs[0]["config"]["protocol"]["loading_schedule"] == "probe"
        assert runs[1]["config"]["protocol"]["loading_schedule"] == "holds"
        assert (f"{probe:.3f}", f"{holds:.3f}") == tuple(f"{runs[c]['ln_T_M_over_T0']:.3f}" for c in (0, 1))
    signs = {probe < holds for probe, holds in PROBE_AGAINST_HOLDS_AT_1E4.values()}
    assert signs == {True, False}  # "below it at one twist and above it at the next"


def test_run_notes_a_ramp_below_the_checked_prestrain_only():
    from yarnmd.cli import ramp_prestrain_note

    note = ramp_prestrain_note(load_config(overrides=["protocol.prestrain=1e-4"]))
    assert "protocol.prestrain = 0.0001 on the 'probe' schedule" in note
    assert "2.14 turns: ln 1.480 against 1.712; 3.02 turns: ln 2.930 against 2.734" in note
    assert ramp_prestrain_note(load_config(overrides=["protocol.prestrain=1e-4", "protocol.loading_schedule=\"constant\""]))
    assert ramp_prestrain_note(load_config()) is None  # 1e-3, where the probe was checked against the holds
    assert ramp_prestrain_note(load_config(preset="paper")) is None  # the holds
    assert ramp_prestrain_note(load_config(overrides=["protocol.prestrain=1e-4", "protocol.separation=\"displacement\""])) is None
