#!/usr/bin/python3
"""Resolution study of Zhang–Paulino case 1: what must scale with the lattice spacing Lc for branching to be a
property of the material and not of the lattice.

Usage:  /usr/bin/python3 validation/zhang_paulino/resolution_study.py LDEM [--quick | --full] [--out DIR]
            [--rules R1,R2] [--jobs 1] [--report FILE] [--keep]

The half plate of cases/zhang_paulino/case1_homogeneous.toml (3 × 3 mm, half-notch 0.3 mm, ±5 m/s, no
damping, 14 µs) at the spacings Lc = 0.1 mm (30 × 30 modules), 0.05 mm (60 × 60, the paper's), 3/86 mm ≈ 0.035 mm
(86 × 86) and 0.025 mm (120 × 120) — mid-height is a corner-node plane at all three — with Δt/Lc fixed (Δt = 1e-8 s at
0.05 mm, 0.33 of the wave transit Lc/c0 and 0.61 of the critical step at every spacing), each an ensemble
(`ldem ensemble`, docs/ensembles.md) of seeded realisations under one rule for the bar law's parameters:

  fixed_peak_strain     ε_p = 0.025 at every Lc (Kosteski et al.'s Table 1): the tensile strength
                        f_t = E·ε_p = 81 MPa, G_f and l_ch = E·G_f/f_t² = 0.174 mm are those of one material;
                        k_r = ε_r/ε_p = 2·G_f·A_f/(EA·ε_p²·L) ∝ 1/Lc keeps G_f per crack area (Rocha's
                        energy equality). Perturbation: node jitter of 0.05·Lc.
  flaw_size_per_module  Rocha's rule ε_p = R_f·√(G_f/((1 − ν²)E)) with the flaw size d_eq = 1/R_f² a fixed
                        number of modules (3.72·Lc, the paper's ε_p = 0.025 at Lc = 0.05 mm): ε_p ∝ Lc^-1/2, k_r
                        fixed at 2.42; G_f kept, f_t and l_ch ∝ Lc (the lattice tends to a brittle, LEFM material).
                        Perturbation: node jitter of 0.05·Lc.
  strength_field        ε_p = 0.025 on average as fixed_peak_strain, its disorder a Weibull random field of the
                        peak strain (CV 0.1) with a physical correlation length of 0.1 mm, the same flaw
                        population per unit volume at every Lc, instead of a node jitter whose size (0.05·Lc) and
                        density (one per node) follow the lattice.
  strong_jitter         fixed_peak_strain with a node jitter of 0.25·Lc: a lattice far from regular, whose
                        cubic planes (the notch plane among them) are no longer straight cleavage planes.
  medium_jitter         the same with 0.15·Lc, at 0.035 and 0.025 mm: how much disorder it takes.
  half_time_step        fixed_peak_strain with Δt halved (0.31 of the critical step): the time step's share.
  ramped_load           fixed_peak_strain with the 5 m/s ramped over 0.5 µs: a loading front of physical
                        width instead of a step that the lattice's dispersion resolves on Lc.
  (strength_field and strong_jitter from 0.05 mm down: at 0.1 mm the weakest bars of the field would snap
  back, k_r < 1; the last two at 0.05 and 0.035 mm only)

--quick: 2 members at 0.05 and 0.035 mm, rule fixed_peak_strain (a smoke test, under a CPU-minute);
default: 4 members per spacing and rule; --full: 8 members at 0.1, 0.05 and 0.035 mm (at 0.025 mm 4, 8 for strong_jitter; strong_jitter also at
1/60 mm ≈ 0.0167 mm, 180 × 180 modules, Δt = 1e-8/3 s, 6 members, and at 1/80, 1/100 and 1/120 mm, 240, 300 and
360 modules across, Δt = 2.5, 2 and 1.67 ns, 8 members each), about 50 CPU-minutes for all the rules, 45 of them
for strong_jitter (a member takes 1.2 CPU-seconds at 0.05 mm, and the cost grows as the cube of the modules
across, with the time step: about 3.5, 10, 33, 56, 88 and 165 CPU-seconds at 0.035, 0.025, 1/60, 1/80, 1/100 and
1/120 mm).
Each ensemble goes to OUT/<rule>/Lc<mm>/ and is reused when its ensemble.json holds the same settings (delete
the folder to rerun); the members write the first and last snapshot only (the study reads none) and their
results.h5 and checkpoint.h5 are deleted, unless --keep (the case's 28 snapshots, 0.7 GB per member at 1/80 mm).
Prints the table (Lc, rule, members branched, median first-branch crack length and angle with the
5–95 % interval, fracture energy / (G_f·A) with A the broken bars' fracture area and per projected crack area,
tip speed before branching / c_R, initiation time) and the trend of each rule with Lc; where every spacing has
a majority of its members branched, the Lc → 0 extrapolation of the median branch length and angle by straight
lines over all the spacings and over the finest three, with bootstrap 5–95 % intervals (resampling each
spacing's members), and the finest spacing against Zhang–Paulino (its median within 15 % of their 1.05 mm or not,
their length and angle inside the members' 5–95 % or not, the change from the next coarser spacing); writes the
report (--report; with --full and every rule validation/zhang_paulino/resolution_study.md, the committed one,
else OUT/resolution_study.md) and its picture (resolution_study.png beside it). OUT: --out, default
out/zhang_paulino_resolution[_quick|_full].
Exit status: 0 when every member ran (exit 0 or 5), 2 for an unknown rule, else the first failing ensemble's.
"""
import argparse
import json
import math
import os
import sys
import tomllib

