#!/usr/bin/python3
"""The loop's self-test: synthetic measurements made with ldem itself, one planted effect at a
time, white noise of 1 % of the peak on the load, an experiment description that never mentions the effect.

    /usr/bin/python3 tests/loop/test_selftest.py LDEM [--work DIR] [--only name,name]

Checks, each of which can fail:
  - no planted effect               -> no effect selected, residual not structured;
  - each effect of the library      -> that effect selected, its parameter recovered within ACCURACY;
  - self-weight (not in the library) -> "unexplained structured residual", no effect selected.
The self-weight is the unlisted effect because it is physical (large beams: the weight is 10-30 % of the peak,
RILEM TC-50 corrects the work of fracture for it; this dataset format has a `self_weight` key for it) and its
signature — the whole curve shifted down by a constant load, the tail going below zero — is made by no
candidate: compliance shifts x, the softening shape, grading and heterogeneity change the shape of a curve
that still ends at zero load, the Poisson ratio changes stiffness.
All datasets share one run cache (same beam, same lattice), so the runs near the truth are made once. ctest runs
each planted case as a test of its own (--only NAME) on one --work folder: the cache is shared by the processes
(ldemloop.simulate.Runner locks each run), and a case's outcome does not depend on which runs another case left
in it (the only choice the loop makes on the runs' cost, exact candidate curves, reads the cost each run had when
it was simulated).
"""

import argparse
import math
import os
import shutil
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))

import synthetic
from ldemloop.run import run_loop
from ldemloop.simulate import FeatureMissing

# Planted values sit on nodes of the effects' cache grids (see synthetic.TRUE for why). Planted effects, parameters, and the accuracy each must be recovered to (absolute, or relative for 'rel').
# Why these widths:
#  - compliance: the extra compliance is 0.5 of the beam's own secant compliance; the noise (1 % of the peak
#    on ~30 rising-branch points) fixes the rising slope to ~3 %, i.e. the extra compliance to ~10 %; 25 %
#    leaves room for the correlation with E·f_t and the offset.
#  - softening kink psi: grid nodes 0.15 apart, interpolated; the tail fixes psi to a few hundredths: ±0.1.
#  - heterogeneity cv: the synthetic data average seeds 11-13, the model seeds 1-3; the seed scatter of a
#    3-specimen mean shifts the peak by ~2 %, which moves cv by several hundredths: ±0.1.
#  - grading ratio: 3.0 planted (a ratio of 2 is largely absorbed by G_f on this 4-module lattice: measured
#    9 % gain only); the late tail carries it, with noise of 1 %: ±30 %.
#  - Poisson ratio: only the deflection/CMOD stiffness ratio (shear) carries it: ±0.07.
PLANTED = [
    ("none", None, None, None),
    ("compliance", "compliance", None, ("compliance", 0.25, "rel")),
    ("softening_shape", "softening_shape", 0.3, ("psi", 0.1, "abs")),
    ("heterogeneity", "heterogeneity", 0.2, ("cv", 0.1, "abs")),
    ("grading", "grading", 3.0, ("gf_top_bottom_ratio", 0.3, "rel")),
    ("poisson", "poisson", 0.15, ("nu", 0.07, "abs")),
    ("self_weight", "self_weight", 0.1, None),
]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("ldem")
    ap.add_argument("--work", default=None)
    ap.add_argument("--only", default=None)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    work = a.work or tempfile.mkdtemp(prefix="ldem_loop_selftest_")
    cache = os.path.join(work, "cache")
    model = synthetic.synthetic_model(a.ldem, cache)
    failures, skipped = [], []
    t0 = time.time()
    only = a.only.split(",") if a.only else None
    unknown = sorted(set(only or []) - {p[0] for p in PLANTED})
    if unknown:
        print(f"--only: no planted case {', '.join(unknown)} (the cases: {', '.join(p[0] for p in PLANTED)})")
        return 2
    for name, effect, value, acc in PLANTED:
        if only and name not in only:
            continue
        t1 = time.time()
        folder = os.path.join(work, "datasets", f"synthetic_{name}")
        if effect == "compliance":
            # half the beam's own secant compliance to the peak, seating offset 10 % of the peak deflection
            probe = synthetic.truth_curve(model, None, None)
            import numpy as np
            ip = int(np.argmax(probe[2]))
            cp = probe[1][ip] / probe[2][ip]
            value = (0.5 * cp, 0.1 * probe[1][ip])
        try:
            planted = synthetic.make_dataset(folder, model, effect, value, seed=7)
        except FeatureMissing as e:
            # cannot be planted with this binary (and the loop reports the effect as not available)
            print(f"SKIP  {name}: this ldem binary lacks the feature ({e})", flush=True)
            skipped.append(name)
            continue
        rep = run_loop(folder, a.ldem, os.path.join(work, "out", name), a.jobs, synthetic.RESOLUTION, cache,
                       log=lambda s: print("   " + s))
        sel = rep["selected_effects"]
        line = f"{name}: selected {sel or 'none'}; verdict '{rep['verdict']}'; error before {rep['error_before']:.4f} " \
               f"after {rep['error_after']:.4f}"
        ok = True
        if effect is None:
            ok = sel == [] and rep["verdict"] == "no effect needed"
        elif effect == "self_weight":
            ok = sel == [] and rep["verdict"] == "unexplained structured residual"
        else:
            ok = sel == [effect]
            if ok and acc:
                pname, tol, mode = acc
                got = rep["fitted_after"][pname]
                want = value[0] if effect == "compliance" else value
                err = abs(got - want) / abs(want) if mode == "rel" else abs(got - want)
                line += f"; {pname} = {got:.4g} (planted {want:.4g}, error {err:.3g}, allowed {tol})"
                ok = err <= tol
        line += f"  [{time.time() - t1:.0f} s]"
        print(("ok    " if ok else "FAIL  ") + line, flush=True)
        if not ok:
            failures.append(name)
    print(f"self-test: {len(failures)} failure(s) {failures}, skipped {skipped}; {time.time() - t0:.0f} s; "
          f"{len(model.runner.log)} synthetic runs; work dir {work}")
    if not a.work and not failures:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
