#!/usr/bin/python3
"""The loop's self-test for the compressive failure of bars (`mohr_coulomb` candidate), which the
beam self-test (test_selftest.py) cannot plant: in bending the compressive stress at the peak stays a few f_t and
the candidate is not tried. Here the specimen is a Brazilian disc, where the strips crush the disc's ends.

    /usr/bin/python3 tests/loop/test_selftest_disc.py LDEM

Synthetic measurements made with ldem itself (the `test` lattice disc of test_kinds.py, D = 100 mm, t = 50 mm,
strips 20 mm wide, E known, f_t fitted, G_f known), 1 % white noise of the peak on the stress, recorded up to
twice the peak's platen displacement; calibration = the points before the peak, held out = the points after it.
The experiment description never mentions compressive failure.

The bars crush at c = 8 (ldem material.compressive_strength_ratio; q = 1/c = 0.125, a node of the candidate's
grid). The disc then has a real peak and loses its load after it; the base model (no crushing) splits, then
carries a rising load on its two halves. The loop must select `mohr_coulomb` and recover q within Q_TOL.

No "none" case on a disc: without crushing, the record past the splitting drop depends on the control step
(the drop is a snap-through), so the loop's own runs do not reproduce a synthetic record made with another
ramp (measured: base f_t +6 %, calibration RMS 0.027 against 1 % noise, and `softening_shape` then selected
for bending the fit towards that mismatch). The no-effect case is the beam self-test's (test_selftest.py) and
the disc's base fit up to the drop is test_kinds.py's.

Q_TOL = 0.03 absolute: the candidate's curves between the grid nodes 0.0625 and 0.125 are linear
interpolations of runs whose peaks differ by a factor ~2 (c = 16 leaves the curve nearly as the base model's,
c = 8 halves the peak: measured 2.87 vs 1.51 MPa), so the refit cannot place q closer than about half that node
interval (0.031); a candidate that did not act (q = 0) or a neighbour node (0.0625, 0.25) fails it.
Measured when written (2-core machine, loaded by other jobs): q = 0.1250 (c = 8.001), mohr_coulomb score 0.021
against the base's 0.61 (next best: softening_shape 0.64), 69 runs, 114 s.
"""

import argparse
import os
import shutil
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))

from ldemloop import synthetic as kinds  # the disc's keys, the experiment template and the split
from ldemloop import metrics
from ldemloop.run import run_loop
from ldemloop.simulate import Runner, SpecimenModel
from ldemloop.kinds import get as builder_for

KIND = "brazilian_disc"
Q_PLANTED = 0.125
Q_TOL = 0.03
POINTS = 120
FINAL = 1.5e-4  # of the synthetic run, normalised control: the crushing disc is spent by 1.2e-4

failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


def make_dataset(folder, ldem, cache, q):
    """A disc record made by one ldem run with the bars' compressive ratio 1/q, up to twice the peak's platen
    displacement."""
    k = kinds.KINDS[KIND]
    b = builder_for(KIND)
    g = b.geometry(k["spec"], k["load"], "test")
    model = SpecimenModel("synthetic", b, g, Runner(ldem, cache, 2), FINAL, kinds.STEPS, 2400.0)
    c = model.direct(kinds.E_TRUE, kinds.F_T_TRUE, kinds.G_F_TRUE, {"compressive_inverse_ratio": q})
    x = c.channels[k["x"][0]]
    y = c.load * b.ordinate_factor(k["y"][0], g)
    end = 2 * x[int(np.argmax(y))]
    xs = np.linspace(end / POINTS, end, POINTS)
    ys = metrics.model_at(xs, x, y)
    ys = ys + np.random.default_rng(11).normal(0.0, kinds.NOISE * float(np.max(ys)), POINTS)
    kinds.write_dataset(folder, KIND, xs, ys, "tests/loop/test_selftest_disc.py", (0.5, 1.4), kinds.SPLIT)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ldem")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="ldem_selftest_disc_")
    try:
        t0 = time.time()
        folder = os.path.join(tmp, "synthetic_disc_crushing")
        make_dataset(folder, a.ldem, os.path.join(tmp, "truth"), Q_PLANTED)
        rep = run_loop(folder, a.ldem, os.path.join(tmp, "out"), jobs=2, resolution="test", log=lambda *m: None)
        sel = rep["selected_effects"]
        scores = {c["name"]: round(c["score"], 4) for c in rep["candidates"] if c.get("score") is not None}
        mc = next(c for c in rep["candidates"] if c["name"] == "mohr_coulomb")
        got = (mc.get("parameters") or {}).get("inverse_ratio", float("nan"))
        print(f"      selected {sel}, error before {rep['error_before']:.4f}, after {rep['error_after']:.4f}, "
              f"scores {scores}; {rep['simulations']['run']} runs, {time.time() - t0:.0f} s")
        print(f"      planted q = {Q_PLANTED}, recovered q = {got:.4f} (c = {1 / got if got else float('inf'):.3f})")
        check("planted crushing: mohr_coulomb selected", sel == ["mohr_coulomb"], sel)
        check(f"planted crushing: q within {Q_TOL} of {Q_PLANTED}", abs(got - Q_PLANTED) < Q_TOL, got)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("passed" if not failed else f"{failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