import numpy as np

from ldemloop import ensemble

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CASE = os.path.join(ROOT, "cases", "zhang_paulino", "case1_homogeneous.toml")
REF = json.load(open(os.path.join(HERE, "references.json")))["case1"]

WIDTH = 3.0e-3  # plate side [m]
PAPER_LC = 5.0e-5
PAPER_DT = 1.0e-8
PAPER_PEAK_STRAIN = 0.025
FRACTURE_ENERGY = 352.3  # G_f [J/m^2] of the case
# modules across the 3 mm side: even, so that mid-height (the notch plane) is a corner-node plane
SPACINGS = (30, 60, 86, 120)


def spacing_sets(modules):
    lc = WIDTH / modules
    sets = [] if modules == 60 else [f"lattice.spacing={lc!r}", f"lattice.modules=[{modules},{modules},1]",
                                     f"solver.time_step={PAPER_DT * lc / PAPER_LC!r}"]
    return lc, sets


def rule_sets(rule, lc):
    """(--set overrides, --perturb specs, cv, correlation length) of a rule at spacing lc."""
    if rule == "fixed_peak_strain":
        return [], ["jitter=0.05"], None, None
    if rule == "flaw_size_per_module":
        # d_eq = 3.72·Lc: ε_p = R_f·√(G_f/((1-ν²)E)) with R_f = 1/√d_eq ∝ Lc^-1/2
        eps = PAPER_PEAK_STRAIN * math.sqrt(PAPER_LC / lc)
        return ([] if lc == PAPER_LC else [f"material.peak_strain={eps!r}"]), ["jitter=0.05"], None, None
    if rule == "strength_field":
        return [], ["weibull=peak_strain"], 0.1, 1.0e-4
    if rule == "strong_jitter":
        return [], ["jitter=0.25"], None, None
    if rule == "medium_jitter":
        return [], ["jitter=0.15"], None, None
    if rule == "half_time_step":
        return [f"solver.time_step={0.5 * PAPER_DT * lc / PAPER_LC!r}"], ["jitter=0.05"], None, None
    if rule == "ramped_load":
        return [f"boundary[{i}].ramp_time={LOAD_RAMP!r}" for i in (0, 1)], ["jitter=0.05"], None, None
    raise SystemExit(f"--rules: unknown rule {rule!r}; known: {', '.join(RULES)}")


RULES = ("fixed_peak_strain", "flaw_size_per_module", "strength_field", "strong_jitter", "medium_jitter",
         "half_time_step", "ramped_load")
