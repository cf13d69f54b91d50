"""Protocol options added for the experiments of issue 12, on the 4-fibre yarn: loading
past the detection, a linear ramp, a drag on the bead velocities, a ramp of the twisting
forces, linear contact springs; and the run folders of earlier campaigns keep their names
when options are added."""

import math

import pytest

from yarnmd.build import build, config_hash
from yarnmd.config import LATER_FIELDS, load_config
from yarnmd.simulation import run
from yarnmd.sweep import load_sweep

TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false", "protocol.loading_schedule=constant", "protocol.twist_hold=grips"]


def _run(tmp, name, *overrides):
    return run(build(load_config(overrides=TINY + list(overrides)), tmp / name).directory, quiet=True)


def test_a_field_at_its_later_default_leaves_the_hash_alone():
    plain = load_config()
    assert "separation_damping" not in plain.identity()["protocol"]
    # an optional field unset by default (None) cannot be written as an override: it is left out
    def toml(v):  # an override's value as TOML writes it
        return str(v).lower() if isinstance(v, bool) else repr(v).replace("'", '"')

    assert config_hash(plain) == config_hash(load_config(overrides=[f"{k}={toml(v)}"
                                                                    for k, v in LATER_FIELDS.items()
                                                                    if v is not None]))
    assert config_hash(plain) != config_hash(load_config(overrides=["protocol.separation_damping=0.01"]))


def test_campaign_points_keep_the_folders_they_ran_in():
    # validation/fig2c ran before the separation options were added; its folders are named
    # by the hash of each point's config
    names = [p.name for p in load_sweep("validation/fig2c/sweep.toml").points()]
    assert names[0] == "n_fibres=20_friction=1_twist_turns=0_12c8241b"
    assert "n_fibres=20_friction=1_twist_turns=3.02_41654a57" in names


@pytest.mark.lammps
def test_loading_past_the_detection_follows_the_same_path_and_holds_more(tmp_path):
    # measured: half sliding at t / t_0 = 2.717 on both runs; the median fibre has slipped
    # L / 10 at 3.82 t_0
    sliding = _run(tmp_path, "sliding", "protocol.twist_turns=1")
    pull_out = _run(tmp_path, "pull_out", "protocol.twist_turns=1", "protocol.separation_criterion=pull_out",
                    "protocol.separation_slip=0.1")
    separate = pull_out["stages"]["separate"]
    # the same yarn under the same loading: it passes half sliding at the same tension
    assert separate["t_half_sliding_over_t0"] == pytest.approx(sliding["T_M_over_T0"], rel=1e-9)
    assert pull_out["T_M_over_T0"] > 1.1 * sliding["T_M_over_T0"]


@pytest.mark.lammps
def test_a_linear_ramp_invents_no_amplification(tmp_path):
    # An untwisted brush slides out about sqrt(sliding_factor) = 3 L/c after t passes t_0:
    # at 0.02 t_0 per L/c (d ln t = 0.02 per L/c at t_0, as the exponential ramp) the
    # detection overshoots by 5 % (measured: 1.050), at 0.06 by 15 % (measured: 1.150).
    r = _run(tmp_path, "linear", "protocol.twist_turns=0", "protocol.loading_schedule=linear",
             "protocol.loading_rate=0.02")
    assert r["T_M_over_T0"] == pytest.approx(1.0, abs=0.10)


@pytest.mark.lammps
def test_a_twisting_force_ramp_changes_the_path_not_the_twisted_yarn(tmp_path):
    # measured: theta 6.698 rad at once, 6.651 over a 10 L/c ramp (-0.7 %); ln T_M/T_0 1.000
    # and 0.990
    at_once = _run(tmp_path, "at_once", "protocol.twist_turns=1")
    ramped = _run(tmp_path, "ramped", "protocol.twist_turns=1", "protocol.twist_ramp_time=10")
    assert ramped["stages"]["twist"]["steps"] > at_once["stages"]["twist"]["steps"]  # the ramp ran
    assert ramped["theta"] == pytest.approx(at_once["theta"], rel=0.02)
    assert ramped["ln_T_M_over_T0"] == pytest.approx(at_once["ln_T_M_over_T0"], rel=0.05)


def test_linear_contact_springs_equal_the_hertz_ones_at_the_matching_overlap():
    # gran/hertz/history is gran/hooke/history times sqrt(R_eff delta): at delta = hooke_overlap d
    # the normal and tangential forces and the damping of the two styles are the same
    from yarnmd.beads import BeadModel
    from yarnmd.lammps_input import contact_commands

    hertz_cfg = load_config()
    hooke_cfg = load_config(overrides=['numerics.contact_model="hooke/history"', "numerics.hooke_overlap=0.01"])
    beads = BeadModel.from_config(hertz_cfg)
    hertz = [float(v) for v in contact_commands(hertz_cfg, beads).split()[2:6]]
    hooke_line = contact_commands(hooke_cfg, beads).splitlines()[0]
    assert hooke_line.startswith("pair_style gran/hooke/history")
    hooke = [float(v) for v in hooke_line.split()[2:6]]
    d = hertz_cfg.yarn.fibre_diameter
    delta, r_eff = 0.01 * d, d / 4
    for k_hertz, k_hooke in zip(hertz, hooke):  # kn, kt, gamma_n, gamma_t
        assert k_hooke * delta == pytest.approx(k_hertz * math.sqrt(r_eff * delta) * delta, rel=1e-9)
