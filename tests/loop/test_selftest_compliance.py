#!/usr/bin/python3
"""The loop's self-test for machine compliance and seating on a kind whose ordinate is a stress:
the beam self-test (test_selftest.py) plants compliance on a load ordinate, where a compliance per unit of the
ordinate and one per newton coincide; here they differ by the disc's πDt/2, so the recovered value checks that the
`compliance` candidate works, and reports, in m/N whatever the ordinate.

    /usr/bin/python3 tests/loop/test_selftest_compliance.py LDEM

Synthetic measurements made with ldem itself: the `test` lattice Brazilian disc of test_kinds.py (D = 100 mm,
t = 50 mm, strips 20 mm, E and G_f known, f_t fitted), splitting stress 2P/(πDt) against platen displacement up
to just after the first drop (the record test_kinds.py uses; all of it calibrates), then the machine as the
gauge sees it: x = x_specimen + C·P + x0 with C = 0.5 × the disc's secant compliance to the peak and a seating
offset x0 = 0.1 × the peak's displacement; 1 % white noise of the peak on the stress. The description never
mentions the machine.

The loop must select `compliance` and recover C [m/N] within C_TOL. C_TOL = 25 % relative, the beam self-test's
width and for the same reason: 1 % noise on the ~110 rising points fixes the rising slope to a few percent, i.e.
the extra compliance, which is half the specimen's, to about twice that, and C trades against f_t and the offset.
A compliance reported per pascal of stress instead of per newton would be off by πDt/2 = 0.0079 m², a factor 127.
Measured when written (2-core machine, this test alone): C = 1.304e-9 m/N against 1.355e-9 planted (−3.8 %),
x0 = 4.31 µm against 3.90 µm, compliance score 0.023 against the base model's 0.191; 48 s.
"""

import argparse
import math
import os
import shutil
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))

from ldemloop import synthetic as kinds  # the disc's keys, the experiment template and the writer
from ldemloop import metrics
from ldemloop.run import run_loop
from ldemloop.simulate import Runner, SpecimenModel
from ldemloop.kinds import get as builder_for

KIND = "brazilian_disc"
C_TOL = 0.25
SECANT_SHARE = 0.5   # the planted compliance / the disc's secant compliance to the peak
OFFSET_SHARE = 0.1   # the planted seating offset / the peak's displacement

failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


def make_dataset(folder, ldem, cache):
    """Writes the dataset; returns the planted compliance [m/N] and offset [m]."""
    k = kinds.KINDS[KIND]
    b = builder_for(KIND)
    g = b.geometry(k["spec"], k["load"], "test")
    model = SpecimenModel("synthetic", b, g, Runner(ldem, cache, 2), k["final"], kinds.STEPS, 2400.0)
    c = model.direct(kinds.E_TRUE, kinds.F_T_TRUE, kinds.G_F_TRUE, {})
    x = c.channels[k["x"][0]]
    load = c.load                                    # [N]
    stress_per_newton = b.ordinate_factor("stress", g)
    # the record of test_kinds.py: up to just after the first drop of more than 2 %
    ip = next(i for i in range(1, len(load) - 1) if load[i + 1] < 0.98 * load[i])
    xs = np.linspace(x[ip] * 1.1 / kinds.POINTS, 1.1 * x[ip], kinds.POINTS)
    ps = metrics.model_at(xs, x, load)
    compliance = SECANT_SHARE * x[ip] / load[ip]
    offset = OFFSET_SHARE * x[ip]
    gauge = xs + compliance * ps + offset
    ys = ps * stress_per_newton
    ys = ys + np.random.default_rng(7).normal(0.0, kinds.NOISE * float(np.max(ys)), kinds.POINTS)
    kinds.write_dataset(folder, KIND, gauge, ys, "tests/loop/test_selftest_compliance.py", (0.7, 1.4), k["split"])
    return compliance, offset, 1.0 / stress_per_newton


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ldem")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="ldem_selftest_compliance_")
    try:
        t0 = time.time()
        folder = os.path.join(tmp, "synthetic_disc_machine")
        planted, offset, area = make_dataset(folder, a.ldem, os.path.join(tmp, "truth"))
        rep = run_loop(folder, a.ldem, os.path.join(tmp, "out"), jobs=2, resolution="test", log=lambda *m: None)
        sel = rep["selected_effects"]
        scores = {c["name"]: round(c["score"], 4) for c in rep["candidates"] if c.get("score") is not None}
        cand = next(c for c in rep["candidates"] if c["name"] == "compliance")
        got = (cand.get("parameters") or {}).get("compliance_m_per_N", float("nan"))
        got_offset = (cand.get("parameters") or {}).get("offset_m", float("nan"))
        print(f"      selected {sel}, error before {rep['error_before']:.4f}, after {rep['error_after']:.4f}, "
              f"scores {scores}; {time.time() - t0:.0f} s")
        print(f"      planted C = {planted:.4g} m/N, x0 = {offset:.4g} m; recovered C = {got:.4g} m/N "
              f"({100 * (got / planted - 1):+.1f} %), x0 = {got_offset:.4g} m (πDt/2 = {area:.4g} m²)")
        check("planted machine compliance on a stress ordinate: compliance selected", sel == ["compliance"], sel)
        check(f"planted machine compliance: C in m/N within {100 * C_TOL:g} %",
              math.isfinite(got) and abs(got / planted - 1) < C_TOL, got)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("passed" if not failed else f"{failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
