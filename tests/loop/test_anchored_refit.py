#!/usr/bin/python3
"""The loop's anchored refit (run._refit_anchored, run._walk_anchors: the candidates' path where the base fit's runs
are costly, run.EXACT_RUN_S) recovers a planted effect whose base fit lands l_ch nodes away from the truth, through
run.run_loop on a dataset in the documented format, with the anchored path imposed (candidate_curves="anchored") so
that it runs on the cheap `test` lattice.

    /usr/bin/python3 tests/loop/test_anchored_refit.py LDEM

The dataset: a notched three-point beam (span 0.4 m, depth 0.1 m, 1-module notch: 5 modules deep at `test`, a
ligament of 4 modules, notch_width's range 0-2 modules), f_t = 3 MPa, l_ch = 0.1 m on a grid node
(ldemloop.synthetic), CMOD-controlled, sampled at 80 points up to twice the peak's CMOD with 1 % white noise of
the peak (seeded); calibration up to 1.5x the peak's CMOD, the rest held out; f_t fitted from 0.8x within
[0.7, 1.4]x the truth. The synthetic run uses the ramp the loop gives its own runs for this record
(run._final_control), so the model at the truth is the data without their noise.
  - a 2-module slot planted: the base fit without it raises f_t to 1.32x the truth (its l_ch node 0.063 m, the
    starting values' 0.16 m, the truth's 0.1 m). The anchored refit comes back to f_t within 2 % of the truth (less than half the way to a
    neighbouring l_ch node's f_t, a factor 10^0.05 = 1.12: a refit settled there fails) and w within 0.25 module
    of 2, and its score is below 0.8x the base model's (selection's gain rule; it is then blocked only because
    w = 2 is the end of the range, half the ligament). Measured: f_t 0.9996x, w 2.000 modules, score 0.0090
    against the base's 0.1975, as the exact curves give (f_t 0.9997x, w 2.000, 0.0090). Without the walk over
    anchors (run._walk_anchors) the refit ended anchored at 0.079 m: f_t 1.108x, w 1.57 modules, score 0.264,
    worse than the base model's (13 runs).
  - the same beam without a slot: notch_width not selected.
32 ldem runs on the `test` lattice, ~11 s of CPU (most of it the loop's own Python: fits, reports).
"""

import atexit
import json
import math
import os
import shutil
import sys
import tempfile
from types import SimpleNamespace

import numpy as np

from ldemloop import metrics, run
from ldemloop import synthetic as S
from ldemloop.kinds import get as kind_of
from ldemloop.simulate import Runner, SpecimenModel

from checks import check, summary  # noqa: E402 (the shared pass/fail count)

BEAM = {"span": 0.4, "depth": 0.1, "thickness": 0.1, "length": 0.44, "notch_depth": 0.02}
FT_BOUNDS = (0.7, 1.4)      # x the truth; the start 0.8x (synthetic.write_dataset)
EXAMPLE = {"specimen": "\n".join(f"{k} = {v}" for k, v in BEAM.items()), "loading": 'control = "cmod"',
           "x": ("cmod", "mm", 1e3), "y": ("load", "kN", 1e-3)}


def write(folder, ldem, cache, slot_modules):
    """The dataset folder of the beam with a slot of slot_modules whole modules (0: the zero-width cut)."""
    b3 = kind_of("three_point_bending")
    g = b3.geometry(BEAM, {}, "test")
    shape = {"notch_slot_modules": float(slot_modules)} if slot_modules else {}
    runner = Runner(ldem, cache, 2)
    # a first run locates the peak and so the record's end; the record is then made with the loop's ramp for it
    c = SpecimenModel("beam", b3, g, runner, 4e-4, run.STEPS, 2400.0).direct(S.E_TRUE, S.F_T_TRUE, S.G_F_TRUE, shape)
    end = 2 * c.channels["cmod"][int(np.argmax(c.load))]
    xs = np.linspace(end / 40, end, 80)
    record = SimpleNamespace(x=xs, y=metrics.model_at(xs, c.channels["cmod"], c.load), x_quantity="cmod")
    final, steps = run._final_control([record], g, 0.8 * S.F_T_TRUE / S.E_TRUE, FT_BOUNDS[0] * S.F_T_TRUE / S.E_TRUE,
                                      b3)
    c = SpecimenModel("beam", b3, g, runner, final, steps, 2400.0).direct(S.E_TRUE, S.F_T_TRUE, S.G_F_TRUE, shape)
    x, load = c.channels["cmod"], c.load
    ys = metrics.model_at(xs, x, load)
    ys = ys + np.random.default_rng(7).normal(0.0, S.NOISE * float(np.max(ys)), xs.size)
    cut = 1.5 * x[int(np.argmax(load))]
    split = (f'calibration = [{{ data = "curve", where = {{ cmod = [-inf, {cut:.9g}] }} }}]\n'
             f'held_out = [{{ data = "curve", where = {{ cmod = [{cut * (1 + 1e-6):.9g}, inf] }} }}]')
    S.write_dataset(folder, "three_point_bending", xs, ys, "tests/loop/test_anchored_refit.py", FT_BOUNDS, split,
                    EXAMPLE)
    return g.spacing


def main():
    ldem = sys.argv[1]
    work = tempfile.mkdtemp(prefix="ldem_anchored_refit_")
    atexit.register(shutil.rmtree, work, ignore_errors=True)   # (its runs are not needed once checked)
    cache = os.path.join(work, "cache")
    for planted in (2, 0):
        folder = os.path.join(work, f"slot{planted}")
        lc = write(folder, ldem, cache, planted)
        out = os.path.join(work, f"out{planted}")
        run.run_loop(folder, ldem, out, jobs=2, resolution="test", cache_dir=cache, only_effects=["notch_width"],
                     bootstrap_draws=0, candidate_curves="anchored", log=lambda s: None)
        with open(os.path.join(out, "report.json")) as f:
            r = json.load(f)
        c = next(c for c in r["candidates"] if c["name"] == "notch_width")
        w = c["raw_parameters"]["notch_width"] / lc
        ft = c["base_parameters"]["tensile_strength"] / S.F_T_TRUE
        print(f"      slot {planted}: w {w:.4f} modules, f_t {ft:.5f} x the truth, score {c['score']:.4f} against "
              f"the base model's {r['base_score']:.4f}, anchor l_ch {c['anchor_lch']:.4g} m, selected "
              f"{r['selected_effects']}, {r['simulations']['run']} runs")
        if planted:
            check("slot planted: the anchored refit's f_t within 2 % of the truth", abs(ft - 1.0) < 0.02,
                  f"{ft:.4f} x the truth")
            check("slot planted: w within 0.25 module of 2", abs(w - 2.0) < 0.25, f"{w:.3f} modules")
            check("slot planted: its score below 0.8 x the base model's",
                  c["score"] is not None and c["score"] < 0.8 * r["base_score"],
                  f"{c['score']} against {r['base_score']}")
        else:
            check("zero-width dataset: notch_width not selected", "notch_width" not in r["selected_effects"],
                  f"selected {r['selected_effects']}")
    check("anchored path checked on a cheap lattice (the test's premise: anchor l_ch reported)",
          c["anchor_lch"] is not None and math.isfinite(c["anchor_lch"]), str(c["anchor_lch"]))
    return summary()


if __name__ == "__main__":
    sys.exit(main())