# the checks of the time step and of the loading run at the two coarser spacings only
# strength_field at 0.1 mm: its weakest bars would snap back (k_r < 1, ldem refuses the case)
RULE_SPACINGS = {"half_time_step": (60, 86), "ramped_load": (60, 86), "strong_jitter": (60, 86, 120, 180, 240, 300, 360),
                 "medium_jitter": (86, 120),
                 "strength_field": (60, 86, 120)}
LOAD_RAMP = 0.5e-6  # [s]: of the order of the wave transit of the half height (0.8 µs), far above Lc/c0
# --full only: the spacings finer than 0.025 mm (Lc = 1/60 … 1/120 mm) and their members; the CPU of a member
# grows as the cube of the modules across (nodes ∝ modules², steps ∝ modules)
FINE_MEMBERS = {180: 6, 240: 8, 300: 8, 360: 8}
# The study reads no snapshot (crack_tip.csv, broken_bars.csv, energy.csv and summary.json do not depend on the
# snapshot interval): without --keep the members write only the first and last, for results.h5 grows as the
# nodes (0.7 GB per member at 240 × 240 modules with the case's 28 snapshots, all kept until the ensemble ends).
with open(CASE, "rb") as _f:
    END_TIME = tomllib.load(_f)["solver"]["end_time"]  # [s]


def run_one(ldem, rule, modules, n, out, jobs, keep):
    lc, sets = spacing_sets(modules)
    rsets, perturb, cv, corr = rule_sets(rule, lc)
    sets = sets + rsets + ([] if keep else [f"output.snapshot_interval={END_TIME!r}"])
    folder = os.path.join(out, rule, f"Lc{lc * 1e3:.4f}")
    rep_path = os.path.join(folder, "ensemble.json")
    if os.path.exists(rep_path):
        rep = json.load(open(rep_path))
        st = rep["settings"]
        if st["sets"] == sets and st["perturb"] == perturb and st["members"] == n and st["cv"] == cv \
                and st["correlation_length"] == corr:
            print(f"{rule} Lc = {lc * 1e3:.4f} mm: reusing {folder}", flush=True)
            return rep, 0
    args = [CASE, "--ldem", ldem, "--n", str(n), "--out", folder, "--jobs", str(jobs), "--no-plots"]
    for p in perturb:
        args += ["--perturb", p]
    if cv is not None:
        args += ["--cv", repr(cv), "--correlation-length", repr(corr)]
    for s in sets:
        args += ["--set", s]
    code = ensemble.main(args)
    if not keep:
        for d in os.listdir(folder):
            for f in ("results.h5", "checkpoint.h5", "results.xdmf"):
                p = os.path.join(folder, d, f)
                if os.path.isfile(p):
                    os.remove(p)
    if not os.path.exists(rep_path):
        return None, code or 1
    return json.load(open(rep_path)), code


def folder_of(out, rule, modules):
    return os.path.join(out, rule, f"Lc{WIDTH / modules * 1e3:.4f}")


NOTCH_TIP = 0.3e-3  # x of the half-notch's tip [m]
EARLY_RUN = 0.3e-3  # crack run from the notch tip over which the single crack is measured [m]


def early_crack(member_dir, lc, initiation_time):
    """The single crack's first EARLY_RUN of growth, before any member branches: (time it takes from the
    crack's initiation (summary.json), fracture energy dissipated by then / (G_f·Lc·EARLY_RUN)), from crack_tip.csv and energy.csv;
    None where the front never got that far."""
    try:
        tip = np.genfromtxt(os.path.join(member_dir, "crack_tip.csv"), delimiter=",", names=True)
        en = np.genfromtxt(os.path.join(member_dir, "energy.csv"), delimiter=",", names=True)
    except OSError:
        return None
    far = np.nonzero(tip["tip_x"] >= NOTCH_TIP + EARLY_RUN)[0]
    if not len(far) or initiation_time is None:
        return None
    t0, t1 = initiation_time, tip["time"][far[0]]
    frac = float(np.interp(t1, en["time"], en["fracture"]))
    # how far the front's tip left the notch plane (mid-height) over that run
    excursion = float(np.max(np.abs(tip["tip_y"][: far[0] + 1] - 0.5 * WIDTH)))
    return t1 - t0, frac / (FRACTURE_ENERGY * lc * EARLY_RUN), excursion


