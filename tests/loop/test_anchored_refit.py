#!/usr/bin/python3
"""The loop's anchored refit (run._refit_anchored, run._walk_anchors, run._scan_anchors: the candidates' path where the
base fit's runs are costly, run.EXACT_RUN_S) recovers a planted effect whose base fit lands l_ch nodes away from the
truth, through run.run_loop on a dataset in the documented format, with the anchored path imposed
(candidate_curves="anchored") so that it runs on the cheap `test` lattice.

    /usr/bin/python3 tests/loop/test_anchored_refit.py LDEM [--case notch_width|mixed_mode]

--case notch_width (the default; ctest loop/anchored_refit):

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
32 ldem runs on the `test` lattice, ~11 s of CPU (most of it the loop's own Python: fits, reports), the walk only
(the loop's default). The scan of anchors (run._scan_anchors, run_loop(anchor_scan=True)) adds none on the slotted
beam (every second node from the walk's was fitted at already) and one anchor, 2 runs, on the zero-width one; the
reports are the same as without it.

--case mixed_mode (ctest loop/anchored_refit_mixed_mode; the loop with anchor_scan=True): the mixed_mode dataset of tests/loop/
test_selftest_mixed_notch.py in the documented format: a centred and an eccentric notched beam (span 0.4 m, depth
0.1 m, notch 0.05 m, the eccentric one a quarter span off midspan; 4 modules deep at `test`), s_d = 0.7071 planted
(ldem material.diagonal_strength_ratio, a node of its grid), f_t = 3 MPa, l_ch = 0.1995 m on a grid node, E and G_f
known, f_t fitted from 0.8x within [0.7, 1.4]x the truth; each curve sampled at 80 points up to twice its peak's
CMOD with 1 % white noise, calibration up to 1.5x the peak's CMOD, made with the loop's ramp for the record. The
base fit without the effect lowers f_t to 0.82x the truth (its l_ch node 0.32 m, three nodes from the truth's).
  - planted: mixed_mode selected, s_d within 0.1 of 0.7071 (test_selftest_mixed_notch.py's tolerance: less than half
    the way to either neighbouring node of its grid, 0.5 and 1.0), score below 0.8x the base model's. Refits anchored
    at 0.25 and 0.16 m but free to move their l_ch went back to 0.32 and 0.40 m, where their objectives (1.34e-3,
    2.19e-3) are above the base node's 1.22e-3, so the walk over anchors stopped at the base's node: s_d 1.055,
    f_t 0.816x, score 0.0655 against the base model's 0.0512, not selected (40 runs; before run._scan_anchors).
    Refits held in their nodes' cells: 1.21e-3 at 0.25 m, 1.03e-4 (the noise's) at 0.20 m, 7.6e-4 at 0.16 m. With
    the scan: s_d 0.7032, f_t 1.0006x, score 0.0108, selected (63 runs); the exact curves: s_d 0.7100, f_t 0.9973x,
    score 0.0106 (69 runs).
  - the same beams without it (sampled at the planted records' abscissae: the same ramps, no new run): none
    selected (s_d 1.0006, score 0.0110 against the base model's 0.0099).
63 ldem runs on the `test` lattice, ~17 s of CPU (user + system, the ldem runs included; 22-30 s wall on the loaded
machine).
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


# --- --case mixed_mode --------------------------------------------------------------------------------------------
SD_TRUE = 0.7071067811865476           # a node of mixed_mode's grid of s_d
LCH_PAIR = 10 ** (-7 * 0.1)            # 0.1995 m: a node of the l_ch grid (simulate.LOG_LCH_STEP)
PAIR = {"centred": dict(BEAM, notch_depth=0.05), "eccentric": dict(BEAM, notch_depth=0.05, notch_offset=0.1)}


def write_pair(folder, ldem, cache, s_d):
    """The dataset folder of the centred and eccentric beams with the diagonals' strength ratio s_d (1: none). Both
    datasets are sampled at the abscissae of the planted one's records (so the loop gives them the same ramps)."""
    b3 = kind_of("three_point_bending")
    runner = Runner(ldem, cache, 2)
    gf = LCH_PAIR * S.F_T_TRUE ** 2 / S.E_TRUE
    os.makedirs(folder, exist_ok=True)
    toml = {"specimens": [], "data": [], "calibration": [], "held_out": []}
    for seed, (name, spec) in enumerate(PAIR.items(), start=7):
        g = b3.geometry(spec, {}, "test")
        planted = {"diagonal_strength_ratio": SD_TRUE}
        c = SpecimenModel(name, b3, g, runner, 4e-4, run.STEPS, 2400.0).direct(S.E_TRUE, S.F_T_TRUE, gf, planted)
        end = 2 * c.channels["cmod"][int(np.argmax(c.load))]
        xs = np.linspace(end / 40, end, 80)
        record = SimpleNamespace(x=xs, y=metrics.model_at(xs, c.channels["cmod"], c.load), x_quantity="cmod")
        final, steps = run._final_control([record], g, 0.8 * S.F_T_TRUE / S.E_TRUE,
                                          FT_BOUNDS[0] * S.F_T_TRUE / S.E_TRUE, b3)
        shape = {"diagonal_strength_ratio": s_d} if s_d != 1.0 else {}
        c = SpecimenModel(name, b3, g, runner, final, steps, 2400.0).direct(S.E_TRUE, S.F_T_TRUE, gf, shape)
        x, load = c.channels["cmod"], c.load
        ys = metrics.model_at(xs, x, load)
        ys = ys + np.random.default_rng(seed).normal(0.0, S.NOISE * float(np.max(ys)), xs.size)
        cut = 1.5 * x[int(np.argmax(load))]
        with open(os.path.join(folder, f"{name}.csv"), "w") as f:
            f.write("cmod [mm],load [kN]\n" + "".join(f"{a * 1e3:.9g},{v * 1e-3:.9g}\n" for a, v in zip(xs, ys)))
        toml["specimens"].append(f"[specimens.{name}]\n" + "\n".join(f"{k} = {v}" for k, v in spec.items()))
        toml["data"].append(f'[data.{name}]\ntype = "curve"\nfile = "{name}.csv"\nspecimen = "{name}"\nx = "cmod"\n'
                            'y = "load"')
        toml["calibration"].append(f'{{ data = "{name}", where = {{ cmod = [-inf, {cut:.9g}] }} }}')
        toml["held_out"].append(f'{{ data = "{name}", where = {{ cmod = [{cut * (1 + 1e-6):.9g}, inf] }} }}')
    ft = S.F_T_TRUE
    with open(os.path.join(folder, "experiment.toml"), "w") as f:
        f.write(f'[dataset]\nformat = 1\nname = "{os.path.basename(folder)}"\nkind = "three_point_bending"\n'
                'title = "synthetic centred and eccentric notched beams made with ldem (tests/loop/'
                'test_anchored_refit.py)"\n\n' + "\n\n".join(toml["specimens"]) + "\n\n"
                f'[materials.concrete]\nyoung_modulus = {{ value = {S.E_TRUE}, status = "known" }}\n'
                f'tensile_strength = {{ value = {0.8 * ft}, status = "fit", bounds = [{FT_BOUNDS[0] * ft}, '
                f'{FT_BOUNDS[1] * ft}] }}\nfracture_energy = {{ value = {gf}, status = "known" }}\n'
                'density = { value = 2400, status = "known" }\n\n[loading]\ncontrol = "cmod"\n\n'
                + "\n\n".join(toml["data"]) + "\n\n"
                f'[split]\ncalibration = [{", ".join(toml["calibration"])}]\n'
                f'held_out = [{", ".join(toml["held_out"])}]\n')
    with open(os.path.join(folder, "PROVENANCE.md"), "w") as f:
        f.write("Synthetic data written by tests/loop/test_anchored_refit.py (one ldem quasi-static run per beam plus "
                "1 % white noise). Not a measurement.\n")


