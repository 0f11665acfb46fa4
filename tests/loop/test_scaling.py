#!/usr/bin/python3
"""The speed trick of the loop, checked with two real runs: at a fixed brittleness l_ch = E·G_f/f_t², a
quasi-static run at (a·E0, b·ε0) equals the reference run with forces × a·b and displacements × b.

    /usr/bin/python3 tests/loop/test_scaling.py LDEM

Two runs of the self-test beam (notched, "test" lattice, 150 steps to the same normalised CMOD): the
reference material (E0 = 10 GPa, ε0 = 1e-4) and E = 37 GPa, f_t = 4.1 MPa (a = 3.7, b = 1.108), G_f set
for the same l_ch. The second run's final CMOD is b times the first's, so the steps correspond one to one.
Tolerance: the solver stops at a relative out-of-balance of 1e-3 (kinds/three_point_bending.py), so the two runs may differ
by that much in load where bars soften (different iteration paths); 5e-3 of the peak is asserted, and the
measured difference is printed. A scaling that is wrong (e.g. forces × a instead of a·b) is off by 10 %.
"""

import atexit
import os
import shutil
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))

import synthetic
from ldemloop.simulate import E_REF, EPS_REF, material_toml


def main() -> int:
    ldem = sys.argv[1]
    work = tempfile.mkdtemp(prefix="ldem_loop_scaling_")
    atexit.register(shutil.rmtree, work, ignore_errors=True)  # (its runs are not needed once checked)
    model = synthetic.synthetic_model(ldem, work)
    l_ch = 0.3
    E, ft = 37e9, 4.1e6
    a, b = E / E_REF, (ft / E) / EPS_REF
    gf = l_ch * ft ** 2 / E
    fc = model.final_control
    ref_text = model.builder.case_toml(model.g, "scaling_ref", material_toml(l_ch, {}, model.g, 2400.0), fc, 150)
    mat = "\n".join(["[material]", f"young_modulus = {E!r}", "density = 2400.0", "poisson_ratio = 0.25",
                     f"fracture_energy = {gf!r}", f"peak_strain = {ft / E!r}"])
    real_text = model.builder.case_toml(model.g, "scaling_real", mat, fc * b, 150)
    reader = lambda d: model.builder.read(d, model.g)  # noqa: E731
    ref, real = model.runner.run_many([(ref_text, reader), (real_text, reader)])
    scaled = ref.scaled(a * b, b)
    peak = float(np.max(real.load))
    dload = float(np.max(np.abs(scaled.load - real.load)) / peak)
    dcmod = float(np.max(np.abs(scaled.channels["cmod"] - real.channels["cmod"])) / np.max(real.channels["cmod"]))
    ddef = float(np.max(np.abs(scaled.channels["deflection"] - real.channels["deflection"]))
                 / np.max(real.channels["deflection"]))
    wrong = float(np.max(np.abs(ref.load * a - real.load)) / peak)
    print(f"peak {peak:.1f} N; max |scaled - real|: load {dload:.2e} of the peak, CMOD {dcmod:.2e}, "
          f"deflection {ddef:.2e}; forces x a only (wrong): {wrong:.2e}")
    ok = dload < 5e-3 and dcmod < 5e-3 and ddef < 5e-3 and wrong > 5e-2
    print("ok" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
