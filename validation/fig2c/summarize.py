"""The fig. 2(c) campaign with the twist held (issue 12): per-series fits and the checks.

    python validation/fig2c/summarize.py

Reads the analysed rows of every point under runs/points/ from the campaign's cache,
analysed_runs.jsonl.gz (yarnmd.campaign; ``python validation/cache_runs.py fig2c`` writes it
again from the run folders, after a point is added or rerun), writes yarnmd analyze's tables,
figures and report into analysis/, then summary.json and series_table.md: alpha per (N, mu_m) series from the twisted runs
at the base loading rate of their N (BASE_RATE; N = 100 at half of it, with its series at
BASE_RATE beside it), ln(T_M/T_0) = alpha mu_m theta^2 R / L with theta and R measured after
the twist, against the paper's 0.85; the quasi-static check (every run against the same
point, with the same probe settings, at twice its rate); a point run with two sets of probe
settings; zero twist and zero friction; a twisting-force ramp against none; per series, the
mu of eq. 5 measured on the sliding fibres and the correlation of slip with radius. Every
number quoted in RESULTS.md comes from here.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from yarnmd import campaign
from yarnmd.analysis import PAPER_ALPHA, fit_twist_law
from yarnmd.fits import line_fit
from yarnmd.report import relative_to_folder, write_analysis

HERE = Path(__file__).resolve().parent
BASE_RATE = 0.02  # per L/c
# N = 100 is loaded at half of it: there, at 3.02 turns, half of 0.02 moved ln by -5.1 %
# (sweep_12 against sweep_11), outside the 5 % of the quasi-static check. Its series at 0.02
# is kept beside it.
BASE_RATE_OF_N = {100: 0.01}
# A series is also formed at a rate other than its N's base rate where it has at least
# MIN_TWISTED twisted runs there: sweep_15 runs N = 20 and 40 at 0.01, so the trend in N
# can be compared at one rate.
COMMON_RATE = 0.01
MIN_TWISTED = 3


def base_rate(n: int) -> float:
    return BASE_RATE_OF_N.get(n, BASE_RATE)


PROBE = ["probe_sliding_factor", "probe_max_strain"]  # the probe schedule's own settings


def main():
    a = campaign.load_campaign(HERE)
    write_analysis(a, HERE / "analysis")
    table = a.table
    # A point twisted with a ramp of the twisting forces (sweep_5) stands in for the same point
    # twisted at once only where that one did not finish (it ran away); the ramp check below
    # compares the two where both did.
    key = ["twist_hold", "N", "mu_m", "theta_nominal", "L_over_R_nominal", "loading_rate", "packing_fraction_nominal"]
    at_once = table[table["twist_ramp_time"] == 0]
    ramped = table[table["twist_ramp_time"] > 0]
    stand_in = ramped.merge(at_once[key], on=key, how="left", indicator=True)["_merge"].eq("left_only").to_numpy()
    table = pd.concat([at_once, ramped[stand_in]])
    table["probe_max_strain"] = table["probe_max_strain"].fillna(np.inf)  # unset: no cap
    # The series: L/R = 60, phi = 0.8, with friction, at the base rate of their N and (where
    # that is slower) at BASE_RATE too
    table["base_rate"] = [base_rate(n) for n in table["N"]]
    in_series = (np.isclose(table["L_over_R_nominal"], 60) & (table["mu_m"] > 0)
                & np.isclose(table["packing_fraction_nominal"], 0.8))
    base = table[in_series & (np.isclose(table["loading_rate"], table["base_rate"])
                             | np.isclose(table["loading_rate"], BASE_RATE)
                             | np.isclose(table["loading_rate"], COMMON_RATE))]
    # A point run at one rate with two sets of probe settings (N = 100, 3.02 turns: sweep_6 with
    # the default probe, sweep_12 with the rest of its series' cap and threshold) enters its
    # series once, with the set of settings most of the series' points ran with; the other run is kept
    # as a check of what the probe settings change.
    group = ["twist_hold", "N", "mu_m", "loading_rate"]
    point = group + ["theta_nominal"]
    base["probe"] = list(zip(*(base[c] for c in PROBE)))  # the whole set, so the mode is one a run used
    modal = base.groupby(group)["probe"].agg(lambda v: v.mode().iloc[0]).reset_index()
    base = base.merge(modal, on=group, suffixes=("", "_series"))
    base["series_probe"] = base["probe"] == base["probe_series"]
    repeated = base.duplicated(point, keep=False)
    probe_checks = []
    for _, other in base[repeated & ~base["series_probe"]].iterrows():
        ref = base[repeated & base["series_probe"]].merge(pd.DataFrame([other[point]]), on=point).iloc[0]
        probe_checks.append({"N": int(other["N"]), "mu_m": float(other["mu_m"]),
                             "turns_nominal": float(other["theta_nominal"] / (2 * math.pi)), "H": float(ref["H"]),
                             "loading_rate": float(other["loading_rate"]),
                             "probe": [{c: float(r[c]) for c in PROBE} for r in (ref, other)],
                             "ln": [float(ref["ln_T_M_over_T0"]), float(other["ln_T_M_over_T0"])],
                             "change": float(other["ln_T_M_over_T0"] / ref["ln_T_M_over_T0"] - 1)})
    base = base[~repeated | base["series_probe"]]

    def label(hold, n, rate, mu=None):
        at = "" if np.isclose(rate, base_rate(n)) else f", at {rate:g} per L/c"
        return f"{hold}: N={n}, " + ("all mu_m" if mu is None else f"mu_m={mu:g}") + at

    base = base.assign(usual=np.isclose(base["loading_rate"], base["base_rate"])
                       | np.isclose(base["loading_rate"], BASE_RATE))
    twisted_in_group = base.assign(twisted=base["theta_nominal"] > 0).groupby(group)["twisted"].transform("sum")
    base = base[base["usual"] | (twisted_in_group >= MIN_TWISTED)]
    series = {}
    for (hold, n, mu, rate), rows in campaign.series(base, group).items():
        if hold != "grips":  # the untwisted runs of each friction belong to every hold
            rows = pd.concat([rows, base[(base["twist_hold"] == "grips") & (base["N"] == n) & (base["mu_m"] == mu)
                                         & np.isclose(base["loading_rate"], rate) & (base["theta_nominal"] == 0)]])
        fit = fit_twist_law(rows)
        twisted = rows[rows["theta_nominal"] > 0]
        free = line_fit(twisted["H_mu_m"], twisted["ln_T_M_over_T0"])  # ln against mu_m theta^2 R / L, free intercept
        last = twisted.sort_values("H_mu_m").tail(2)
        series[label(hold, n, rate, mu)] = {**fit.as_dict(), "twist_hold": hold, "N": int(n), "mu_m": float(mu),
                                            "points": len(rows), "loading_rate": float(rate),
                                            "H_max": float(rows["H"].max()),
                                            "ln_max": float(rows["ln_T_M_over_T0"].max()),
                                            # eq. 5 measured on the sliding half of the fibres
                                            "mu_eq5_sliding_over_mu_m": float(
                                                (twisted["mu_eq5_sliding"] / mu).median()),
                                            "slip_r_correlation": float(twisted["slip_r_correlation"].median()),
                                            # the shape of ln(H): a free intercept, and the slope between
                                            # the two largest H (eq. 2: 0.85 everywhere)
                                            "free_slope": free.slope, "free_slope_stderr": free.slope_stderr,
                                            "free_intercept": free.intercept,
                                            "free_intercept_stderr": free.intercept_stderr,
                                            "last_local_slope": float(np.diff(last["ln_T_M_over_T0"])[0]
                                                                      / np.diff(last["H_mu_m"])[0])
                                            if len(last) == 2 else float("nan")}
    overall = {}  # every friction together, per hold and N, at the usual rates
    for (hold, n, rate), rows in campaign.series(base[base["usual"]], ["twist_hold", "N", "loading_rate"]).items():
        overall[label(hold, n, rate)] = {**fit_twist_law(rows).as_dict(), "H_max": float(rows["H"].max()),
                                         "ln_max": float(rows["ln_T_M_over_T0"].max())}
    # the quasi-static check: every run against the same point (same probe settings, so that the
    # loading rate is the one thing that differs) at twice its rate
    same_point = ["twist_hold", "N", "mu_m", "theta_nominal", "L_over_R_nominal", "packing_fraction_nominal",
                  "twist_ramp_time", "loading_schedule", "prestrain", "contact_model", "separation_criterion",
                  "separation_damping"] + PROBE
    pairs = campaign.quasi_static_pairs(table, same_point)
    rate_checks = [{"N": int(c["N"]), "mu_m": float(c["mu_m"]), "turns_nominal": float(c["theta_nominal"] / (2 * math.pi)),
                    "H": float(c["H_fast"]), "loading_rate": float(c["loading_rate_slow"]),
                    "base_rate": float(c["base_rate_fast"]), "ln_fast": float(c["ln_T_M_over_T0_fast"]),
                    "ln_slow": float(c["ln_T_M_over_T0_slow"]),
                    "change": float(c["ln_T_M_over_T0_slow"] / c["ln_T_M_over_T0_fast"] - 1)}
                   for _, c in pairs.sort_values(["N", "mu_m", "loading_rate_slow"]).iterrows()]
    # fig. 2(b): one twist at several lengths; ln = alpha mu_m theta^2 R / L predicts ln * L / R constant
    lengths = []
    for (hold, n, mu, theta), rows in campaign.series(table[table["theta_nominal"] > 0],
                                                      ["twist_hold", "N", "mu_m", "theta_nominal"]).items():
        if rows["L_over_R_nominal"].round().nunique() < 2:
            continue
        for _, r in rows.sort_values("L_over_R").iterrows():
            lengths.append({"twist_hold": hold, "N": int(n), "mu_m": float(mu), "L_over_R": float(r["L_over_R"]),
                            "theta": float(r["theta"]), "H": float(r["H"]), "ln": float(r["ln_T_M_over_T0"]),
                            "eq2_ln": float(r["eq2_ln"]), "ln_over_H": float(r["ln_T_M_over_T0"] / r["H"])})
    # one change: the packing fraction, against the same point at the default 0.8
    packings = []
    for _, r in table[~np.isclose(table["packing_fraction_nominal"], 0.8)].iterrows():
        same = base[(base["twist_hold"] == r["twist_hold"]) & (base["N"] == r["N"]) & np.isclose(base["mu_m"], r["mu_m"])
                    & np.isclose(base["theta_nominal"], r["theta_nominal"])
                    & np.isclose(base["loading_rate"], r["loading_rate"])]
        for _, ref in same.iterrows():
            packings.append({"N": int(r["N"]), "mu_m": float(r["mu_m"]), "turns_nominal": float(r["theta_nominal"] / (2 * math.pi)),
                             "phi": [float(ref["packing_fraction"]), float(r["packing_fraction"])],
                             "H": [float(ref["H"]), float(r["H"])], "ln": [float(ref["ln_T_M_over_T0"]), float(r["ln_T_M_over_T0"])],
                             "eq2_ln": [float(ref["eq2_ln"]), float(r["eq2_ln"])]})
    # the two ways to hold the twist, at the same point and rate
    same = ["N", "mu_m", "theta_nominal", "loading_rate"]
    holds = at_once[np.isclose(at_once["L_over_R_nominal"], 60) & np.isclose(at_once["packing_fraction_nominal"], 0.8)
                    & (at_once["theta_nominal"] > 0)]
    pairs = holds[holds["twist_hold"] == "tension"].merge(holds[holds["twist_hold"] == "grips"], on=same,
                                                           suffixes=("_tension", "_grips"))
    hold_checks = [{"N": int(c["N"]), "mu_m": float(c["mu_m"]), "turns_nominal": float(c["theta_nominal"] / (2 * math.pi)),
                    "H": [float(c["H_mu_m_grips"]), float(c["H_mu_m_tension"])],
                    "ln": [float(c["ln_T_M_over_T0_grips"]), float(c["ln_T_M_over_T0_tension"])],
                    "change": float(c["ln_T_M_over_T0_tension"] / c["ln_T_M_over_T0_grips"] - 1)}
                   for _, c in pairs.sort_values(["mu_m", "theta_nominal"]).iterrows()]
    ramp_checks = []
    for _, r in ramped[~stand_in].iterrows():
        ref = at_once.merge(pd.DataFrame([r[key]]), on=key).iloc[0]
        ramp_checks.append({"N": int(r["N"]), "mu_m": float(r["mu_m"]), "turns_nominal": float(r["theta_nominal"] / (2 * math.pi)),
                            "theta": [float(ref["theta"]), float(r["theta"])], "H": [float(ref["H"]), float(r["H"])],
                            "ln": [float(ref["ln_T_M_over_T0"]), float(r["ln_T_M_over_T0"])]})
    # the trend in N at mu_m = 0.5 (the confinement at t_M, layer by layer, is measured from
    # committed frames in validation/confinement)

    def trend(at_common_rate: bool) -> list[dict]:
        """alpha against N at mu_m = 0.5: each N at its base rate, or every N at COMMON_RATE."""
        out = []
        for f in series.values():
            n = f["N"]
            if f["twist_hold"] != "grips" or not np.isclose(f["mu_m"], 0.5):
                continue
            if not np.isclose(f["loading_rate"], COMMON_RATE if at_common_rate else base_rate(n)):
                continue
            out.append({"N": n, "loading_rate": f["loading_rate"], "n_twisted": f["n_twisted"], "alpha": f["alpha"],
                        "alpha_stderr": f["alpha_stderr"], "alpha_over_paper": f["alpha_over_paper"],
                        "mu_eq5_sliding_over_mu_m": f["mu_eq5_sliding_over_mu_m"]})
        return sorted(out, key=lambda c: c["N"])

    n_trend, n_trend_common_rate = trend(False), trend(True)
    untwisted = table[table["theta_nominal"] == 0][["N", "mu_m", "T_M_over_T0"]].to_dict("records")
    frictionless = table[table["mu_m"] == 0][["N", "theta_turns", "T_M_over_T0"]].to_dict("records")
    summary = {"paper_alpha": PAPER_ALPHA, "series": series, "overall": overall, "rate_checks": rate_checks,
               "probe_checks": probe_checks, "hold_checks": hold_checks,
               "ramp_checks": ramp_checks, "n_trend": n_trend,
               "n_trend_common_rate": n_trend_common_rate, "untwisted": untwisted, "frictionless": frictionless, "lengths": lengths, "packings": packings,
               "skipped": [{"run": relative_to_folder(r, HERE), "reason": w} for r, w in a.skipped], "points_done": len(table)}
    (HERE / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    lines = ["| twist hold: series | twisted runs | H max | max ln(T_M/T_0) | alpha | +- | alpha / 0.85 | rms vs eq. 2 | "
             "rms vs eq. 6b | mu of eq. 5 (sliding half) / mu_m | corr(r, slip) | free slope | free intercept | "
             "slope over the last two H |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = list(series.items()) + list(overall.items())
    for name, f in rows:
        extra = (f"{f['mu_eq5_sliding_over_mu_m']:.2f} | {f['slip_r_correlation']:+.2f} | "
                 f"{f['free_slope']:.3f} +- {f['free_slope_stderr']:.3f} | "
                 f"{f['free_intercept']:.3f} +- {f['free_intercept_stderr']:.3f} | {f['last_local_slope']:.2f}"
                 if "slip_r_correlation" in f else " |  |  |  | ")
        lines.append(f"| {name} | {f['n_twisted']} | {f['H_max']:.2f} | {f['ln_max']:.2f} | {f['alpha']:.3f} | "
                     f"{f['alpha_stderr']:.3f} | {f['alpha_over_paper']:.0%} | {f['rms_residual_eq2']:.2f} | "
                     f"{f['rms_residual_eq6b']:.2f} | {extra} |")
    for trend_rows, rate_text in ((n_trend, "each at its base rate"), (n_trend_common_rate, f"all at {COMMON_RATE:g} per L/c")):
        lines += ["", f"| N (grips, mu_m = 0.5; {rate_text}) | twisted runs | alpha | +- | alpha / 0.85 | "
                  "mu of eq. 5 (sliding half) / mu_m |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {c['N']} | {c['n_twisted']} | {c['alpha']:.3f} | {c['alpha_stderr']:.3f} | {c['alpha_over_paper']:.0%} | "
                  f"{c['mu_eq5_sliding_over_mu_m']:.2f} |" for c in trend_rows]
    lines += ["", "| quasi-static check | H | rates (per L/c) | ln at the faster | ln at half of it | change |",
              "|---|---|---|---|---|---|"]
    for c in rate_checks:
        base_mark = " (the series' base rate)" if np.isclose(2 * c["loading_rate"], c["base_rate"]) else ""
        lines.append(f"| N={c['N']}, mu_m={c['mu_m']:g}, {c['turns_nominal']:g} turns | {c['H']:.2f} | "
                     f"{2 * c['loading_rate']:g}{base_mark} and {c['loading_rate']:g} | "
                     f"{c['ln_fast']:.3f} | {c['ln_slow']:.3f} | {c['change']:+.1%} |")
    lines += ["", "| probe settings, same point and rate | H | ln, the series' settings | ln, the other | change |",
              "|---|---|---|---|---|"]
    for c in probe_checks:
        ref, other = (f"threshold {p['probe_sliding_factor']:g}, cap " +
                      ("none" if math.isinf(p["probe_max_strain"]) else f"{p['probe_max_strain']:g}") for p in c["probe"])
        lines.append(f"| N={c['N']}, mu_m={c['mu_m']:g}, {c['turns_nominal']:g} turns | {c['H']:.2f} | "
                     f"{c['ln'][0]:.3f} ({ref}) | {c['ln'][1]:.3f} ({other}) | {c['change']:+.1%} |")
    lines += ["", "| fig. 2(b): L/R | hold, N, mu_m | theta (rad) | H | ln(T_M/T_0) | eq. 2 | ln / H |",
              "|---|---|---|---|---|---|---|"]
    lines += [f"| {c['L_over_R']:.1f} | {c['twist_hold']}, {c['N']}, {c['mu_m']:g} | {c['theta']:.2f} | {c['H']:.2f} | "
              f"{c['ln']:.2f} | {c['eq2_ln']:.2f} | {c['ln_over_H']:.2f} |" for c in lengths]
    lines += ["", "| packing | phi realised | H | ln(T_M/T_0) | eq. 2 | ln / eq. 2 |", "|---|---|---|---|---|---|"]
    for c in packings:
        for i in (0, 1):
            lines.append(f"| N={c['N']}, mu_m={c['mu_m']:g}, {c['turns_nominal']:g} turns | {c['phi'][i]:.3f} | "
                         f"{c['H'][i]:.2f} | {c['ln'][i]:.2f} | {c['eq2_ln'][i]:.2f} | {c['ln'][i] / c['eq2_ln'][i]:.2f} |")
    lines += ["", "| twist held by tension against grips, same point | H (mu_m theta^2 R / L) | ln, grips | ln, tension | change |",
              "|---|---|---|---|---|"]
    lines += [f"| N={c['N']}, mu_m={c['mu_m']:g}, {c['turns_nominal']:g} turns | {c['H'][0]:.2f} | {c['ln'][0]:.3f} | "
              f"{c['ln'][1]:.3f} | {c['change']:+.1%} |" for c in hold_checks]
    lines += ["", "| twisting forces | theta (rad) | H | ln(T_M/T_0) |", "|---|---|---|---|"]
    for c in ramp_checks:
        for i, how in ((0, "at once"), (1, "ramped over 10 L/c")):
            lines.append(f"| N={c['N']}, mu_m={c['mu_m']:g}, {c['turns_nominal']:g} turns, {how} | {c['theta'][i]:.2f} | "
                         f"{c['H'][i]:.2f} | {c['ln'][i]:.2f} |")
    lines += ["", "| no amplification expected | T_M/T_0 |", "|---|---|"]
    lines += [f"| untwisted, N={u['N']}, mu_m={u['mu_m']:g} | {u['T_M_over_T0']:.3f} |" for u in untwisted]
    lines += [f"| no friction, N={u['N']}, {u['theta_turns']:.2f} turns | {u['T_M_over_T0']:.3f} |" for u in frictionless]
    (HERE / "series_table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