def row_of(rule, modules, rep, folder):
    lc = WIDTH / modules
    o = rep["outputs"]
    n = rep["settings"]["members"]
    cr = rep.get("rayleigh_speed") or float("nan")

    def stat(name, scale=1.0):
        s = o[name]
        if not s["members"]:
            return None
        return (s["median"] * scale, s["p05"] * scale, s["p95"] * scale)

    e, a, L = (np.array([np.nan if v is None else v for v in o[k]["values"]], float)
               for k in ("fracture_energy", "fractured_area", "crack_length"))
    early = [early_crack(os.path.join(folder, m["folder"]), lc, t)
             for m, t in zip(rep["members"], o["initiation_time"]["values"])]
    early = np.array([e for e in early if e is not None], float).reshape(-1, 3)
    # the plate is one module (Lc) thick: the projected crack area of the crack path is crack_length·Lc
    return {"early_speed": tuple(EARLY_RUN / np.percentile(early[:, 0], (50, 95, 5)) / cr) if len(early) else None,
            "early_energy": tuple(np.percentile(early[:, 1], (50, 5, 95))) if len(early) else None,
            "early_excursion_mm": tuple(np.percentile(early[:, 2] * 1e3, (50, 5, 95))) if len(early) else None,
            "rule": rule, "Lc_mm": lc * 1e3, "members": n,
            "branched": int(sum(v == 1.0 for v in o["branched"]["values"])),
            "length_mm": stat("first_branch_crack_length", 1e3), "angle_deg": stat("branch_angle"),
            "energy_per_bar_area": float(np.nanmedian(e / (FRACTURE_ENERGY * a))),
            "energy_per_path_area": float(np.nanmedian(e / (FRACTURE_ENERGY * np.where(L > 0, L, np.nan) * lc))),
            "speed_before_branch": stat("mean_crack_speed_before_branch", 1.0 / cr),
            "mean_speed": stat("mean_crack_speed", 1.0 / cr),
            "initiation_us": stat("initiation_time", 1e6), "fragments": stat("fragments"),
            "branch_lengths_mm": [v * 1e3 for v in o["first_branch_crack_length"]["values"] if v is not None],
            "branch_angles_deg": [v for v in o["branch_angle"]["values"] if v is not None]}


def fmt3(t, spec=".3g"):
    if t is None:
        return "—"
    return f"{format(t[0], spec)} [{format(t[1], spec)}, {format(t[2], spec)}]"


BOOTSTRAP_RESAMPLES = 10000
BOOTSTRAP_SEED = 20050101  # fixed: the report is the same on every run of the same ensembles
LENGTH_TOLERANCE = 0.15  # the study's target: the finest spacing's median within 15 % of Zhang–Paulino's 1.05 mm


def fits_branching(rows):
    """The spacings where a majority of the members branched (a median branch length and angle that say
    something about the rule, not about its one or two members that branched)."""
    return [r for r in rows if r["length_mm"] and r["branched"] * 2 > r["members"]]


def _resampled_medians(values, rng):
    """Medians of BOOTSTRAP_RESAMPLES resamples (with replacement) of one spacing's members."""
    v = np.asarray(values, float)
    return np.median(v[rng.integers(0, len(v), (BOOTSTRAP_RESAMPLES, len(v)))], axis=1)


