#!/usr/bin/python3
"""The lattice self-tests of mixed_mode and notch_width: each planted in synthetic ldem data and recovered by the
loop's own fit and selection (fit.Problem on SpecimenModel runs, exact curves on the product grid of l_ch and the
effect's grid, as run.run_loop does for cheap runs; tests/loop/analytic.py's loop and candidate).

    /usr/bin/python3 tests/loop/test_selftest_mixed_notch.py LDEM [--quick | --short] [--only EFFECT] [--work DIR]

--quick (ctest loop/effects_lattice, < 3 s): the mechanisms in the case text ldem runs, no fit: the slot's
  cut-out box removes the w module columns around the notch up to its last whole row and the CMOD gauge spans its
  faces, w = 0 and s_d = 1 give the base model's case text (the same cached run), s_d is written as ldem's
  material.diagonal_strength_ratio; and `ldem info` on a 2-module slot counts the modules removed.
Without --quick (the full run, slow, ~100 ldem runs, ~80 s of CPU: not a ctest, the suite's time budget cannot
hold it; --short below is its ctest):
  - mixed_mode: a centred and an eccentric notched beam (3PB, `test` lattice, 4 modules deep), s_d = 0.7071 (a grid
    node) planted, E and G_f known, f_t fitted: selected, s_d within ±0.1; the same
    beams without it: none selected;
  - notch_width: a beam 10 modules deep (`coarse`) with a 3-module notch, a 2-module slot planted: selected, w
    within ±0.5 module (the nearest whole width 2);
  - notch_width on a zero-width dataset (the same beam, no slot): not selected.
Each dataset: one exact ldem run at the truth (f_t = 3 MPa, l_ch = 0.2 m on a grid node), CMOD sampled at 80 points
up to twice the peak's CMOD, 1 % white noise of the peak (seeded); calibration up to 1.5x the peak's CMOD, the rest
held out. Tolerances: the model is the truth's own lattice, so the parameters come back to what the noise allows;
±0.1 on s_d is less than half the way to either neighbouring grid node (0.5, 1.0), ±0.5 module on w half a
whole width: a fit settled on a neighbour fails.
Measured (loaded machine, 2 jobs; 8.6 min wall, 87 s CPU): mixed_mode s_d 0.7071 -> 0.7044, score 0.0086 against
the base model's 0.0450 (70 runs); notch_width 2 -> 2.025 modules, score 0.0131 against 0.3165 (32 runs); the
zero-width dataset: w 0.042, calibration RMS 1.6 % lower only (not identified), none selected.
--short (ctests loop/effects_lattice_mixed_mode and loop/effects_lattice_notch_width, one --only EFFECT each so
  that ctest -j spreads them): the same datasets, checks and tolerances, and the refit's parameters off their
  ranges' ends, with two cuts (SHORT). f_t is fitted within [0.9, 1.12] x the truth from 0.95: the fit's
  differential evolution visits every l_ch node of f_t's window (l_ch = E·G_f/f_t²), 3 nodes here against 8, and
  each node costs a run per grid node of the effect (5 s_d x 2 beams, 4 widths). The base fit without the planted
  effect would lower f_t further (0.83 and 0.72 x the truth in the full run) and stops at the window's end, its
  score worse by less than what separates it from the candidate's (below). The ramps end at twice the peak's CMOD
  (at the window's lowest f_t) instead of 4-8 times, with the full run's increment. Not covered by --short: the
  trade of the effect against f_t over the full window (the full run). The candidates' curves are exact (the
  product grid), as the loop makes them when runs are cheap (run.EXACT_RUN_S), in both variants.
  Measured (2 jobs): mixed_mode s_d 0.7042, score 0.0086 against the base model's 0.0521 (its f_t 0.9008 x the
  truth), 30 runs, 5.2 s of CPU; notch_width w 2.026 modules, score 0.0134 against 0.2951 (f_t 0.917), 12 runs,
  15.5 s of CPU; the none-planted and zero-width datasets need no other run and select none.
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import analytic as A
from ldemloop import effects as E
from ldemloop import fit, metrics
from ldemloop.kinds import get as kind_of
from ldemloop.observe import Observation
from ldemloop.simulate import Runner, SpecimenModel

from checks import check, summary  # noqa: E402 (the shared pass/fail count)


E_TRUE, FT_TRUE = 30e9, 3.0e6
LCH = 10 ** (-7 * 0.1)                    # 0.1995 m: a node of the l_ch grid (simulate.LOG_LCH_STEP)
GF_TRUE = LCH * FT_TRUE ** 2 / E_TRUE
STEPS = 100
BEAM = {"span": 0.4, "depth": 0.1, "thickness": 0.1, "length": 0.44}
b3 = kind_of("three_point_bending")


def models_of(specs: dict, resolution: str, runner, final, steps=STEPS):
    geoms, models = {}, {}
    for s, spec in specs.items():
        geoms[s] = b3.geometry(spec, {}, resolution)
        models[s] = SpecimenModel(s, b3, geoms[s], runner, final, steps, 2400.0)
    return geoms, models


def dataset(geoms, models, planted_shape, seed=7, ft_range=(0.7, 1.4, 0.8)):
    """Observations of each specimen's CMOD curve under the planted shape and the fit.Problem of the loop, f_t fitted
    from ft_range[2] within ft_range[:2] (x the truth)."""
    rng = np.random.default_rng(seed)
    obs = []
    for s, m in models.items():
        c = m.direct(E_TRUE, FT_TRUE, GF_TRUE, planted_shape)
        x, load = c.channels["cmod"], c.load
        ip = int(np.argmax(load))
        xs = np.linspace(x[ip] / 20, min(2 * x[ip], x.max()), 80)
        ys = metrics.model_at(xs, x, load)
        ys = ys + rng.normal(0.0, 0.01 * ys.max(), xs.size)
        cal = xs <= 1.5 * x[ip]
        obs.append(Observation(f"{s}_cmod", s, "m", "cmod", "load", xs, ys, None, None, cal, ~cal))
    ctx = E.Context("three_point_bending", obs, {}, geoms)
    mp = fit.MaterialParams({"young_modulus": E_TRUE, "fracture_energy": GF_TRUE},
                            [E.Param("tensile_strength", "Pa", ft_range[0] * FT_TRUE, ft_range[1] * FT_TRUE, log=True,
                                     start=ft_range[2] * FT_TRUE)])
    return fit.Problem(obs, models, mp, ctx)


def quick(ldem, work):
    g = b3.geometry(dict(BEAM, notch_depth=0.03), {}, "coarse")
    m = SpecimenModel("q", b3, g, None, 4e-4, STEPS, 2400.0)
    base, _ = m._case(LCH, {})
    check("slot 0 and s_d 1: the base model's case text",
          m._case(LCH, {"notch_slot_modules": 0.0})[0] == base and m._case(LCH, {"diagonal_strength_ratio": 1.0})[0] == base)
    sd, _ = m._case(LCH, {"diagonal_strength_ratio": 0.5})
    check("s_d written as material.diagonal_strength_ratio", "diagonal_strength_ratio = 0.5" in sd)
    lc = g.spacing
    for w, cols in ((1, (0, 1)), (2, (-1, 1)), (3, (-1, 2))):
        text, _ = m._case(LCH, {"notch_slot_modules": float(w)})
        cut = text.split("[[lattice.cutout]]")[1].split("\n\n")[0]
        lo = [float(v) for v in cut.split("min = [")[1].split("]")[0].split(",")]
        hi = [float(v) for v in cut.split("max = [")[1].split("]")[0].split(",")]
        # module centres inside: columns cols[0]..cols[1]-1 (x = (i + 1/2) Lc), rows 0..2 (notch 3 modules deep)
        inside = [i for i in range(-5, 5) if lo[0] < (i + 0.5) * lc < hi[0]]
        rows = [j for j in range(0, 10) if lo[1] < (j + 0.5) * lc < hi[1]]
        mouth_l = float(text.split("[node_sets.mouth_left]")[1].split("min = [")[1].split(",")[0]) + 1e-3 * lc
        mouth_r = float(text.split("[node_sets.mouth_right]")[1].split("min = [")[1].split(",")[0]) + 1e-3 * lc
        check(f"slot {w}: module columns {list(range(*cols))}, rows 0-2, gauge on its faces",
              inside == list(range(*cols)) and rows == [0, 1, 2]
              and abs(mouth_l - cols[0] * lc) < 1e-12 and abs(mouth_r - cols[1] * lc) < 1e-12,
              f"columns {inside}, rows {rows}, gauge {mouth_l / lc:.3f}..{mouth_r / lc:.3f} Lc")
    counts = {}
    for w in (0, 2):
        path = os.path.join(work, f"slot{w}.toml")
        with open(path, "w") as f:
            f.write(m._case(LCH, {"notch_slot_modules": float(w)})[0])
        p = subprocess.run([ldem, "info", path], capture_output=True, text=True)
        # "modules   44 x 10 x 1 (434 kept), Lc = 0.01 m"
        line = next((ln for ln in p.stdout.splitlines() if ln.startswith("modules") and "kept" in ln), "")
        counts[w] = int(line.split("(")[1].split()[0]) if line else None
    check("ldem info: a 2-module slot through 3 rows removes 6 modules", counts[0] is not None and counts[2] is not None
          and counts[0] - counts[2] == 6, str(counts))


# The two variants of the recovery (module docstring): f_t's window (lower, upper, start: x the truth) and each
# effect's ramp (increments, final normalised CMOD). The short ramps keep the full ones' increment (4e-6, 3e-6 of
# CMOD: 11-15 increments up to the peak) and reach the records' last point (twice the peak's CMOD: 1.2e-4 m for
# the mixed-mode beams without the effect, 7.8e-5 m for the slotted beam) at the window's lowest f_t, where the
# model's CMOD is 0.9x the normalised one: 0.9 x 1.4e-4 = 1.26e-4 m, 0.9 x 9e-5 = 8.1e-5 m.
FULL = {"ft": (0.7, 1.4, 0.8), "mixed_mode": (100, 4e-4), "notch_width": (100, 3e-4)}
SHORT = {"ft": (0.9, 1.12, 0.95), "mixed_mode": (35, 1.4e-4), "notch_width": (30, 9e-5)}


def recover(ldem, work, v, only):
    runner = Runner(ldem, work, 2)
    short = v is SHORT
    if only in (None, "mixed_mode"):
        # mixed_mode: a centred and an eccentric notch (a quarter span off midspan), 4 modules deep
        steps, final = v["mixed_mode"]
        geoms, models = models_of({"centred": dict(BEAM, notch_depth=0.05),
                                   "eccentric": dict(BEAM, notch_depth=0.05, notch_offset=0.1)}, "test", runner,
                                  final, steps)
        mm = E.MixedMode()
        t0 = time.time()
        problem = dataset(geoms, models, {"diagonal_strength_ratio": 0.7071067811865476}, ft_range=v["ft"])
        check("mixed_mode available on a centred and an eccentric notch", mm.available(problem.ctx)[0],
              mm.available(problem.ctx)[1])
        sel, base, cands = A.loop(problem, [mm])
        c = next((c for c in cands if c["name"] == "mixed_mode"), None)
        got = c["raw_parameters"]["diagonal_strength_ratio"] if c else None
        print(f"      mixed_mode: s_d {got}, scores {[(c['name'], round(c['score'], 4)) for c in cands]}, "
              f"base {base['score']:.4f} (f_t {base['_theta']['tensile_strength'] / FT_TRUE:.4f} x the truth), "
              f"blocked {[c.get('blocked_by') for c in cands]}, {time.time() - t0:.0f} s, {len(runner.log)} runs")
        check("mixed_mode planted: selected", sel == "mixed_mode", f"selected {sel}")
        check("mixed_mode planted: s_d 0.707 within 0.1", got is not None and abs(got - 0.7071) < 0.1, f"got {got}")
        if short:
            check("mixed_mode planted: the refit's f_t inside its window", c is not None and not c["bound_flags"],
                  c and c["bound_flags"])
        problem = dataset(geoms, models, {}, ft_range=v["ft"])
        sel, base, cands = A.loop(problem, [mm])
        print(f"      mixed_mode, none planted: {[(c['name'], c['raw_parameters'], round(c['score'], 4)) for c in cands]}, "
              f"base {base['score']:.4f}")
        check("mixed_mode, none planted: none selected", sel is None, f"selected {sel}")

    if only in (None, "notch_width"):
        # notch_width: a 2-module slot in a 10-module-deep beam with a 3-module notch
        steps, final = v["notch_width"]
        geoms, models = models_of({"beam": dict(BEAM, notch_depth=0.03)}, "coarse", runner, final, steps)
        nw = E.NotchWidth()
        for planted, label in ((2.0, "planted"), (0.0, "zero-width")):
            t0 = time.time()
            n0 = len(runner.log)
            problem = dataset(geoms, models, {"notch_slot_modules": planted}, ft_range=v["ft"])
            ok, why = nw.available(problem.ctx)
            check(f"notch_width available ({label})", ok, why)
            sel, base, cands = A.loop(problem, [nw])
            c = next((c for c in cands if c["name"] == "notch_width"), None)
            got = c["raw_parameters"]["notch_width"] / geoms["beam"].spacing if c else None
            print(f"      notch_width {label}: w {got}, scores {[(c['name'], round(c['score'], 4)) for c in cands]}, "
                  f"base {base['score']:.4f} (f_t {base['_theta']['tensile_strength'] / FT_TRUE:.4f} x the truth), "
                  f"blocked {[c.get('blocked_by') for c in cands]}, {time.time() - t0:.0f} s, "
                  f"{len(runner.log) - n0} runs")
            if planted:
                check("notch_width planted: selected", sel == "notch_width", f"selected {sel}")
                check("notch_width planted: w 2 modules within 0.5", got is not None and abs(got - 2.0) < 0.5,
                      f"got {got}")
                if short:
                    check("notch_width planted: the refit's f_t and w inside their ranges",
                          c is not None and not c["bound_flags"], c and c["bound_flags"])
            else:
                check("notch_width on a zero-width dataset: none selected", sel is None, f"selected {sel}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ldem")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="the case text only, no run of the loop's fit")
    mode.add_argument("--short", action="store_true", help="the recovery on a narrower f_t window and shorter ramps")
    ap.add_argument("--only", choices=("mixed_mode", "notch_width"), default=None,
                    help="one effect's recovery (with --short or the full run)")
    ap.add_argument("--work", default=None)
    a = ap.parse_args()
    work = a.work or tempfile.mkdtemp(prefix="ldem_mixed_notch_")
    os.makedirs(work, exist_ok=True)
    try:
        quick(a.ldem, work) if a.quick else recover(a.ldem, work, SHORT if a.short else FULL, a.only)
    finally:
        if a.work is None:
            shutil.rmtree(work, ignore_errors=True)
    return summary()


if __name__ == "__main__":
    sys.exit(main())
