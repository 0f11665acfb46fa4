#!/usr/bin/python3
"""The load ramp sized from the fitted parameters (ldemloop/run.py: _ramp_from_fit, _resize_ramps).

A specimen's runs share one control ramp, sized at the dataset's starting values. When the base fit lands far
from them, the fitted model can peak within the first increments of that ramp, and the fit then rests on a peak
resolved by one or two secant steps. The loop checks the fitted model's peak after the base fit and, below
run.MIN_FITTED_PEAK_INCREMENTS increments, sizes the ramp again from the fit and redoes the base fit on it.

    /usr/bin/python3 tests/loop/test_ramp_from_fit.py            # the rule on constructed curves (no run, < 1 s)
    /usr/bin/python3 tests/loop/test_ramp_from_fit.py --loop LDEM [--work DIR]   # and a base fit (~70 runs)

--loop: the self-test's synthetic notched beam (tests/loop/synthetic.py, f_t = 3.2 MPa), described with a
starting f_t of 0.6 MPa and bounds [0.2, 6] MPa: the ramp at the starting values reaches 20x past the fitted
model's peak. Checked: the ramp was sized from the fit, the first fit's peak lay below the threshold, and the
base fit on the new ramp recovers f_t and G_f within 2 % (the tolerance of the kinds' self-tests,
tests/loop/test_kinds.py: 1 % load noise on ~120 points per curve).
"""

import argparse
import math
import os
import shutil
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
from checks import check, summary  # noqa: E402
from ldemloop import run  # noqa: E402


def curve_peaking_at(i_peak, steps):
    """A normalised load rising linearly to its peak at increment i_peak, then falling to 10 % of it."""
    x = np.arange(steps + 1, dtype=float)
    up = x / max(i_peak, 1)
    down = np.maximum(0.1, 1.0 - 0.9 * (x - i_peak) / max(steps - i_peak, 1))
    return np.where(x <= i_peak, up, down)


def rule_checks():
    lo, hi = run.STEPS, run.MAX_STEPS
    final, steps = 3.5e-3, 150
    # a peak at increment 2 of 150: sized from it
    new = run._ramp_from_fit(final, steps, curve_peaking_at(2, steps), 1.8e-4, (lo, hi))
    check("peak at increment 2: the ramp is sized again", new is not None, f"{new}")
    if new is not None:
        nf, ns = new
        x_p = 2 * final / steps
        check("the new ramp is not longer than the old", nf <= final, f"{nf} > {final}")
        check("the new ramp covers the measured range at the fitted f_t/E", nf >= 1.8e-4, f"{nf}")
        at = x_p / (nf / ns)
        check(f"the fitted peak at >= {run.MIN_FITTED_PEAK_INCREMENTS} increments of the new ramp",
              at >= run.MIN_FITTED_PEAK_INCREMENTS, f"{at:.2f}")
        check("within the kind's range of increments", lo <= ns <= hi, f"{ns}")
        check("the final control has 6 significant digits (the case text is the cache key)",
              nf == float(f"{nf:.6g}"), f"{nf!r}")
    # the peak at the threshold or later: the ramp is kept (its runs are in the cache already)
    for i in (run.MIN_FITTED_PEAK_INCREMENTS, 9, 40):
        got = run._ramp_from_fit(final, steps, curve_peaking_at(i, steps), 1.8e-4, (lo, hi))
        check(f"peak at increment {i}: the ramp kept", got is None, f"{got}")
    # still rising at the end of the ramp: no peak to size from
    rising = np.linspace(0.0, 1.0, steps + 1)
    check("a model still rising at the ramp's end: kept",
          run._ramp_from_fit(final, steps, rising, 1.8e-4, (lo, hi)) is None)
    # a peak in the first increment: sized from one increment's control, not zero
    one = run._ramp_from_fit(final, steps, curve_peaking_at(0, steps), 1.8e-4, (lo, hi))
    check("peak at increment 0: sized from one increment", one is not None and math.isfinite(one[0]), f"{one}")


def loop_checks(ldem, work):
    import synthetic
    from ldemloop.run import run_loop
    cache = os.path.join(work, "cache")
    model = synthetic.synthetic_model(ldem, cache)
    folder = os.path.join(work, "dataset")
    synthetic.make_dataset(folder, model, None, None, seed=7)
    path = os.path.join(folder, "experiment.toml")
    text = open(path).read()
    was = 'tensile_strength = { value = 2.5, unit = "MPa", status = "fit", bounds = [1, 6] }'
    check("the synthetic description has the f_t line this test rewrites", was in text)
    text = text.replace(was, 'tensile_strength = { value = 0.6, unit = "MPa", status = "fit", bounds = [0.2, 6] }')
    with open(path, "w") as f:
        f.write(text)
    rep = run_loop(folder, ldem, os.path.join(work, "out"), 2, synthetic.RESOLUTION, cache,
                   log=lambda s: print("   " + s), only_effects=[])
    rc = rep["lattice"]["specimens"]["beam"].get("run_control") or {}
    sized = rc.get("sized_from_fit")
    check("the ramp was sized from the fit (report.json lattice.specimens.beam.run_control.sized_from_fit)",
          sized is not None, f"{rc}")
    if sized is None:
        return
    check(f"the first fit's model peaked below increment {run.MIN_FITTED_PEAK_INCREMENTS}",
          sized["fitted_peak_increment_on_starting_ramp"] < run.MIN_FITTED_PEAK_INCREMENTS, f"{sized}")
    with open(os.path.join(work, "out", "report.md")) as f:
        check("report.md says so", "the load ramp sized from the base fit" in f.read())
    for name in ("tensile_strength", "fracture_energy"):
        got, want = rep["fitted_base"][name], synthetic.TRUE[name]
        err = abs(got / want - 1)
        print(f"      {name}: fit on the starting ramp {sized['fit_on_starting_ramp'][name]:.4g}, "
              f"on the ramp from the fit {got:.4g}, truth {want:.4g}")
        check(f"{name} recovered within 2 % on the ramp sized from the fit", err <= 0.02, f"{err:.4f}")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--loop", metavar="LDEM", default=None)
    ap.add_argument("--work", default=None)
    a = ap.parse_args()
    rule_checks()
    if a.loop:
        work = a.work or tempfile.mkdtemp(prefix="ldem_ramp_from_fit_")
        try:
            loop_checks(a.loop, work)
        finally:
            if not a.work:
                shutil.rmtree(work, ignore_errors=True)
    return summary()


if __name__ == "__main__":
    sys.exit(main())
