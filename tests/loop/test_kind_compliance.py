#!/usr/bin/python3
"""Elastic checks of the compact tension and double cantilever beam builders against continuum solutions, on
the loop's three lattices (the self-test of test_kinds.py makes its data with the same builder, so it cannot see
a wrong force scale, gauge or support; this test can).

    /usr/bin/python3 tests/loop/test_kind_compliance.py LDEM

Each case is run elastic (l_ch = 10 m: no bar softens at an opening of 2 µm), reference material
(E = simulate.E_REF), plane stress (one module thick, free faces).

Compact tension (kinds/compact_tension.py): W = 0.1 m, B = 0.05 m, a/W = 0.5. Reference: the load-line
compliance of the C(T) specimen, Saxena & Hudak, Int. J. Fracture 14 (1978) 453–468 (the fit of ASTM E647,
0.2 ≤ a/W ≤ 0.975): E·B·v_LL/P = ((1 + α)/(1 − α))² (2.1630 + 12.219α − 20.065α² − 0.9925α³ + 20.609α⁴ −
9.9314α⁵), α = a/W.
Double cantilever beam (kinds/double_cantilever_beam.py): L = 0.3 m, 2h = 0.06 m, B = 0.03 m, a = 0.1 m,
loaded at the end. Reference: Kanninen's augmented DCB (Int. J. Fracture 9 (1973) 83–92), whose arms bend as
cantilevers with a root rotation equivalent to a crack longer by 0.64 h: v/P = Σ_arms 4(a + 0.64 h_i)³/(E B h_i³),
h_i the two arms' heights as built (the crack plane is Lc/4 above mid-height). Clamped at the tip (a alone) the
arms would be about 1.7 times stiffer here: the root rotation is not a detail at a/h = 3.3.

What is asserted, and why:
- the lattice is more compliant than the reference (its cut ends up to half a module past the nominal tip:
  tests/loop/test_cmod_compliance.py), and the ratio falls strictly from `test` to `coarse` to `normal` (the
  lattice converges);
- the ratio stays below 1.3 at every lattice. Measured (this test): C(T) 1.247 (10 x 10 modules), 1.150
  (25 x 24), 1.117 (65 x 62); DCB 1.200 (30 x 6), 1.132 (90 x 18), 1.117 (210 x 42); the notched beam of
  test_cmod_compliance.py gives 1.542, 1.221, 1.127 at similar resolutions: the same excess compliance of the
  lattice near a crack in all three. A force scale off by thickness/Lc, the CMOD taken for the load-line
  opening (CMOD/v_LL ≈ 1.3 in the C(T)), the pins or load points on the wrong rows, or the DCB's arms clamped
  (ratio 1.9) move the ratio out of (1, 1.3) or break the order.
"""

import atexit
import os
import shutil
import sys
import tempfile

from ldemloop.kinds import get
from ldemloop.ldemrun import run
from ldemloop.simulate import E_REF, material_toml

CT = {"width": 0.1, "thickness": 0.05, "notch_depth": 0.05}
DCB = {"length": 0.3, "height": 0.06, "thickness": 0.03, "crack_length": 0.1}
RATIO_MAX = 1.3


def ct_reference():
    """E·B·v_LL/P of the C(T) specimen (Saxena & Hudak 1978)."""
    al = CT["notch_depth"] / CT["width"]
    return ((1 + al) / (1 - al)) ** 2 * (2.1630 + 12.219 * al - 20.065 * al ** 2 - 0.9925 * al ** 3
                                          + 20.609 * al ** 4 - 9.9314 * al ** 5)


def dcb_reference(g):
    """Load-line compliance [m/N] of the two arms (Kanninen 1973: a + 0.64 h per arm)."""
    a, B = DCB["crack_length"], DCB["thickness"]
    hb = (g.crack_row + 0.25) * g.spacing
    return sum(4 * (a + 0.64 * h) ** 3 / (E_REF * B * h ** 3) for h in (hb, g.height - hb))


def compliance(ldem, kind, spec, res, work):
    b = get(kind)
    g = b.geometry(spec, {}, res)
    case = os.path.join(work, f"{kind}_{res}.toml")
    with open(case, "w") as f:
        f.write(b.case_toml(g, f"{kind}_{res}", material_toml(10.0, {}, g, 2400.0), 2e-6, 2))
    out = os.path.join(work, f"{kind}_{res}")
    run(ldem, case, out, threads=2)
    c = b.read(out, g)
    return c.channels["load_line_displacement"][-1] / c.load[-1], g


def main() -> int:
    ldem = sys.argv[1]
    work = tempfile.mkdtemp(prefix="ldem_kind_compliance_")
    atexit.register(shutil.rmtree, work, ignore_errors=True)  # (its runs are not needed once checked)
    failures = []
    for kind, spec in (("compact_tension", CT), ("double_cantilever_beam", DCB)):
        ratios = []
        for res in ("test", "coarse", "normal"):
            c, g = compliance(ldem, kind, spec, res, work)
            ref = ct_reference() / (E_REF * CT["thickness"]) if kind == "compact_tension" else dcb_reference(g)
            ratios.append(c / ref)
            print(f"{kind:23s} {res:7s} {g.modules[0]} x {g.modules[1]} modules: v/P = {c:.4e} m/N, reference "
                  f"{ref:.4e}, ratio {c / ref:.4f}")
            if not 1.0 < c / ref < RATIO_MAX:
                failures.append(f"{kind} {res}: ratio {c / ref:.4f} outside (1, {RATIO_MAX})")
        if not all(r2 < r1 for r1, r2 in zip(ratios, ratios[1:])):
            failures.append(f"{kind}: the ratio does not fall with refinement: {ratios}")
    for f in failures:
        print("FAIL:", f)
    print("passed" if not failures else "failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