def line_fit(rows, key):
    """Straight line median(Lc) = y0 + a·Lc through the spacings' medians of the members' `key` (least squares),
    and the 5–95 % of y0 and a over bootstrap resamples of each spacing's members (the sampling error of the
    medians; the straight line itself is the model, first order in Lc, and carries no error bar)."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    x = np.array([r["Lc_mm"] for r in rows])
    a, y0 = np.polyfit(x, [np.median(r[key]) for r in rows], 1)
    ab, y0b = np.polyfit(x, np.array([_resampled_medians(r[key], rng) for r in rows]), 1)
    return {"y0": y0, "y0_interval": tuple(np.percentile(y0b, (5, 95))),
            "slope": a, "slope_interval": tuple(np.percentile(ab, (5, 95)))}


def extrapolations(rows):
    """Lc → 0 of the median branch length and angle, over all the spacings and over the finest three (when
    there are more), where every spacing has a majority of its members branched; [] otherwise."""
    fit = fits_branching(rows)
    if len(fit) < len(rows) or len(fit) < 3:
        return []
    fit = sorted(fit, key=lambda r: -r["Lc_mm"])
    subsets = [(f"all {len(fit)}", fit)] + ([("the finest three", fit[-3:])] if len(fit) > 3 else [])
    return [{"over": name, "Lc_mm": [r["Lc_mm"] for r in sub], "length": line_fit(sub, "branch_lengths_mm"),
             "angle": line_fit(sub, "branch_angles_deg")} for name, sub in subsets]


def finest_against_reference(rows):
    """The finest spacing with a majority branched against Zhang–Paulino, and its change from the next coarser
    one with the bootstrap 5–95 % of that change; None when fewer than two spacings branch."""
    fit = sorted(fits_branching(rows), key=lambda r: r["Lc_mm"])
    if len(fit) < 2:
        return None
    fine, next_ = fit[0], fit[1]
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    ref_l = REF["first_branch_crack_length_mm"]["zhang_paulino"]
    ref_a = REF["branch_angle_deg"]["zhang_paulino"]
    out = {"Lc_mm": fine["Lc_mm"], "next_Lc_mm": next_["Lc_mm"]}
    for key, members, ref in (("length_mm", "branch_lengths_mm", ref_l), ("angle_deg", "branch_angles_deg", ref_a)):
        med, p05, p95 = fine[key]
        change = _resampled_medians(fine[members], rng) - _resampled_medians(next_[members], rng)
        out[key] = {"median": med, "interval": (p05, p95), "reference": ref, "deviation": med / ref - 1.0,
                    "reference_inside": bool(p05 <= ref <= p95),
                    "change": float(np.median(fine[members]) - np.median(next_[members])),
                    "change_interval": tuple(np.percentile(change, (5, 95)))}
    return out


def trend(rows):
    """One line on a rule's trend with Lc: its spacings' branched fractions and medians, the Lc → 0 extrapolation
    where every spacing has a majority branched, and the finest spacing against Zhang–Paulino."""
    head = ("branched " + ", ".join(f"{r['branched']}/{r['members']}" for r in rows) + ", median first-branch length "
            + ", ".join("—" if not r["length_mm"] else f"{r['length_mm'][0]:.3g}" for r in rows) + " mm, angle "
            + ", ".join("—" if not r["angle_deg"] else f"{r['angle_deg'][0]:.3g}" for r in rows) + "° at Lc = "
            + ", ".join(f"{r['Lc_mm']:.4f}" for r in rows) + " mm")
    lost = [f"{r['Lc_mm']:.4f} mm ({r['branched']} of {r['members']})" for r in rows if r not in fits_branching(rows)]
    if lost:
        return f"{head}; no extrapolation: at most half the members branch at " + ", ".join(lost)
    ex = extrapolations(rows)
    if not ex:
        return f"{head}; every spacing branches, but a straight-line fit needs at least 3 spacings"
    parts = [f"Lc → 0 (straight line over {e['over']} spacings): length {e['length']['y0']:.3g} mm "
             f"[{e['length']['y0_interval'][0]:.3g}, {e['length']['y0_interval'][1]:.3g}], "
             f"angle {e['angle']['y0']:.3g}° "
             f"[{e['angle']['y0_interval'][0]:.3g}, {e['angle']['y0_interval'][1]:.3g}]" for e in ex]
    f = finest_against_reference(rows)
    L, A = f["length_mm"], f["angle_deg"]
    parts.append(
        f"finest Lc = {f['Lc_mm']:.4f} mm: length {L['median']:.3g} mm, {L['deviation'] * 100:+.0f} % from "
        f"Zhang–Paulino's "
        f"{L['reference']:g} mm ({'within' if abs(L['deviation']) <= LENGTH_TOLERANCE else 'outside'} "
        f"{LENGTH_TOLERANCE * 100:.0f} %), which lies {'inside' if L['reference_inside'] else 'outside'} "
        f"the members' 5–95 % "
        f"[{L['interval'][0]:.3g}, {L['interval'][1]:.3g}]; angle {A['median']:.3g}°, Zhang–Paulino's "
        f"{A['reference']:g}° {'inside' if A['reference_inside'] else 'outside'} [{A['interval'][0]:.3g}, "
        f"{A['interval'][1]:.3g}]; change from Lc = {f['next_Lc_mm']:.4f} mm: length {L['change']:+.3g} mm "
        f"[{L['change_interval'][0]:+.3g}, {L['change_interval'][1]:+.3g}], angle {A['change']:+.3g}° "
        f"[{A['change_interval'][0]:+.3g}, {A['change_interval'][1]:+.3g}]")
    return f"{head}; " + "; ".join(parts)


def extrapolation_table(table):
    """The Lc → 0 fits of every rule that branches at every spacing, as a markdown table (empty if none)."""
    lines = []
    for rule, rows in table.items():
        for e in extrapolations(rows):
            L, A = e["length"], e["angle"]
            lines.append(f"| {rule} | {e['over']}: {', '.join(f'{x:.4f}' for x in e['Lc_mm'])} | "
                         f"{fmt3((L['y0'],) + L['y0_interval'])} | {fmt3((L['slope'],) + L['slope_interval'])} | "
                         f"{fmt3((A['y0'],) + A['y0_interval'])} | {fmt3((A['slope'],) + A['slope_interval'])} |")
    if not lines:
        return []
    return ["| rule | spacings fitted, Lc [mm] | branch length at Lc → 0 [mm] | its slope [mm per mm of Lc] | "
            "branch angle at Lc → 0 [deg] | its slope [deg per mm of Lc] |", "|---|---|---|---|---|---|"] + lines


def picture(path, table, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(22.5, 8.4))
    ax = [fig.add_subplot(2, 5, i + 1) for i in range(5)]
    for k, (rule, rows) in enumerate(table.items()):
        c = f"C{k}"
        lc = np.array([r["Lc_mm"] for r in rows])
        ax[0].plot(lc, [r["branched"] / r["members"] for r in rows], "o-", color=c, label=rule)
        for r in rows:
            ax[1].plot([r["Lc_mm"]] * len(r["branch_lengths_mm"]), r["branch_lengths_mm"], ".", color=c, alpha=0.5)
        for e in extrapolations(rows):  # the Lc → 0 straight lines, over all spacings and over the finest three
            for j, key in ((1, "length"), (2, "angle")):
                xs = np.array([0.0, max(e["Lc_mm"])])
                ax[j].plot(xs, e[key]["y0"] + e[key]["slope"] * xs, ls="--" if e["over"].startswith("all") else ":",
                           color=c, lw=0.9)
        for j, key in ((1, "length_mm"), (2, "angle_deg"), (3, "early_speed"), (4, "early_energy")):
            m = [(r["Lc_mm"], r[key]) for r in rows if r[key]]
            if m:
                ax[j].errorbar([p[0] for p in m], [p[1][0] for p in m],
                               yerr=[[max(p[1][0] - p[1][1], 0) for p in m], [max(p[1][2] - p[1][0], 0) for p in m]],
                               fmt="s-", color=c, capsize=3, label=rule)
    ax[1].axhline(REF["first_branch_crack_length_mm"]["zhang_paulino"], color="k", ls="--", lw=0.8,
                  label="Zhang–Paulino")
    ax[2].axhline(REF["branch_angle_deg"]["zhang_paulino"], color="k", ls="--", lw=0.8, label="Zhang–Paulino")
    for a, t in zip(ax, ("fraction of members branched within 14 µs",
                         "first-branch crack length [mm] (median, 5–95 %, members; lines: Lc → 0 fits)",
                         "branch angle [deg] (median, 5–95 %; lines: Lc → 0 fits)",
                         "tip speed over the first 0.3 mm / c_R",
                         "fracture energy over the first 0.3 mm / (G_f·Lc·0.3 mm)")):
        a.set_xlabel("Lc [mm]")
        a.set_title(t, fontsize=9)
        a.set_xlim(0, 0.105)
        a.grid(alpha=0.3)
    ax[0].set_ylim(-0.05, 1.05)
    ax[0].legend(fontsize=7)
    ax[1].legend(fontsize=7)
    ax[2].legend(fontsize=7)
    # the broken bars of member 0, coloured by break time: the paper's spacing and the finest under the first rule,
    # and the two finest under strong_jitter (or the first rule's other spacings)
    first = next(iter(table))
    rows = table[first]
    paper = [r for r in rows if abs(r["Lc_mm"] - PAPER_LC * 1e3) < 1e-9]
    shown = [(first, r) for r in (paper[:1] + [rows[-1]])]
    if "strong_jitter" in table and first != "strong_jitter":
        shown += [("strong_jitter", r) for r in table["strong_jitter"][-2:]]
    shown += [(first, r) for r in rows if all(r is not x[1] for x in shown)]
    for j, (rule, r) in enumerate(shown[:4]):
        a = fig.add_subplot(2, 5, 6 + j)
        modules = int(round(WIDTH / (r["Lc_mm"] * 1e-3)))
        f = os.path.join(folder_of(out, rule, modules), "member_000", "broken_bars.csv")
        try:
            d = np.genfromtxt(f, delimiter=",", names=True)
            sc = a.scatter(d["x"] * 1e3, d["y"] * 1e3, c=d["break_time"] * 1e6, s=0.5, cmap="viridis", vmin=3, vmax=14)
        except (OSError, ValueError):
            continue
        a.set_aspect("equal")
        a.set_xlim(0, 3)
        a.set_ylim(0.75, 2.25)
        a.set_title(f"{rule}, Lc = {r['Lc_mm']:.4f} mm, member 0: broken bars", fontsize=8)
        a.set_xlabel("x [mm]")
        fig.colorbar(sc, ax=a, shrink=0.6, label="break time [µs]")
    a = fig.add_subplot(2, 5, 10)
    for k, (rule, rows) in enumerate(table.items()):
        m = [(r["Lc_mm"], r["early_excursion_mm"]) for r in rows if r["early_excursion_mm"]]
        if m:
            a.errorbar([p[0] for p in m], [p[1][0] / p[0] for p in m],
                       yerr=[[max(p[1][0] - p[1][1], 0) / p[0] for p in m], [max(p[1][2] - p[1][0], 0) / p[0] for p in m]],
                       fmt="s-", color=f"C{k}", capsize=3, label=rule)
    a.set_xlim(0, 0.105)
    a.set_xlabel("Lc [mm]")
    a.set_title("tip's largest distance from the notch plane over the first 0.3 mm [modules]", fontsize=8)
    a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ldem")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true")
    g.add_argument("--full", action="store_true")
    ap.add_argument("--rules", default=None, help="comma-separated subset of " + ", ".join(RULES))
    ap.add_argument("--out", default=None, help="default out/zhang_paulino_resolution[_quick|_full]")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--report", default=None,
                    help="default: with --full and every rule validation/zhang_paulino/resolution_study.md, "
                         "else OUT/resolution_study.md")
    ap.add_argument("--keep", action="store_true",
                    help="the case's snapshots in the members' results.h5, kept with checkpoint.h5")
    a = ap.parse_args()
    ldem = os.path.abspath(a.ldem)
    # each mode its own folder: an ensemble's folder is reused only with the same number of members
    a.out = a.out or "out/zhang_paulino_resolution" + ("_quick" if a.quick else "_full" if a.full else "")
    # the committed report is the one of every rule: a subset of the rules writes into OUT unless told otherwise
    a.report = a.report or (os.path.join(HERE, "resolution_study.md") if a.full and not a.rules
                            else os.path.join(a.out, "resolution_study.md"))
    rules = a.rules.split(",") if a.rules else (["fixed_peak_strain"] if a.quick else list(RULES))
    plan = []  # (rule, modules, members)
    unknown = [r for r in rules if r not in RULES]
    if unknown:
        print(f"error: --rules {a.rules}: unknown rule {unknown[0]!r}; known: {', '.join(RULES)}", file=sys.stderr)
        return 2
    for rule in rules:
        for m in RULE_SPACINGS.get(rule, SPACINGS):
            if a.quick and m in (30, 120):
                continue
            # --full: 8 members, but 4 at 0.025 mm except for strong_jitter, the rule that branches there
            if m in FINE_MEMBERS:  # Lc ≤ 1/60 mm, ≥ 27× the CPU of the paper's spacing: --full only
                if a.full:
                    plan.append((rule, m, FINE_MEMBERS[m]))
                continue
            plan.append((rule, m, 2 if a.quick else (8 if a.full and (m != 120 or rule == "strong_jitter") else 4)))
    table, status = {}, 0
    for rule, m, n in plan:
        rep, code = run_one(ldem, rule, m, n, a.out, a.jobs, a.keep)
        if code not in (0, 5):
            status = status or code
        if rep is not None:
            table.setdefault(rule, []).append(row_of(rule, m, rep, folder_of(a.out, rule, m)))

    head = ("| rule | Lc [mm] | branched | first-branch crack length [mm] | branch angle [deg] | "
            "fracture energy / G_f·A (bar area) | per path area | speed before branching / c_R | "
            "mean speed / c_R | first 0.3 mm: speed / c_R | first 0.3 mm: fracture energy / G_f·A | "
            "first 0.3 mm: tip off the notch plane [mm] | initiation [µs] | "
            "fragments |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for rule, rows in table.items():
        for r in rows:
            lines.append(f"| {rule} | {r['Lc_mm']:.4f} | {r['branched']} of {r['members']} | {fmt3(r['length_mm'])} | "
                         f"{fmt3(r['angle_deg'])} | {r['energy_per_bar_area']:.3f} | {r['energy_per_path_area']:.2f} | "
                         f"{fmt3(r['speed_before_branch'])} | {fmt3(r['mean_speed'])} | "
                         f"{fmt3(r['early_speed'])} | {fmt3(r['early_energy'])} | {fmt3(r['early_excursion_mm'])} | "
                         f"{fmt3(r['initiation_us'])} | {fmt3(r['fragments'], '.0f')} |")
    trends = [f"- {rule}: {trend(rows)}" for rule, rows in table.items()]
    ex = extrapolation_table(table)
    if ex:
        ex = ["", "Lc → 0: straight lines through the spacings' medians (least squares), [5 %, 95 %] over "
              f"{BOOTSTRAP_RESAMPLES} bootstrap resamples of each spacing's branched members.", ""] + ex
    text = "\n".join(lines + ex + [""] + trends)
    print("\n" + text)
    png = os.path.splitext(a.report)[0] + ".png"
    picture(png, table, a.out)
    mode = "--quick" if a.quick else ("--full" if a.full else "(default)")
    with open(a.report, "w") as f:
        f.write("# Zhang–Paulino case 1: resolution study (generated)\n\n"
                f"Written by `/usr/bin/python3 validation/zhang_paulino/resolution_study.py build/app/ldem {mode}"
                f"{' --rules ' + a.rules if a.rules else ''}`; the rules and what they hold fixed are described "
                "in the script's header and in `README.md` (\"Resolution\"). Medians over the members, "
                "[5 %, 95 %] numpy's interpolated percentiles (with 8 members or fewer: between the extreme "
                "members). Fracture energy: the ledger's fracture term over G_f times the broken bars' fracture "
                "area, and over G_f·Lc·(crack path length, branches included). Speeds: the crack front's tip speed "
                "(crack_tip.csv) over the lattice's Rayleigh speed. \"First 0.3 mm\": from initiation until the front's "
                "tip is 0.3 mm past the notch tip, before any member branches (at 0.1 mm that is 3 modules, and "
                "one coalescence of the front dominates the speed and energy there).\n\n"
                + text + f"\n\n![resolution study]({os.path.basename(png)})\n")
    print(f"\nreport: {a.report}\npicture: {png}")
    return status


if __name__ == "__main__":
    sys.exit(main())
