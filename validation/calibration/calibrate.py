#!/usr/bin/python3
"""Calibrate the bonded-particle micro parameters of ldem on virtual tests.

    /usr/bin/python3 validation/calibration/calibrate.py [--ldem build/app/ldem] [--out DIR]
        [--E 62e9] [--nu 0.25] [--bts 9e6] [--ucs 0] [--friction-angle 45]
        [--elastic uniaxial|compression] [--goal 0.02] [--maxfev 60] [--json FILE] [--source TEXT]
        [--dimension 2|3]
    /usr/bin/python3 validation/calibration/calibrate.py check CASE.toml [--calibration FILE]
        [--test uniaxial|brazilian|compression]
    /usr/bin/python3 validation/calibration/calibrate.py verify --calibration FILE [--tolerance 0.05]

--dimension 3 uses the 3D virtual tests uniaxial_3d.toml, compression_3d.toml, brazilian_3d.toml
(bonded spheres; README "3D"): the same stages, the 3D Voigt start (qu_start_3d), grip speeds
of 0.1 m/s (RATES), platens placed at the packing (platens_at_contact) and the Brazilian failure
load at the first peak (first_peak).  The 2D text below is the 2D route.

Virtual tests (templates in this folder, packing seeds fixed):
  uniaxial.toml     uniaxial tension of a 10 x 20 mm rectangle, frictionless grips:
                    E = dσ_y/dε_y, ν = −dε_x/dε_y (Liu et al. 2023 eq. 6, plane stress), σ_y = F/(W t)
                    (eq. 8), ε_y = ΔH/H (eq. 9); uniaxial tensile strength = peak σ_y (reported).
  compression.toml  the same specimen between two platens: E, ν as above, UCS = peak σ_y.
  brazilian.toml    Brazilian disc D = 20 mm between platens: σ_t = 2 F_peak/(π D t).
Micro parameters found: bond Young's modulus E_b, bond radius factor λ, bond tensile strength
σ_b, bond cohesion c (Mohr–Coulomb shear limit, with a UCS target; the friction angle φ_b is
fixed, --friction-angle).  (The bond Poisson ratio only sets the twisting stiffness G J/L, which
a 2D model has not: it cannot be calibrated in 2D and stays at the template value.)  The bond
fracture energy G_f, density, friction and damping are fixed (stated in the JSON).

Start: the energy equivalence under a uniform (Voigt) strain, Qu's idea (Liu et al. 2023 eqs. 24–32),
worked out for the 2D beam bond of constitutive/parallel_bond.hpp, equal radii r:
  k_n = 2 E_b R_b t/L, k_s = 12 E_b I/L³ = 8 E_b R_b³ t/L³, R_b = λ r, L = 2r  ⇒ k_s/k_n = λ²;
  isotropic 2D orientation averages ⟨n_i n_j n_k n_l⟩ = (δ_ij δ_kl + δ_ik δ_jl + δ_il δ_jk)/8 give
  Lamé λ_L = N_c L² (k_n − k_s)/(8 V), μ = N_c L² (k_n + k_s)/(8 V), V = A t (2D analogue of
  eq. 29); with plane stress and r² = φ A/(π N), Z = 2 N_c/N:
  ν = (1 − λ²)/(3 + λ²),  E = 2 Z φ E_b λ (1 + λ²)/(π (3 + λ²))
  ⇒ λ² = (1 − 3ν)/(1 + ν),  E_b = π E (3 + λ²)/(2 Z φ λ (1 + λ²)),
  σ_b = σ_t E_b/E (the bond along the tension first reaches σ_b under the uniform strain), and
  c = UCS/0.75 (measured on compression.toml, README).
Liu et al. (2023) (Fig. 12 discussion) warns that such Voigt estimates overpredict the stiffness of a
real packing; they are the optimiser's start, nothing more.

Optimiser (README "Optimiser"): (1) ν(λ) = ν_T by Brent's method on ln λ, on unbreakable bonds
(ν depends on λ alone); (2) E_b, σ_b, c × E_T/E (exact scaling of the law); (3) scipy
Nelder–Mead on the logs of the strength parameters for σ_t and/or the UCS, stopped as soon as
their errors are below --goal (default 2%, under the 5% aim of the issue), else at --maxfev;
then every test at the chosen point.  Two simulations at once, one thread each (2 cores).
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
from scipy.optimize import brentq, minimize

from ldemloop.ldemrun import first_peak, platens_at_contact

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
UNIAXIAL = os.path.join(HERE, "uniaxial.toml")
BRAZILIAN = os.path.join(HERE, "brazilian.toml")
COMPRESSION = os.path.join(HERE, "compression.toml")
# The virtual tests per dimension (--dimension): 2D bonded discs, 3D bonded spheres (*_3d.toml).
TEMPLATES = {2: {"uniaxial": UNIAXIAL, "brazilian": BRAZILIAN, "compression": COMPRESSION},
             3: {t: os.path.join(HERE, f"{t}_3d.toml")
                 for t in ("uniaxial", "brazilian", "compression")}}

# Loading rates: nominal strain rates of 10 /s (uniaxial) and 20 /s (Brazilian, closure / D).
# The uniaxial run ends at ε_y = 3 σ_t/E of the targets (past the tensile peak, which in these
# packings comes before σ_t/E); the Brazilian run at a closure of 12 D σ_t/E (case 07 peaks at
# a closure of about 3.5e-3 D).  A peak on the last recorded row is flagged and the run extended.
UNIAXIAL_RATE = 10.0
COMPRESSION_RATE = 10.0
BRAZILIAN_RATE = 20.0
# 3D: the prisms are 60 mm long, three times the 2D ones, so at 10 /s a stress wave crosses them
# only a few times before the peak, and the start-up transient entered the 10–40% window (at
# E_b 1837 GPa, λ 0.484: E 70.8 GPa from the window against 72.6 GPa tangent in the steady part,
# and the softer stage-1 runs were further off, so stage 2's scaling missed E by +22%).  The 3D
# tests keep the 2D grip speed (0.1 m/s per end): 10/3 /s.  The 3D disc is the 2D disc's size
# (D = 20 mm): 20 /s as in 2D.
RATES = {2: {"uniaxial": UNIAXIAL_RATE, "compression": COMPRESSION_RATE, "brazilian": BRAZILIAN_RATE},
         3: {"uniaxial": UNIAXIAL_RATE / 3, "compression": COMPRESSION_RATE / 3,
             "brazilian": BRAZILIAN_RATE}}
SOFTENING_RATIO = 2.0
STAGE1_STRENGTH = 1000.0


def template_geometry(dimension=2):
    """Sizes of the virtual tests.  The loaded section of the prisms is W·t in 2D (t the disc
    thickness) and W·T in 3D (T the z extent of the box); the 3D Brazilian disc is a cylinder
    with its axis along z, t its height."""
    cases = TEMPLATES[dimension]
    u = tomllib.load(open(cases["uniaxial"], "rb"))["particles"]
    b = tomllib.load(open(cases["brazilian"], "rb"))["particles"]
    c = tomllib.load(open(cases["compression"], "rb"))["particles"]

    def prism(q):
        lo, hi = q["region"]["min"], q["region"]["max"]
        t = q["thickness"] if dimension == 2 else hi[2] - lo[2]
        return {"W": hi[0] - lo[0], "H": hi[1] - lo[1], "t": t}
    disc_t = b["thickness"] if dimension == 2 else b["region"]["height"]
    return {
        "uniaxial": prism(u) | {"radius": u["radius"], "seed": u.get("seed", 1)},
        "compression": prism(c),
        "brazilian": {"D": 2 * b["region"]["radius"], "t": disc_t,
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
    """The descriptors a calibration is tied to (Liu et al. (2023): porosity, radius ratio, size ratio)."""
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
    """Closed-form start (Voigt energy equivalence, see the module docstring; 3D below)."""
    if desc["dimension"] == 3:
        return qu_start_3d(target, desc)
    nu = target["nu"]
    if not nu < 1.0 / 3.0:
        raise ValueError("2D Voigt estimate needs ν < 1/3 (central bonds alone give 1/3)")
    lam = math.sqrt((1 - 3 * nu) / (1 + nu))
    z, phi = desc["coordination"], desc["solid_fraction"]
    eb = math.pi * target["E"] * (3 + lam ** 2) / (2 * z * phi * lam * (1 + lam ** 2))
    sb = target["bts"] * eb / target["E"]
    return {"young_modulus": eb, "radius_factor": lam, "tensile_strength": sb}


def qu_start_3d(target, desc):
    """3D Voigt start for the sphere beam bond (Liu et al. 2023 eqs. 24–32, Qu's uniform-strain energy
    equivalence, with the bond's own springs).  Equal radii r, L = 2r, R_b = λr:
      k_n = E_b π R_b²/L = π E_b λ² r/2,  k_s = 12 E_b I/L³ = 3π E_b λ⁴ r/8  ⇒  β = k_s/k_n = 3λ²/4;
    isotropic 3D averages ⟨n_i n_j n_k n_l⟩ = (δδ + δδ + δδ)/15 give, with A = N_c L²/V =
    3 Z φ/(2π r) (N_c = Z N/2 bonds, V = N (4/3)π r³/φ),
      Lamé λ_L = A (k_n − k_s)/15,  μ = A (2k_n + 3k_s)/30,
      ν = (1 − β)/(4 + β),  E = A k_n (2 + 3β)/(3 (4 + β)) = Z φ E_b λ² (2 + 3β)/(4 (4 + β)).
    The Voigt ν is at most 1/4 (β = 0: central springs alone), so ν_T = 0.25 would need λ = 0.
    Real packings are softer in shear than Voigt and give a larger ν (the 2D start missed ν by
    +44…+58%, README), so the start takes the Voigt λ of ν_T/1.5; stage 1 finds the real λ."""
    nu = min(target["nu"], 0.25) / 1.5
    beta = (1 - 4 * nu) / (1 + nu)
    lam = math.sqrt(4 * beta / 3)
    z, phi = desc["coordination"], desc["solid_fraction"]
    eb = 4 * target["E"] * (4 + beta) / (z * phi * lam ** 2 * (2 + 3 * beta))
    sb = target["bts"] * eb / target["E"]
    return {"young_modulus": eb, "radius_factor": lam, "tensile_strength": sb}


def elastic_branch(sig, axial, lateral, test):
    """Peak and elastic slopes of a virtual test's curve (Liu et al. 2023 eq. 6): the rising branch between 10 %
    (past the start-up of the loading ramp) and 40 % of the peak stress (before bonds break in numbers),
    least-squares slopes of stress and of lateral strain against axial strain.
    Returns (peak row, peak stress, E, dε_lateral/dε_axial, rows in the window)."""
    ip = int(np.argmax(sig))
    peak = sig[ip]
    sel = np.arange(ip + 1)
    sel = sel[(sig[sel] >= 0.1 * peak) & (sig[sel] <= 0.4 * peak)]
    if len(sel) < 5:
        raise RuntimeError(f"{test}: only {len(sel)} rows in the elastic window")
    return (ip, float(peak), float(np.polyfit(axial[sel], sig[sel], 1)[0]),
            float(np.polyfit(axial[sel], lateral[sel], 1)[0]), int(len(sel)))


class VirtualLab:
    def __init__(self, ldem, outdir, target, dimension=2):
        self.ldem, self.outdir, self.target = ldem, outdir, target
        self.dimension = dimension
        self.geom = template_geometry(dimension)
        cases = TEMPLATES[dimension]
        self.TESTS = {"uniaxial": (cases["uniaxial"], "uniaxial_sets", "analyse_uniaxial"),
                      "brazilian": (cases["brazilian"], "brazilian_sets", "analyse_brazilian"),
                      "compression": (cases["compression"], "compression_sets",
                                      "analyse_compression")}
        # 3D: the platens start at the packing (platens_at_contact); the packing does not
        # depend on the bond parameters, so once per test.  2D cases keep their own positions.
        self.platens = {}
        if dimension == 3:
            os.makedirs(outdir, exist_ok=True)
            for t in ("brazilian", "compression"):
                self.platens[t] = platens_at_contact(ldem, cases[t], outdir)
        self.runs = 0
        self.sim_seconds = 0.0
        self.history = []
        self.cache = {}
        self.stretch0 = 1.0
        self.extend = True

    def _cmd(self, case, out, sets):
        return [self.ldem, "run", case, "--out", out, "--quiet", "--no-plots", "--threads", "1"] + \
            [a for s in sets for a in ("--set", s)]

    def _bond_sets(self, p):
        # G_f is not a target: it is tied to σ_b and E_b so that the longest possible bond
        # (L = 2 R_max) has ε_r = SOFTENING_RATIO·ε_p (ε_r/ε_p = 2 G_f E_b/(σ_b² L),
        # parallel_bond.hpp); a fixed G_f would make strong, stiff trials snap back (refused).
        gf = SOFTENING_RATIO * p["tensile_strength"] ** 2 * 2 * self.geom["uniaxial"]["radius"][1] \
            / (2 * p["young_modulus"])
        extra = [f"particles.bond.{k}={p[k]:.9g}" for k in ("cohesion", "friction_angle") if k in p]
        return extra + [f"particles.bond.fracture_energy={gf:.9g}",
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

    def tension_scale(self):
        # The tensile strength that sets the run length: the target, else UCS/4 (a run whose
        # peak lands on its last row is doubled, evaluate()).
        return self.target.get("bts") or self.target["ucs"] / 4

    def uniaxial_sets(self, p, stretch=1.0):
        g = self.geom["uniaxial"]
        rate = RATES[self.dimension]["uniaxial"]
        v = 0.5 * rate * g["H"]
        end = stretch * 3 * self.tension_scale() / self.target["E"] / rate + 2e-5
        return self._bond_sets(p) + [f"boundary[0].velocity={v:.9g}",
                                     f"boundary[1].velocity={-v:.9g}",
                                     f"solver.end_time={end:.9g}",
                                     f"output.energy_interval={end / 300:.9g}"]

    def brazilian_sets(self, p, stretch=1.0):
        g = self.geom["brazilian"]
        rate = RATES[self.dimension]["brazilian"]
        v = 0.5 * rate * g["D"]
        end = stretch * 12 * self.tension_scale() / self.target["E"] / rate + 2e-5
        return self._bond_sets(p) + [f"wall[0].velocity=[0.0, {-v:.9g}, 0.0]",
                                     f"wall[1].velocity=[0.0, {v:.9g}, 0.0]",
                                     f"solver.end_time={end:.9g}",
                                     f"output.energy_interval={end / 400:.9g}"] + \
            self.platens.get("brazilian", [])

    def lateral_strain(self, r, g):
        """ε_x from the x probes (2D); in 3D the mean of ε_x and ε_z (the prism is W × W)."""
        ex = (r["x_max_ux"] - r["x_min_ux"]) / g["W"]
        if self.dimension == 3:
            ex = 0.5 * (ex + (r["z_max_uz"] - r["z_min_uz"]) / g["t"])
        return ex

    def analyse_uniaxial(self, d):
        g = self.geom["uniaxial"]
        r = np.genfromtxt(os.path.join(d, "reactions.csv"), delimiter=",", names=True)
        force = 0.5 * (r["y_max_y_force"] - r["y_min_y_force"])
        sig = force / (g["W"] * g["t"])                                       # eq. 8
        ey = (r["y_max_y_displacement"] - r["y_min_y_displacement"]) / g["H"]  # eq. 9
        ex = self.lateral_strain(r, g)
        ip, peak, e_mod, lateral, rows = elastic_branch(sig, ey, ex, "uniaxial")
        return {"E": e_mod, "nu": -lateral, "uts": peak,
                "peak_on_last_row": ip >= len(sig) - 2, "window_rows": rows}

    def analyse_brazilian(self, d):
        g = self.geom["brazilian"]
        r = np.genfromtxt(os.path.join(d, "reactions.csv"), delimiter=",", names=True)
        f = 0.5 * (r["wall_top_force"] + r["wall_bottom_force"])
        # 2D: the maximum (a single peak); 3D: the first peak, the splitting (first_peak).
        ip = first_peak(f) if self.dimension == 3 else int(np.argmax(f))
        return {"bts": float(2 * f[ip] / (math.pi * g["D"] * g["t"])), "peak_force": float(f[ip]),
                "peak_on_last_row": ip >= len(f) - 2}

    def compression_sets(self, p, stretch=1.0):
        g = self.geom["compression"]
        rate = RATES[self.dimension]["compression"]
        v = 0.5 * rate * g["H"]
        # End at ε_y = 4 UCS/E of the targets (or 4·10 σ_t/E without a UCS target): past the
        # peak, which comes near UCS/E; a peak on the last row doubles the run (evaluate).
        sc = self.target.get("ucs") or 10 * self.target["bts"]
        end = stretch * 4 * sc / self.target["E"] / rate + 2e-5
        return self._bond_sets(p) + [f"wall[0].velocity=[0.0, {-v:.9g}, 0.0]",
                                     f"wall[1].velocity=[0.0, {v:.9g}, 0.0]",
                                     f"solver.end_time={end:.9g}",
                                     f"output.energy_interval={end / 400:.9g}"] + \
            self.platens.get("compression", [])

    def analyse_compression(self, d):
        g = self.geom["compression"]
        r = np.genfromtxt(os.path.join(d, "reactions.csv"), delimiter=",", names=True)
        sig = 0.5 * (r["wall_top_force"] + r["wall_bottom_force"]) / (g["W"] * g["t"])  # eq. 8
        # A wall's displacement is its travel along its inward normal: closure = sum (eq. 9).
        ey = (r["wall_top_displacement"] + r["wall_bottom_displacement"]) / g["H"]
        ex = self.lateral_strain(r, g)
        # compressive stress and closure both counted positive here, so ν = +Δε_x/Δε_y
        ip, peak, e_mod, lateral, _ = elastic_branch(sig, ey, ex, "compression")
        return {"E": e_mod, "nu": lateral, "ucs": peak,
                "strain_at_peak": float(ey[ip]), "peak_on_last_row": ip >= len(sig) - 2}

    def run_tests(self, p, tests):
        """Run the given virtual tests at the micro parameters p (at most 2 at once: 2 cores)."""
        key = tuple(round(p[k], 12) for k in PARAMS if k in p)
        out, todo = {}, []
        for t in tests:
            if (t, key) in self.cache:
                out[t] = self.cache[(t, key)]
            else:
                todo.append(t)
        n = len(self.history)
        for i in range(0, len(todo), 2):
            batch = todo[i:i + 2]
            stretch = {t: self.stretch0 for t in batch}
            dirs = {t: os.path.join(self.outdir, f"run{n:03d}_{t}") for t in batch}
            jobs = [(self.TESTS[t][0], dirs[t], getattr(self, self.TESTS[t][1])(p, stretch[t]))
                    for t in batch]
            while jobs:
                self._launch(jobs)
                jobs = []
                for t in batch:
                    res = getattr(self, self.TESTS[t][2])(dirs[t])
                    if self.extend and res["peak_on_last_row"] and stretch[t] < 8 * self.stretch0:
                        stretch[t] *= 2
                        jobs.append((self.TESTS[t][0], dirs[t],
                                     getattr(self, self.TESTS[t][1])(p, stretch[t])))
                    out[t] = res
                    self.cache[(t, key)] = res
                batch = [t for t in batch if any(j[1] == dirs[t] for j in jobs)]
        return out

    def evaluate(self, p, tests=None, stage=None):
        """Measured macro properties and relative errors on the targets the tests measure.
        E and ν come from the elastic test (self.elastic), σ_t from the Brazilian, the UCS from
        the compression test; the other test's E, ν and the tension peak are reported too."""
        tests = tests or self.all_tests
        res = self.run_tests(p, tests)
        m = {}
        for t, r in res.items():
            for k, v in r.items():
                if k in ("E", "nu") and t != self.elastic:
                    m[f"{k}_{t}"] = v
                elif k in ("E", "nu", "bts", "ucs", "uts", "strain_at_peak"):
                    m[k] = v
        err = {k: (m[k] - self.target[k]) / self.target[k] for k in self.target if k in m}
        rec = {"params": dict(p), "tests": list(tests), "measured": m, "errors": err}
        if stage is not None:
            rec["stage"] = stage
        self.history.append(rec)
        n = len(self.history) - 1
        txt = "  ".join(f"{k} {m[k] * SCALE[k][0]:.4g}{SCALE[k][1]} ({err[k]:+.1%})" for k in err)
        print(f"  eval {n:3d} [{'+'.join(tests)}]: E_b {p['young_modulus'] / 1e9:.2f} GPa"
              f"  λ {p['radius_factor']:.4f}  σ_b {p['tensile_strength'] / 1e6:.2f} MPa"
              + (f"  c {p['cohesion'] / 1e6:.2f} MPa" if "cohesion" in p else "")
              + f"  →  {txt}", flush=True)
        return rec


PARAMS = ("young_modulus", "radius_factor", "tensile_strength", "cohesion", "friction_angle")
SCALE = {"E": (1e-9, " GPa"), "nu": (1, ""), "bts": (1e-6, " MPa"), "ucs": (1e-6, " MPa")}


class Reached(Exception):
    pass


def nelder_mead(fun, x0, steps, maxfev, goal_reached):
    """scipy Nelder–Mead from an axis-aligned simplex; stops as soon as goal_reached(x) holds."""
    x0 = np.asarray(x0, float)
    simplex = np.array([x0] + [x0 + s * np.eye(len(x0))[i] for i, s in enumerate(steps)])
    hit = {}

    def f(x):
        v, ok = fun(x)
        if ok:
            hit["x"] = np.array(x)
            raise Reached()
        return v
    try:
        r = minimize(f, x0, method="Nelder-Mead",
                     options={"initial_simplex": simplex, "maxfev": maxfev, "xatol": 1e-4,
                              "fatol": 1e-6})
        return r.x, False
    except Reached:
        return hit["x"], True


def calibrate(args):
    target = {"E": args.E, "nu": args.nu}
    if args.bts > 0:
        target["bts"] = args.bts
    if args.ucs > 0:
        target["ucs"] = args.ucs
    os.makedirs(args.out, exist_ok=True)
    t0 = time.time()
    with_ucs = "ucs" in target
    elastic = args.elastic or ("compression" if with_ucs else "uniaxial")
    cases = TEMPLATES[args.dimension]
    desc = {t: packing_descriptors(args.ldem, c) for t, c in cases.items()}
    start = qu_start(dict(target, bts=target.get("bts", 1.0)), desc[elastic])
    if with_ucs:
        # Start for c: the compression test of this packing gave UCS ≈ 0.75 c at σ_b = 38 MPa,
        # 45° (c = 20, 40, 80 MPa → UCS 14.9, 28.8, 61.7 MPa; README): c = UCS/0.75.
        start["cohesion"] = target["ucs"] / 0.75
        start["friction_angle"] = args.friction_angle
        if "bts" not in target:
            # No tensile target: σ_b is tied to c at the apex of the bond's Mohr–Coulomb line
            # τ = c + σ tan φ_b (τ = 0 at the tension σ_b = c/tan φ_b): one strength parameter,
            # as in Oladele et al.'s beam law (C_b and θ only, Table 1).
            start["tensile_strength"] = start["cohesion"] / math.tan(math.radians(args.friction_angle))
    print("targets: " + ", ".join(f"{k} {v * SCALE[k][0]:g}{SCALE[k][1]}" for k, v in target.items())
          + f"  (E, ν from the {elastic} test)")
    print(f"closed-form start ({args.dimension}D Voigt energy equivalence on the {elastic} packing, Z "
          f"{desc[elastic]['coordination']:.3f}, φ {desc[elastic]['solid_fraction']:.4f}): E_b "
          f"{start['young_modulus'] / 1e9:.2f} GPa, λ {start['radius_factor']:.4f}, σ_b "
          f"{start['tensile_strength'] / 1e6:.3f} MPa"
          + (f", c {start['cohesion'] / 1e6:.2f} MPa (UCS/0.75)" if with_ucs else ""))
    lab = VirtualLab(args.ldem, args.out, target, args.dimension)
    lab.elastic = elastic
    lab.all_tests = [elastic] + (["brazilian"] if "bts" in target else []) + \
        (["compression"] if with_ucs and elastic != "compression" else [])
    if elastic != "uniaxial":
        lab.all_tests.append("uniaxial")  # the tension peak and tension E, ν: reported only

    def worst(rec, keys):
        return max(abs(rec["errors"][k]) for k in keys)

    # Stage 1 (ν): ν is dimensionless and every bond stiffness scales with E_b (k_n, k_s, k_b
    # ∝ E_b, parallel_bond.hpp), and the strengths do not act in the elastic window, so ν is a
    # function of λ alone.  The stage-1 runs use the strengths × STAGE1_STRENGTH (no bond breaks:
    # a purely elastic run to the usual end strain, window 10–40% of its last stress): at the
    # start's σ_b/c, lateral splitting in the compression test gave ν 0.86 at λ 0.45 (0.81 with
    # strengths × 4) and a non-monotonic ν(λ).  Root
    # of ν(λ) − ν_T by Brent's method on ln λ (ν falls with λ), bracketed by steps of × 1.5,
    # elastic test only, stopped below goal/2.
    p = dict(start)
    strong = {k: p[k] * STAGE1_STRENGTH for k in ("tensile_strength", "cohesion") if k in p}
    lab.extend = False
    first_strong = lab.evaluate(dict(p, **strong), [elastic], stage=1)

    def nu_err(y):
        rec = lab.evaluate(dict(p, radius_factor=math.exp(y), **strong), [elastic], stage=1)
        if abs(rec["errors"]["nu"]) < 0.5 * args.goal:
            raise Reached(y)
        return rec["errors"]["nu"]
    y0 = math.log(p["radius_factor"])
    try:
        e0 = first_strong["errors"]["nu"]
        if abs(e0) < 0.5 * args.goal:
            raise Reached(y0)
        y1 = y0 + math.copysign(math.log(1.5), e0)
        e1 = nu_err(y1)
        while e1 * e0 > 0 and abs(y1 - y0) < 5:
            y0, e0 = y1, e1
            y1 += math.copysign(math.log(1.5), e0)
            e1 = nu_err(y1)
        y = brentq(nu_err, min(y0, y1), max(y0, y1), xtol=1e-3, maxiter=12)
    except Reached as hit:
        y = hit.args[0]
    p["radius_factor"] = math.exp(y)
    lab.extend = True
    last = lab.evaluate(dict(p, **strong), [elastic], stage=1)  # cached: the root's run
    first = lab.evaluate(start, lab.all_tests, stage=0)  # the closed-form start, reported
    # Stage 2 (E): exact scaling.  Scaling E_b, σ_b and c by s (G_f ∝ σ_b²/E_b then by s, so
    # every bond force–strain curve scales by s) scales every bond force at a given strain by
    # s; the linear contact stiffness (derived from the particles' E_b, case_reference) too, so
    # the quasi-static response is the same curve with stresses × s: E ∝ E_b exactly, and the
    # strengths follow when σ_b and c scale with E_b.  (Inertia and damping do not scale; what
    # that costs is measured by `calibrate.py scaling`: ×2 gives E +0.28 %, UCS −0.65 % off ×2.
    # The virtual tests' loading rates have not been checked by halving them.)
    s = target["E"] / last["measured"]["E"]
    for k in ("young_modulus", "tensile_strength", "cohesion"):
        if k in p:
            p[k] *= s
    # Stage 3 (strengths at fixed E_b, λ): Nelder–Mead on the logs of (σ_b, c) for (σ_t, UCS),
    # or on ln σ_b for σ_t alone, or on ln c for UCS alone with σ_b = c·(σ_b/c of the start).
    strength_tests = [t for t in lab.all_tests if t in ("brazilian", "compression")] or [elastic]
    if with_ucs and elastic == "compression" and "compression" not in strength_tests:
        strength_tests.append("compression")
    keys = [k for k in ("bts", "ucs") if k in target]
    ratio = p["tensile_strength"] / p.get("cohesion", 1.0)

    def to_p(x):
        q = dict(p)
        if "bts" in target and with_ucs:
            q["tensile_strength"], q["cohesion"] = math.exp(x[0]), math.exp(x[1])
        elif with_ucs:
            q["cohesion"] = math.exp(x[0])
            q["tensile_strength"] = ratio * q["cohesion"]
        else:
            q["tensile_strength"] = math.exp(x[0])
        return q

    def x_of(q):
        if "bts" in target and with_ucs:
            return [math.log(q["tensile_strength"]), math.log(q["cohesion"])]
        return [math.log(q["cohesion"] if with_ucs else q["tensile_strength"])]

    best = {"f": math.inf}

    def strength_fun(x):
        rec = lab.evaluate(to_p(x), strength_tests, stage=3)
        f = sum(rec["errors"][k] ** 2 for k in keys)
        if f < best["f"]:
            best.update(f=f, p=to_p(x))
        return f, worst(rec, keys) < args.goal
    # First a first-order rescaling (σ_t ∝ σ_b, UCS ∝ c: measured near-proportional, README),
    # then Nelder–Mead from the rescaled point.
    mid = lab.evaluate(p, strength_tests, stage=3)
    status = "max evaluations reached"
    if worst(mid, keys) < args.goal:
        best["p"], reached = p, True
    else:
        if "bts" in target and with_ucs:
            p["tensile_strength"] /= 1 + mid["errors"]["bts"]
            p["cohesion"] /= 1 + mid["errors"]["ucs"]
        elif with_ucs:
            p["cohesion"] /= 1 + mid["errors"]["ucs"]
            p["tensile_strength"] = ratio * p["cohesion"]
        else:
            p["tensile_strength"] /= 1 + mid["errors"]["bts"]
        x, reached = nelder_mead(strength_fun, x_of(p), [math.log(1.1)] * len(x_of(p)),
                                 args.maxfev, None)
        if not reached:
            x = x_of(best["p"])
        best["p"] = to_p(x)
    # Final: every test at the chosen point, errors on all targets.
    rec = lab.evaluate(best["p"], lab.all_tests, stage=4)
    if worst(rec, list(target)) < args.goal:
        status = f"every error below the goal {args.goal:.0%}"
    elif reached:
        status = f"strength errors below {args.goal:.0%}, elastic error above at the final run"
    wall = time.time() - t0
    tpl = tomllib.load(open(cases["uniaxial"], "rb"))
    result = {
        "dimension": args.dimension,
        "targets": target,
        "target_source": args.source,
        "elastic_test": elastic,
        "micro_parameters": rec["params"],
        "fixed": {k: v for k, v in tpl["particles"]["bond"].items() if k not in rec["params"]} | {
            "density": tpl["particles"]["density"], "contact": tpl["particles"]["contact"],
            "damping": tpl["solver"]["damping"],
            "fracture_energy": "SOFTENING_RATIO * sigma_b^2 * 2 R_max / (2 E_b)",
            "softening_ratio_longest_bond": SOFTENING_RATIO,
            "uniaxial_strain_rate": RATES[args.dimension]["uniaxial"],
            "brazilian_closure_rate": RATES[args.dimension]["brazilian"],
            "compression_strain_rate": RATES[args.dimension]["compression"]}
        | ({"tensile_strength_over_cohesion": ratio} if with_ucs and "bts" not in target else {}),
        "closed_form_start": start,
        "closed_form_start_measured": first["measured"],
        "achieved": rec["measured"],
        "relative_errors": rec["errors"],
        "status": status,
        "simulations": lab.runs,
        "evaluations": len(lab.history),
        "wall_seconds": wall,
        "simulation_wall_seconds": lab.sim_seconds,
        "packing": desc,
        "tests": {k: os.path.relpath(v[0], ROOT) for k, v in lab.TESTS.items()},
        "history": lab.history,
    }
    path = args.json or os.path.join(args.out, "calibration.json")
    json.dump(result, open(path, "w"), indent=1)
    print(f"\n{status}; {len(lab.history)} evaluations, {lab.runs} simulations, "
          f"{wall:.0f} s wall ({lab.sim_seconds:.0f} s in ldem)")
    q = rec["params"]
    print(f"micro parameters: E_b {q['young_modulus'] / 1e9:.3f} GPa, λ {q['radius_factor']:.4f},"
          f" σ_b {q['tensile_strength'] / 1e6:.3f} MPa"
          + (f", c {q['cohesion'] / 1e6:.3f} MPa, φ_b {q['friction_angle']:g}°" if with_ucs else "")
          + f"  (G_f = {SOFTENING_RATIO:g} σ_b² 2R_max/(2 E_b) = "
          f"{SOFTENING_RATIO * q['tensile_strength'] ** 2 * 2 * lab.geom['uniaxial']['radius'][1] / (2 * q['young_modulus']):.3g} J/m²)")
    names = {"E": f"E [GPa] ({elastic})", "nu": f"ν ({elastic})", "bts": "Brazilian σ_t [MPa]",
             "ucs": "UCS [MPa]"}
    print("| target | value | closed-form start gives | achieved | error |")
    print("|---|---|---|---|---|")
    for k in target:
        st = first["measured"].get(k)
        print(f"| {names[k]} | {target[k] * SCALE[k][0]:g} | "
              f"{'–' if st is None else f'{st * SCALE[k][0]:.4g}'} | "
              f"{rec['measured'][k] * SCALE[k][0]:.4g} | {rec['errors'][k]:+.2%} |")
    m = rec["measured"]
    extra = [f"{k} {m[k] * (1e-9 if k.startswith('E') else 1):.4g}" for k in m if "_" in k
             and k != "strain_at_peak"]
    print("not targets: " + ", ".join(extra + ([f"uniaxial tensile strength {m['uts'] / 1e6:.3f} MPa"]
                                              if "uts" in m else [])
                                       + ([f"Brazilian σ_t {m['bts'] / 1e6:.3f} MPa"]
                                          if "bts" in m and "bts" not in target else [])))
    print(f"calibration: {path}")
    return result


# --- The caveat of Liu et al. (2023): a calibration belongs to its packing ---------------------------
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
        d = ldem_info(args.ldem, TEMPLATES[args.dimension]["uniaxial"], [f"particles.seed={s}"])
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


def scaling_check(args):
    """The exact scaling used by stage 2: E_b, σ_b, c × s (G_f × s) scales the quasi-static
    compression stress–strain curve by s, so E and the UCS × s and ν unchanged.  Two runs of
    compression.toml at the GranOO study micro parameters (calibration.json) with c = 40 MPa."""
    cal = json.load(open(args.calibration))
    p = dict(cal["micro_parameters"], cohesion=40e6, friction_angle=45.0)
    lab = VirtualLab(args.ldem, args.out, {"E": 62e9, "nu": 0.25, "ucs": 30e6})
    s = 2.0
    q = {k: v * (s if k in ("young_modulus", "tensile_strength", "cohesion") else 1) for k, v in p.items()}
    key = tuple(round(p[k], 12) for k in PARAMS if k in p)
    lab.run_tests(p, ["compression"])
    a = lab.cache[("compression", key)]
    lab.history.append({})  # a new run folder for the scaled run
    b = lab.run_tests(q, ["compression"])["compression"]
    # Tolerances: 1% in E and ν (the window's rows move with the peak; measured 0.1% in the
    # Carrara run), 3% in the UCS (inertia and damping do not scale; the peak is one row).
    checks = {"E": (b["E"] / (s * a["E"]) - 1, 0.01), "nu": (b["nu"] / a["nu"] - 1, 0.01),
              "ucs": (b["ucs"] / (s * a["ucs"]) - 1, 0.03)}
    for k, (d, tol) in checks.items():
        print(f"{k}: {a[k]:.6g} → {b[k]:.6g} at × {s:g}: deviation from the scaling {d:+.3%}"
              f" (tolerance {tol:.0%})")
    bad = [k for k, (d, tol) in checks.items() if abs(d) > tol]
    print("scaling holds" if not bad else f"scaling broken for {bad}")
    return 1 if bad else 0


def verify(args):
    """Rerun a stored calibration's elastic test at its micro parameters and check E and ν
    against the targets within --tolerance (default 5%: the issue's aim; the 3D calibration
    achieved −3.95% / +0.90%).  Fails when the virtual test or the bond law no longer gives
    the calibrated stiffness (the ctest validation/calibration_verify_3d)."""
    cal = json.load(open(args.calibration))
    dim = cal.get("dimension", 2)
    target = {k: cal["targets"][k] for k in ("E", "nu", "bts") if k in cal["targets"]}
    os.makedirs(args.out, exist_ok=True)
    lab = VirtualLab(args.ldem, args.out, target, dim)
    lab.elastic = cal["elastic_test"]
    rec = lab.evaluate(dict(cal["micro_parameters"]), [lab.elastic])
    bad = []
    for k in ("E", "nu"):
        stored = cal["relative_errors"][k]
        print(f"{k}: {rec['measured'][k]:.6g} ({rec['errors'][k]:+.2%} from the target; stored "
              f"{stored:+.2%}; tolerance {args.tolerance:.0%})")
        if abs(rec["errors"][k]) > args.tolerance:
            bad.append(k)
    print("calibration holds" if not bad else f"calibration broken for {bad}")
    return 1 if bad else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", nargs="?", default="calibrate", choices=["calibrate", "check", "scatter", "scaling", "verify"])
    ap.add_argument("case", nargs="?")
    ap.add_argument("--ldem", default=os.path.join(ROOT, "build", "app", "ldem"))
    ap.add_argument("--out", default=os.path.join(tempfile.gettempdir(), "ldem_calibration"))
    ap.add_argument("--json", default=None, help="where to write the calibration (default OUT/calibration.json)")
    ap.add_argument("--calibration", default=os.path.join(HERE, "calibration.json"))
    ap.add_argument("--test", default="uniaxial", choices=["uniaxial", "brazilian", "compression"])
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--E", type=float, default=62e9)
    ap.add_argument("--nu", type=float, default=0.25)
    ap.add_argument("--bts", type=float, default=9e6)
    ap.add_argument("--ucs", type=float, default=0.0, help="UCS target [Pa] (0: none)")
    ap.add_argument("--friction-angle", type=float, default=45.0, dest="friction_angle",
                    help="bond friction angle φ_b [deg] (fixed; Oladele et al. 2021 Table 1: 45)")
    ap.add_argument("--elastic", choices=["uniaxial", "compression"], default=None,
                    help="test giving E and ν (default: compression with a UCS target)")
    ap.add_argument("--source", default="", help="citation of the targets (stored in the JSON)")
    ap.add_argument("--goal", type=float, default=0.02)
    ap.add_argument("--maxfev", type=int, default=60)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--tolerance", type=float, default=0.05, help="verify: allowed |error|")
    ap.add_argument("--dimension", type=int, choices=[2, 3], default=2,
                    help="virtual tests of 2D bonded discs (*.toml) or 3D spheres (*_3d.toml)")
    args = ap.parse_args()
    if args.command == "calibrate":
        calibrate(args)
    elif args.command == "scaling":
        os.makedirs(args.out, exist_ok=True)
        sys.exit(scaling_check(args))
    elif args.command == "verify":
        sys.exit(verify(args))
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