def anchored_loop(folder, ldem, out, cache, effect, anchor_scan=False):
    """The loop on the dataset in `folder` with `effect` the only candidate, its curves forced onto the anchored
    path (with the scan of anchors or not); returns (report.json, the candidate's entry)."""
    run.run_loop(folder, ldem, out, jobs=2, resolution="test", cache_dir=cache, only_effects=[effect],
                 bootstrap_draws=0, candidate_curves="anchored", anchor_scan=anchor_scan, log=lambda s: None)
    with open(os.path.join(out, "report.json")) as f:
        r = json.load(f)
    return r, next(c for c in r["candidates"] if c["name"] == effect)


def mixed_mode(ldem, work):
    cache = os.path.join(work, "cache")
    for s_d in (SD_TRUE, 1.0):
        folder = os.path.join(work, f"sd{s_d:.4f}")
        write_pair(folder, ldem, cache, s_d)
        r, c = anchored_loop(folder, ldem, os.path.join(work, f"out{s_d:.4f}"), cache, "mixed_mode", anchor_scan=True)
        got = (c.get("raw_parameters") or {}).get("diagonal_strength_ratio")
        ft = c["base_parameters"]["tensile_strength"] / S.F_T_TRUE if c.get("base_parameters") else None
        base_ft = r["fitted_base"]["tensile_strength"] / S.F_T_TRUE
        print(f"      s_d {s_d:.4f}: base f_t {base_ft:.4f} x the truth; refit s_d {got}, f_t {ft} x the truth, score "
              f"{c.get('score')} against the base model's {r['base_score']:.4f}, anchor l_ch {c.get('anchor_lch')} m, "
              f"search {c.get('anchor_search')}, selected {r['selected_effects']}, {r['simulations']['run']} runs")
        if s_d != 1.0:
            check("planted: the premise, the base fit's l_ch node two nodes or more from the truth's",
                  abs(math.log10(run.node_of(LCH_PAIR / base_ft ** 2) / LCH_PAIR)) > 1.5 * 0.1, f"f_t {base_ft:.4f}x")
            check("planted: the anchored path taken (anchor l_ch reported)",
                  c.get("anchor_lch") is not None and math.isfinite(c["anchor_lch"]), str(c.get("anchor_lch")))
            check("planted: s_d within 0.1 of 0.7071", got is not None and abs(got - SD_TRUE) < 0.1, f"s_d {got}")
            check("planted: its score below 0.8 x the base model's",
                  c.get("score") is not None and c["score"] < 0.8 * r["base_score"],
                  f"{c.get('score')} against {r['base_score']}")
            check("planted: mixed_mode selected", r["selected_effects"] == ["mixed_mode"], r["selected_effects"])
        else:
            check("none planted: mixed_mode not selected", "mixed_mode" not in r["selected_effects"],
                  r["selected_effects"])
    return summary()


def main():
    ldem = sys.argv[1]
    case = sys.argv[sys.argv.index("--case") + 1] if "--case" in sys.argv else "notch_width"
    if case not in ("notch_width", "mixed_mode"):
        print(f"error: --case: = {case!r}: give notch_width or mixed_mode", file=sys.stderr)
        return 2
    work = tempfile.mkdtemp(prefix="ldem_anchored_refit_")
    atexit.register(shutil.rmtree, work, ignore_errors=True)   # (its runs are not needed once checked)
    if case == "mixed_mode":
        return mixed_mode(ldem, work)
    cache = os.path.join(work, "cache")
    for planted in (2, 0):
        folder = os.path.join(work, f"slot{planted}")
        lc = write(folder, ldem, cache, planted)
        r, c = anchored_loop(folder, ldem, os.path.join(work, f"out{planted}"), cache, "notch_width")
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
