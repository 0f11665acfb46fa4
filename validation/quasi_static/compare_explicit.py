#!/usr/bin/python3
"""The fast route against slow explicit loading: the notched beam of
cases/06_three_point_bending run twice,

  quasi-static   secant iteration under CMOD control (solver.method = "quasi_static")
  explicit       the same lattice loaded by a load-point velocity of 3 mm/s with damping
                 (validation/quasi_static/explicit_3pb.toml): the peak comes after ~20 periods of
                 the first bending mode, so inertia adds little,

and prints the load-CMOD curves' difference, the peak loads, the energy terms and the wall times.

    /usr/bin/python3 validation/quasi_static/compare_explicit.py build/app/ldem [--out DIR]

Exit status 1 if the routes disagree beyond the tolerances below.
"""
import argparse
import csv
import json
import os
import sys
import time

import numpy as np

from ldemloop import ldemrun

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

# Tolerances.  The explicit run is not exactly quasi-static: at 3 mm/s its load carries inertia
# and damping forces of ~1% of the peak (the load's oscillation about the quasi-static curve
# measured while choosing the rate), and its crack advances in bursts after which the damped
# beam rings.  The peaks must agree to 2%; the curves to 3% of the peak in RMS over the CMOD
# range both runs cover.
PEAK_TOLERANCE = 0.02
RMS_TOLERANCE = 0.03


def run(ldem, case, out, extra=()):
    t0 = time.time()
    p = ldemrun.run(ldem, case, out, extra=extra, check=False)
    if p.returncode != 0:
        sys.exit(f"error: {' '.join(p.args)} failed:\n{p.stderr[-2000:]}")
    return time.time() - t0


def curve(path, explicit):
    rows = list(csv.DictReader(open(path)))
    if explicit:
        cmod = [float(r["mouth_right_ux"]) - float(r["mouth_left_ux"]) for r in rows]
    else:
        cmod = [float(r["control"]) for r in rows]
    load = [-float(r["load_y_force"]) for r in rows]
    return np.array(cmod), np.array(load)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ldem")
    ap.add_argument("--out", default=os.path.join("out", "validation_quasi_static"))
    a = ap.parse_args()
    qs_dir, ex_dir = os.path.join(a.out, "quasi_static"), os.path.join(a.out, "explicit")
    t_qs = run(a.ldem, os.path.join(ROOT, "cases", "06_three_point_bending", "case.toml"), qs_dir)
    t_ex = run(a.ldem, os.path.join(HERE, "explicit_3pb.toml"), ex_dir, ["--threads", "1"])
    cq, fq = curve(os.path.join(qs_dir, "reactions.csv"), False)
    ce, fe = curve(os.path.join(ex_dir, "reactions.csv"), True)
    peak_q, peak_e = fq.max(), fe.max()
    # Common CMOD range; the explicit CMOD is not monotonic while the beam rings: sort it.
    order = np.argsort(ce)
    grid = np.linspace(0.0, min(cq.max(), ce.max()), 400)
    fe_on = np.interp(grid, ce[order], fe[order])
    fq_on = np.interp(grid, cq, fq)
    rms = np.sqrt(np.mean((fe_on - fq_on) ** 2)) / peak_e
    peak_err = (peak_q - peak_e) / peak_e
    sq = json.load(open(os.path.join(qs_dir, "summary.json")))
    se = json.load(open(os.path.join(ex_dir, "summary.json")))
    print("notched beam 450 x 100 mm, notch 50 mm, Lc = 10 mm (forces per 10 mm of thickness)")
    print(f"{'':24s}{'quasi-static':>16s}{'explicit':>16s}")
    print(f"{'peak load [N]':24s}{peak_q:16.2f}{peak_e:16.2f}   difference {100 * peak_err:+.2f}%")
    print(f"{'CMOD at peak [mm]':24s}{1e3 * cq[fq.argmax()]:16.4f}{1e3 * ce[fe.argmax()]:16.4f}")
    print(f"{'law dissipation [mJ]':24s}{1e3 * sq['energy']['fracture_law']:16.3f}"
          f"{1e3 * se['energy']['fracture_law']:16.3f}   (at different final CMODs)")
    print(f"{'wall time [s]':24s}{t_qs:16.1f}{t_ex:16.1f}")
    print(f"curve difference: RMS {100 * rms:.2f}% of the peak over CMOD 0 to {1e3 * grid[-1]:.3f} mm")
    print(f"quasi-static: {sq['quasi_static']['total_iterations']} secant iterations, "
          f"{sq['quasi_static']['unconverged_steps']} steps accepted unconverged "
          f"(worst residual {sq['quasi_static']['worst_residual']:.2e}); W - U vs law "
          f"{100 * sq['energy']['max_relative_balance_error']:.3f}% of W")
    print(f"explicit: balance error {100 * se['energy']['max_relative_balance_error']:.2e}% of W")
    ok = abs(peak_err) <= PEAK_TOLERANCE and rms <= RMS_TOLERANCE
    print("PASS" if ok else "FAIL",
          f"(peak within {100 * PEAK_TOLERANCE:.0f}%, RMS within {100 * RMS_TOLERANCE:.0f}%)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
