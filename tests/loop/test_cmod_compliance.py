#!/usr/bin/python3
"""LEFM check of the lattice the loop fits CMOD curves with: the elastic CMOD compliance of a notched beam in
three-point bending, built by the loop's own builder (kinds/three_point_bending.py) on its three lattices,
against linear elastic fracture mechanics.

    /usr/bin/python3 tests/loop/test_cmod_compliance.py LDEM

Beam: depth W = 0.1 m, span S = 4 W, notch a = W/2, thickness 0.05 m, reference material (E = simulate.E_REF).
LEFM (Tada, Paris & Irwin, The Stress Analysis of Cracks Handbook, 3rd ed., ASME 2000, three-point bend
S/W = 4): CMOD = 4·σ·a·V1(a/W)/E', σ = 3PS/(2BW²), V1(α) = 0.76 − 2.28α + 3.87α² − 2.04α³ + 0.66/(1 − α)²,
E' = E in plane stress (the lattice is one module thick with free faces).

What is asserted, and why:
- the lattice is more compliant than LEFM and approaches it as Lc → 0 (the ratio falls strictly from `test`
  to `coarse` to `normal`): the lattice's cut removes every bar that crosses the notch segment, so its crack
  tip sits a little beyond the nominal one;
- at each lattice the compliance lies between LEFM's at a and at a + Lc/2: the cut's tip is resolved to within
  half a module (bars end on corner and centre nodes, Lc/2 apart across the notch line). Measured
  (2026-12-22): ratios 1.542, 1.221, 1.127 at W/4, W/10, W/20, i.e. an effective notch 0.30, 0.35 and 0.43 Lc
  longer than the nominal one.
A wrong force scale (thickness / Lc), CMOD gauge or lattice stiffness moves the ratio by far more than the
bracket's width at `normal` (a + Lc/2 is 15 % more compliant than a there).
"""

import atexit
import csv
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))

from ldemloop.simulate import E_REF, material_toml
from ldemloop.kinds import get as builder_for

W, S, A, B = 0.1, 0.4, 0.05, 0.05


def v1(alpha: float) -> float:
    return 0.76 - 2.28 * alpha + 3.87 * alpha ** 2 - 2.04 * alpha ** 3 + 0.66 / (1.0 - alpha) ** 2


def lefm_compliance(a: float) -> float:
    """CMOD per unit load [m/N] of the beam with a notch of depth a (Tada et al., S/W = 4, plane stress)."""
    sigma_per_load = 3.0 * S / (2.0 * B * W * W)
    return 4.0 * sigma_per_load * a * v1(a / W) / E_REF


def lattice_compliance(ldem: str, resolution: str, work: str) -> tuple:
    b = builder_for("three_point_bending")
    g = b.geometry({"span": S, "length": S + 0.25 * W, "depth": W, "thickness": B, "notch_depth": A},
                   {"control": "cmod"}, resolution)
    # l_ch = 10 m: far too ductile for any bar to soften at a CMOD of 2 µm (elastic)
    text = b.case_toml(g, f"cmod_compliance_{resolution}", material_toml(10.0, {}, g, 2400.0), 2e-6, 2)
    case = os.path.join(work, f"{resolution}.toml")
    with open(case, "w") as f:
        f.write(text)
    out = os.path.join(work, resolution)
    p = subprocess.run([ldem, "run", case, "-o", out, "-t", "2"], capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"ldem run {case} failed ({p.returncode}): {p.stderr.strip()[-400:]}")
    with open(os.path.join(out, "reactions.csv")) as f:
        last = list(csv.DictReader(f))[-1]
    load = abs(float(last["load_y_force"])) * B / (g.modules[2] * g.spacing)
    cmod = float(last["mouth_right_ux"]) - float(last["mouth_left_ux"])
    return cmod / load, g.spacing, g.modules


def main() -> int:
    ldem = sys.argv[1]
    work = tempfile.mkdtemp(prefix="ldem_cmod_compliance_")
    atexit.register(shutil.rmtree, work, ignore_errors=True)  # (its runs are not needed once checked)
    c_lefm = lefm_compliance(A)
    failures, ratios = [], []
    for res in ("test", "coarse", "normal"):
        c, lc, modules = lattice_compliance(ldem, res, work)
        upper = lefm_compliance(A + 0.5 * lc)
        ratio = c / c_lefm
        ratios.append(ratio)
        print(f"{res:7s} {modules[0]} x {modules[1]} modules, Lc = W/{W / lc:.0f}: C = {c:.4e} m/N, "
              f"LEFM {c_lefm:.4e} (a) .. {upper:.4e} (a + Lc/2), ratio {ratio:.4f}")
        if not (c_lefm < c < upper):
            failures.append(f"{res}: C = {c:.4e} m/N outside LEFM's [{c_lefm:.4e}, {upper:.4e}]")
    if not all(r2 < r1 for r1, r2 in zip(ratios, ratios[1:])):
        failures.append(f"the ratio to LEFM does not fall with refinement: {ratios}")
    for f in failures:
        print("FAIL:", f)
    print("passed" if not failures else "failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
