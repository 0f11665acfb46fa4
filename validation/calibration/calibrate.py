#!/usr/bin/python3
"""Calibrate the 2D bonded-disc micro parameters of ldem on virtual tests (issue 4 §4).

    /usr/bin/python3 validation/calibration/calibrate.py [--ldem build/app/ldem] [--out DIR]
        [--E 62e9] [--nu 0.25] [--bts 9e6] [--goal 0.02] [--maxfev 60]
    /usr/bin/python3 validation/calibration/calibrate.py check CASE.toml [--calibration FILE]

Virtual tests (templates in this folder, packing seeds fixed):
  uniaxial.toml   uniaxial tension of a 10 x 20 mm rectangle, frictionless grips:
                  E = dσ_y/dε_y, ν = −dε_x/dε_y (seed 003 eq. 6, plane stress), σ_y = F/(W t)
                  (eq. 8), ε_y = ΔH/H (eq. 9); uniaxial tensile strength = peak σ_y (reported).
  brazilian.toml  Brazilian disc D = 20 mm between platens: σ_t = 2 F_peak/(π D t).
Micro parameters found: bond Young's modulus E_b, bond radius factor λ, bond tensile strength
σ_b.  (The bond Poisson ratio only sets the twisting stiffness G J/L, which a 2D model has not:
it cannot be calibrated in 2D and stays at the template value.)  The bond fracture energy G_f,
density, friction and damping are fixed (stated in the JSON).

Start: the energy equivalence under a uniform (Voigt) strain, Qu's idea (seed 003 eqs. 24–32),
worked out for the 2D beam bond of constitutive/parallel_bond.hpp, equal radii r:
  k_n = 2 E_b R_b t/L, k_s = 12 E_b I/L³ = 8 E_b R_b³ t/L³, R_b = λ r, L = 2r  ⇒ k_s/k_n = λ²;
  isotropic 2D orientation averages ⟨n_i n_j n_k n_l⟩ = (δ_ij δ_kl + δ_ik δ_jl + δ_il δ_jk)/8 give
  Lamé λ_L = N_c L² (k_n − k_s)/(8 V), μ = N_c L² (k_n + k_s)/(8 V), V = A t (2D analogue of
  eq. 29); with plane stress and r² = φ A/(π N), Z = 2 N_c/N:
  ν = (1 − λ²)/(3 + λ²),  E = 2 Z φ E_b λ (1 + λ²)/(π (3 + λ²))
  ⇒ λ² = (1 − 3ν)/(1 + ν),  E_b = π E (3 + λ²)/(2 Z φ λ (1 + λ²)),
  and σ_b = σ_t E_b/E (the bond along the tension first reaches σ_b under the uniform strain).
Seed 003 (Fig. 12 discussion) warns that such Voigt estimates overpredict the stiffness of a
real packing; they are the optimiser's start, nothing more.

Optimiser, scipy Nelder–Mead in two stages: (1) 1D on ln λ for ν alone on the uniaxial test
(ν does not depend on E_b or σ_b), stopped below goal/2; (2) 3D on (ln E_b, ln λ, ln σ_b),
from E_b, σ_b rescaled to first order, objective Σ ((m_i − T_i)/T_i)², stopped
as soon as every relative error is below --goal (default 2%, under the 5% aim of the issue),
else at --maxfev evaluations.  Each evaluation runs the two tests at once (2 processes, one
thread each: the 2-core budget).
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import tomllib
import warnings

import numpy as np
from scipy.optimize import minimize

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
UNIAXIAL = os.path.join(HERE, "uniaxial.toml")
BRAZILIAN = os.path.join(HERE, "brazilian.toml")

# Loading rates: nominal strain rates of 10 /s (uniaxial) and 20 /s (Brazilian, closure / D).
# The uniaxial run ends at ε_y = 3 σ_t/E of the targets (past the tensile peak, which in these
# packings comes before σ_t/E); the Brazilian run at a closure of 12 D σ_t/E (case 07 peaks at
# a closure of about 3.5e-3 D).  A peak on the last recorded row is flagged and the run extended.
UNIAXIAL_RATE = 10.0
BRAZILIAN_RATE = 20.0
SOFTENING_RATIO = 2.0


def template_geometry():
    u = tomllib.load(open(UNIAXIAL, "rb"))["particles"]
    b = tomllib.load(open(BRAZILIAN, "rb"))["particles"]
    lo, hi = u["region"]["min"], u["region"]["max"]
    return {
        "uniaxial": {"W": hi[0] - lo[0], "H": hi[1] - lo[1], "t": u["thickness"],
                     "radius": u["radius"], "seed": u.get("seed", 1)},
        "brazilian": {"D": 2 * b["region"]["radius"], "t": b["thickness"],
                      "radius": b["radius"], "seed": b.get("seed", 1)},
    }


def ldem_info(ldem, case, sets=()):
    cmd = [ldem, "info", case] + [a for s in sets for a in ("--set", s)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    m = re.search(r"particles\s+(\d+) \((\d)D\), (\d+) unbonded, solid fraction ([0-9.]+)", out)
    n = re.search(r"bonds\s+(\d+) \(coordination ([0-9.]+)\)", out)
    if not (m and n):
        raise RuntimeError("cannot read the packing from `ldem info`:\n" + out)
    return {"particles": int(m.group(1)), "dimension": int(m.group(2)),
            "unbonded": int(m.group(3)), "solid_fraction": float(m.group(4)),
            "bonds": int(n.group(1)), "coordination": float(n.group(2))}


def packing_descriptors(ldem, case, sets=()):
    """The descriptors a calibration is tied to (seed 003: porosity, radius ratio, size ratio)."""
    spec = tomllib.load(open(case, "rb"))
    p = spec["particles"]
    for s in sets:  # only particles.* overrides matter here
        k, v = s.split("=", 1)
        if k.startswith("particles.") and k.count(".") == 1:
            p[k.split(".")[1]] = tomllib.loads("v=" + v)["v"]
    info = ldem_info(ldem, case, sets)
    r = p.get("radius")
    reg = p.get("region", {})
    if reg.get("kind") == "disc":
        size = 2 * reg["radius"]
    elif reg.get("kind") == "box":
        size = min(hi - lo for hi, lo in zip(reg["max"][:p.get("dimension", 3)],
                                             reg["min"][:p.get("dimension", 3)]))
    elif reg.get("kind") == "cylinder":
        size = min(2 * reg["radius"], reg["height"])
    else:
        size = None
    return {
        "dimension": info["dimension"], "particles": info["particles"],
        "solid_fraction": info["solid_fraction"], "porosity": 1 - info["solid_fraction"],
        "coordination": info["coordination"],
        "radius_min": r[0] if r else None, "radius_max": r[1] if r else None,
        "radius_ratio": r[1] / r[0] if r else None,
        "region": reg.get("kind"),
        "specimen_size_over_largest_radius": size / r[1] if (r and size) else None,
        "seed": p.get("seed", 1),
    }


def qu_start(target, desc):
    """Closed-form start (2D Voigt energy equivalence, see the module docstring)."""
    nu = target["nu"]
    if not nu < 1.0 / 3.0:
        raise ValueError("2D Voigt estimate needs ν < 1/3 (central bonds alone give 1/3)")
    lam = math.sqrt((1 - 3 * nu) / (1 + nu))
    z, phi = desc["coordination"], desc["solid_fraction"]
    eb = math.pi * target["E"] * (3 + lam ** 2) / (2 * z * phi * lam * (1 + lam ** 2))
    sb = target["bts"] * eb / target["E"]
    return {"young_modulus": eb, "radius_factor": lam, "tensile_strength": sb}


class VirtualLab:
    def __init__(self, ldem, outdir, target):
        self.ldem, self.outdir, self.target = ldem, outdir, target
        self.geom = template_geometry()
        self.runs = 0
        self.sim_seconds = 0.0
        self.history = []
        self.cache = {}

    def _cmd(self, case, out, sets):
        return [self.ldem, "run", case, "--out", out, "--quiet", "--no-plots", "--threads", "1"] + \
            [a for s in sets for a in ("--set", s)]

    def _bond_sets(self, p):
        # G_f is not a target: it is tied to σ_b and E_b so that the longest possible bond
        # (L = 2 R_max) has ε_r = SOFTENING_RATIO·ε_p (ε_r/ε_p = 2 G_f E_b/(σ_b² L),
        # parallel_bond.hpp); a fixed G_f would make strong, stiff trials snap back (refused).
        gf = SOFTENING_RATIO * p["tensile_strength"] ** 2 * 2 * self.geom["uniaxial"]["radius"][1] \
            / (2 * p["young_modulus"])
        return [f"particles.bond.fracture_energy={gf:.9g}",
                f"particles.bond.young_modulus={p['young_modulus']:.9g}",
                f"particles.bond.radius_factor={p['radius_factor']:.9g}",
                f"particles.bond.tensile_strength={p['tensile_strength']:.9g}"]

    def _launch(self, jobs, retry=True):
        try:
            self._launch_once(jobs)
        except RuntimeError as e:
            if not retry:
                raise
            # An explicit run that stops on a runaway energy balance is retried once at half the
            # automatic step (solver.safety 0.45 instead of 0.9).
            print(f"  (retrying at solver.safety=0.45: {str(e).splitlines()[-2][:100]})", flush=True)
            self._launch_once([(c, o, s + ["solver.safety=0.45"]) for c, o, s in jobs])

    def _launch_once(self, jobs):
        env = dict(os.environ, OMP_WAIT_POLICY="passive")
        t0 = time.time()
        procs = [subprocess.Popen(self._cmd(c, o, s), env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True) for c, o, s in jobs]
        for p, (c, o, s) in zip(procs, jobs):
            _, err = p.communicate()
            if p.returncode != 0:
                raise RuntimeError(f"ldem failed on {c} ({' '.join(s)}):\n{err}")
        self.runs += len(jobs)
        self.sim_seconds += time.time() - t0

    def uniaxial_sets(self, p, stretch=1.0):
        g = self.geom["uniaxial"]
        v = 0.5 * UNIAXIAL_RATE * g["H"]
        end = stretch * 3 * self.target["bts"] / self.target["E"] / UNIAXIAL_RATE + 2e-5
        return self._bond_sets(p) + [f"boundary[0].velocity={v:.9g}",
                                     f"boundary[1].velocity={-v:.9g}",
                                     f"solver.end_time={end:.9g}",
                                     f"output.energy_interval={end / 300:.9g}"]

    def brazilian_sets(self, p, stretch=1.0):
        g = self.geom["brazilian"]
        v = 0.5 * BRAZILIAN_RATE * g["D"]
        end = stretch * 12 * self.target["bts"] / self.target["E"] / BRAZILIAN_RATE + 2e-5
        return self._bond_sets(p) + [f"wall[0].velocity=[0.0, {-v:.9g}, 0.0]",
                                     f"wall[1].velocity=[0.0, {v:.9g}, 0.0]",
                                     f"solver.end_time={end:.9g}",
                                     f"output.energy_interval={end / 400:.9g}"]

    def analyse_uniaxial(self, d):
        g = self.geom["uniaxial"]
        r = np.genfromtxt(os.path.join(d, "reactions.csv"), delimiter=",", names=True)
        force = 0.5 * (r["y_max_y_force"] - r["y_min_y_force"])
        sig = force / (g["W"] * g["t"])                                       # eq. 8
        ey = (r["y_max_y_displacement"] - r["y_min_y_displacement"]) / g["H"]  # eq. 9
        ex = (r["x_max_ux"] - r["x_min_ux"]) / g["W"]
        ip = int(np.argmax(sig))
        peak = sig[ip]
        # Elastic part: the rising branch between 10% (past the start-up of the ramp) and 40%
        # of the peak stress (before bonds break in numbers); least-squares slopes (eq. 6).
        sel = np.arange(ip + 1)
        sel = sel[(sig[sel] >= 0.1 * peak) & (sig[sel] <= 0.4 * peak)]
        if len(sel) < 5:
            raise RuntimeError(f"uniaxial: only {len(sel)} rows in the elastic window")
        e_mod = np.polyfit(ey[sel], sig[sel], 1)[0]
        nu = -np.polyfit(ey[sel], ex[sel], 1)[0]
        return {"E": float(e_mod), "nu": float(nu), "uts": float(peak),
                "peak_on_last_row": ip >= len(sig) - 2, "window_rows": int(len(sel))}

    def analyse_brazilian(self, d):
        g = self.geom["brazilian"]
        r = np.genfromtxt(os.path.join(d, "reactions.csv"), delimiter=",", names=True)
        f = 0.5 * (r["wall_top_force"] + r["wall_bottom_force"])
        ip = int(np.argmax(f))
        return {"bts": float(2 * f[ip] / (math.pi * g["D"] * g["t"])), "peak_force": float(f[ip]),
                "peak_on_last_row": ip >= len(f) - 2}

    def evaluate(self, p):
        key = tuple(round(p[k], 12) for k in ("young_modulus", "radius_factor", "tensile_strength"))
        if key in self.cache:
            return self.cache[key]
        n = len(self.history)
        du = os.path.join(self.outdir, f"run{n:03d}_uniaxial")
        db = os.path.join(self.outdir, f"run{n:03d}_brazilian")
        stretch_u = stretch_b = 1.0
        jobs = [(UNIAXIAL, du, self.uniaxial_sets(p)), (BRAZILIAN, db, self.brazilian_sets(p))]
        while jobs:
            self._launch(jobs)
            u, b = self.analyse_uniaxial(du), self.analyse_brazilian(db)
            jobs = []
            if u["peak_on_last_row"]:
                stretch_u *= 2
                jobs.append((UNIAXIAL, du, self.uniaxial_sets(p, stretch_u)))
            if b["peak_on_last_row"]:
                stretch_b *= 2
                jobs.append((BRAZILIAN, db, self.brazilian_sets(p, stretch_b)))
        m = {"E": u["E"], "nu": u["nu"], "bts": b["bts"], "uts": u["uts"]}
        err = {k: (m[k] - self.target[k]) / self.target[k] for k in ("E", "nu", "bts")}
        rec = {"params": dict(p), "measured": m, "errors": err}
        self.history.append(rec)
        self.cache[key] = rec
        print(f"  run {n:3d}: E_b {p['young_modulus'] / 1e9:8.2f} GPa  λ {p['radius_factor']:.4f}"
              f"  σ_b {p['tensile_strength'] / 1e6:7.3f} MPa  →  E {m['E'] / 1e9:6.2f} GPa"
              f" ({err['E']:+.1%})  ν {m['nu']:.4f} ({err['nu']:+.1%})"
              f"  σ_t {m['bts'] / 1e6:6.3f} MPa ({err['bts']:+.1%})", flush=True)
        return rec


    def evaluate_uniaxial(self, p):
        key = ("u", round(p["radius_factor"], 12))
        if key in self.cache:
            return self.cache[key]
        n = len(self.history)
        du = os.path.join(self.outdir, f"run{n:03d}_uniaxial")
        self._launch([(UNIAXIAL, du, self.uniaxial_sets(p))])
        u = self.analyse_uniaxial(du)
        rec = {"params": dict(p), "measured": {"E": u["E"], "nu": u["nu"], "uts": u["uts"]},
               "errors": {"nu": (u["nu"] - self.target["nu"]) / self.target["nu"]}, "stage": 1}
        self.history.append(rec)
        self.cache[key] = rec
        print(f"  run {n:3d} (uniaxial only): λ {p['radius_factor']:.4f}  →  ν {u['nu']:.4f}"
              f" ({rec['errors']['nu']:+.1%})  E {u['E'] / 1e9:.2f} GPa", flush=True)
        return rec


class Reached(Exception):
    pass


def calibrate(args):
    target = {"E": args.E, "nu": args.nu, "bts": args.bts}
    os.makedirs(args.out, exist_ok=True)
    t0 = time.time()
    desc_u = packing_descriptors(args.ldem, UNIAXIAL)
    desc_b = packing_descriptors(args.ldem, BRAZILIAN)
    start = qu_start(target, desc_u)
    print(f"targets: E {args.E / 1e9:g} GPa, ν {args.nu:g}, Brazilian σ_t {args.bts / 1e6:g} MPa")
    print(f"closed-form start (2D Voigt energy equivalence on the uniaxial packing, Z "
          f"{desc_u['coordination']:.3f}, φ {desc_u['solid_fraction']:.4f}): E_b "
          f"{start['young_modulus'] / 1e9:.2f} GPa, λ {start['radius_factor']:.4f}, σ_b "
          f"{start['tensile_strength'] / 1e6:.3f} MPa")
    lab = VirtualLab(args.ldem, args.out, target)

    def to_p(x):
        return {"young_modulus": math.exp(x[0]), "radius_factor": x[1],
                "tensile_strength": math.exp(x[2])}

    best = {"f": math.inf}

    def objective(x):
        if not 0.05 <= x[1] <= 1.5:  # λ outside the admissible range of the beam bond
            return 1e3 + (x[1] - 0.5) ** 2
        rec = lab.evaluate(to_p(x))
        f = sum(e * e for e in rec["errors"].values())
        if f < best["f"]:
            best.update(f=f, rec=rec)
        if max(abs(e) for e in rec["errors"].values()) < args.goal:
            raise Reached()
        return f

    # Stage 1 (ν): ν is dimensionless and every bond stiffness scales with E_b, so ν depends on
    # λ alone (and not on σ_b in the elastic window): 1D Nelder–Mead on ln λ, uniaxial test only.
    first = lab.evaluate(start)
    nu_goal = 0.5 * args.goal

    def nu_objective(y):
        p = dict(start, radius_factor=math.exp(y[0]))
        e = lab.evaluate_uniaxial(p)["errors"]["nu"]
        if abs(e) < nu_goal:
            raise Reached(p)
        return e * e
    lam = start["radius_factor"]
    try:
        r = minimize(nu_objective, [math.log(lam * 1.5)], method="Nelder-Mead",
                     options={"initial_simplex": [[math.log(lam * 1.5)], [math.log(lam * 2.0)]],
                              "maxfev": 15, "xatol": 1e-3})
        lam = math.exp(r.x[0])
    except Reached as hit:
        lam = hit.args[0]["radius_factor"]
    # Stage 2 (all three targets): 3D Nelder–Mead on (ln E_b, ln λ, ln σ_b) on both tests, from
    # E_b and σ_b rescaled to first order (E ∝ E_b and σ_t ∝ σ_b) at the stage-1 λ.
    lastu = [h for h in lab.history if h.get("stage") == 1][-1]
    eb = start["young_modulus"] * args.E / lastu["measured"]["E"]
    sb = start["tensile_strength"] * eb / start["young_modulus"]
    mid = lab.evaluate({"young_modulus": eb, "radius_factor": lam, "tensile_strength": sb})
    eb /= 1 + mid["errors"]["E"]
    sb /= 1 + mid["errors"]["bts"]
    x0 = np.array([math.log(eb), math.log(lam), math.log(sb)])
    step = math.log(1.1)
    simplex = np.array([x0, x0 + [step, 0, 0], x0 + [0, step / 2, 0], x0 + [0, 0, step]])

    def to_p(x):
        return {"young_modulus": math.exp(x[0]), "radius_factor": math.exp(x[1]),
                "tensile_strength": math.exp(x[2])}

    best = {"f": math.inf}

    def objective(x):
        rec = lab.evaluate(to_p(x))
        f = sum(e * e for e in rec["errors"].values())
        if f < best["f"]:
            best.update(f=f, rec=rec)
        if max(abs(e) for e in rec["errors"].values()) < args.goal:
            raise Reached()
        return f

    status = "max evaluations reached"
    try:
        minimize(objective, x0, method="Nelder-Mead",
                 options={"initial_simplex": simplex, "maxfev": args.maxfev, "xatol": 1e-4,
                          "fatol": 1e-6})
    except Reached:
        status = f"every error below the goal {args.goal:.0%}"
    wall = time.time() - t0
    rec = best["rec"]
    result = {
        "targets": target,
        "micro_parameters": rec["params"],
        "fixed": {k: v for k, v in tomllib.load(open(UNIAXIAL, "rb"))["particles"]["bond"].items()
                  if k not in rec["params"]} | {
            "density": tomllib.load(open(UNIAXIAL, "rb"))["particles"]["density"],
            "contact": tomllib.load(open(UNIAXIAL, "rb"))["particles"]["contact"],
            "damping": tomllib.load(open(UNIAXIAL, "rb"))["solver"]["damping"],
            "fracture_energy": "SOFTENING_RATIO * sigma_b^2 * 2 R_max / (2 E_b)",
            "softening_ratio_longest_bond": SOFTENING_RATIO,
            "uniaxial_strain_rate": UNIAXIAL_RATE, "brazilian_closure_rate": BRAZILIAN_RATE},
        "closed_form_start": start,
        "closed_form_start_measured": first["measured"],
        "achieved": rec["measured"],
        "relative_errors": rec["errors"],
        "status": status,
        "simulations": lab.runs,
        "evaluations": len(lab.history),
        "stage1_uniaxial_only_evaluations": sum(1 for h in lab.history if h.get("stage") == 1),
        "wall_seconds": wall,
        "simulation_wall_seconds": lab.sim_seconds,
        "packing": {"uniaxial": desc_u, "brazilian": desc_b},
        "tests": {"uniaxial": os.path.relpath(UNIAXIAL, ROOT),
                  "brazilian": os.path.relpath(BRAZILIAN, ROOT)},
        "history": lab.history,
    }
    path = args.json or os.path.join(args.out, "calibration.json")
    json.dump(result, open(path, "w"), indent=1)
    print(f"\n{status}; {len(lab.history)} evaluations, {lab.runs} simulations, "
          f"{wall:.0f} s wall ({lab.sim_seconds:.0f} s in ldem)")
    p = rec["params"]
    print(f"micro parameters: E_b {p['young_modulus'] / 1e9:.3f} GPa, λ {p['radius_factor']:.4f},"
          f" σ_b {p['tensile_strength'] / 1e6:.3f} MPa  (G_f = {SOFTENING_RATIO:g} σ_b² 2R_max/(2 E_b)"
          f" = {SOFTENING_RATIO * p['tensile_strength'] ** 2 * 2 * lab.geom['uniaxial']['radius'][1] / (2 * p['young_modulus']):.3g} J/m²)")
    print("| target | value | achieved | error |")
    print("|---|---|---|---|")
    for k, name, s in (("E", "E [GPa]", 1e-9), ("nu", "ν", 1), ("bts", "Brazilian σ_t [MPa]", 1e-6)):
        print(f"| {name} | {target[k] * s:g} | {rec['measured'][k] * s:.4g} | {rec['errors'][k]:+.2%} |")
    print(f"(uniaxial tensile strength, not a target: {rec['measured']['uts'] / 1e6:.3f} MPa)")
    print(f"calibration: {path}")
    return result


# --- The caveat of seed 003: a calibration belongs to its packing ---------------------------
# Tolerances: the radius ratio and the size ratio are inputs (a change is a different packing:
# 1% covers print rounding); solid fraction and coordination are outputs of the generator,
# compared with a tolerance of 3 standard deviations of their seed-to-seed scatter on the
# calibration specimen, measured by `calibrate.py scatter` and stored in the JSON (fallback:
# 0.01 in φ and 0.1 in Z when no scatter was measured).
def check_packing(case, calibration, ldem, sets=(), test="uniaxial"):
    cal = json.load(open(calibration))
    ref = cal["packing"][test]
    got = packing_descriptors(ldem, case, sets)
    sc = cal.get("seed_scatter", {})
    tol = {"solid_fraction": 3 * sc["solid_fraction_std"] if "solid_fraction_std" in sc else 0.01,
           "coordination": 3 * sc["coordination_std"] if "coordination_std" in sc else 0.1}
    msgs = []
    if got["dimension"] != ref["dimension"]:
        msgs.append(f"dimension {got['dimension']} vs {ref['dimension']} of the calibration")
    for k in ("radius_ratio", "specimen_size_over_largest_radius"):
        if got[k] is None or ref[k] is None:
            msgs.append(f"{k} unknown (packing from a file?): cannot check")
        elif abs(got[k] / ref[k] - 1) > 0.01:
            msgs.append(f"{k} {got[k]:.4g} vs {ref[k]:.4g} of the calibration")
    for k in ("solid_fraction", "coordination"):
        if abs(got[k] - ref[k]) > tol[k]:
            msgs.append(f"{k} {got[k]:.4g} vs {ref[k]:.4g} of the calibration (tolerance {tol[k]:.3g})")
    for m in msgs:
        warnings.warn(f"{case}: packing differs from calibration {calibration}: {m}", stacklevel=2)
    return msgs


def seed_scatter(args):
    """Solid fraction and coordination of the uniaxial specimen over packing seeds (ldem info)."""
    phi, z = [], []
    for s in range(1, args.seeds + 1):
        d = ldem_info(args.ldem, UNIAXIAL, [f"particles.seed={s}"])
        phi.append(d["solid_fraction"])
        z.append(d["coordination"])
    out = {"seeds": args.seeds, "solid_fraction_mean": float(np.mean(phi)),
           "solid_fraction_std": float(np.std(phi, ddof=1)), "coordination_mean": float(np.mean(z)),
           "coordination_std": float(np.std(z, ddof=1))}
    print(json.dumps(out, indent=1))
    if args.calibration:
        cal = json.load(open(args.calibration))
        cal["seed_scatter"] = out
        json.dump(cal, open(args.calibration, "w"), indent=1)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", nargs="?", default="calibrate", choices=["calibrate", "check", "scatter"])
    ap.add_argument("case", nargs="?")
    ap.add_argument("--ldem", default=os.path.join(ROOT, "build", "app", "ldem"))
    ap.add_argument("--out", default=os.path.join(tempfile.gettempdir(), "ldem_calibration"))
    ap.add_argument("--json", default=None, help="where to write the calibration (default OUT/calibration.json)")
    ap.add_argument("--calibration", default=os.path.join(HERE, "calibration.json"))
    ap.add_argument("--test", default="uniaxial", choices=["uniaxial", "brazilian"])
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--E", type=float, default=62e9)
    ap.add_argument("--nu", type=float, default=0.25)
    ap.add_argument("--bts", type=float, default=9e6)
    ap.add_argument("--goal", type=float, default=0.02)
    ap.add_argument("--maxfev", type=int, default=60)
    ap.add_argument("--seeds", type=int, default=8)
    args = ap.parse_args()
    if args.command == "calibrate":
        calibrate(args)
    elif args.command == "scatter":
        seed_scatter(args)
    else:
        if not args.case:
            sys.exit("check needs a CASE.toml")
        msgs = check_packing(args.case, args.calibration, args.ldem, args.sets, args.test)
        print("packing matches the calibration" if not msgs else f"{len(msgs)} difference(s)")
        sys.exit(1 if msgs else 0)


if __name__ == "__main__":
    main()
