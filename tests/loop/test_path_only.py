#!/usr/bin/python3
"""A path-only record: crack paths and no load curve (path_only.py, FORMAT.md §3.2), a few small runs (~3 s of CPU):

    /usr/bin/python3 tests/loop/test_path_only.py LDEM      -> "N passed, 0 failed", exit 0

Before, the loader refused a dataset of a curve kind without a curve ("needs at least one curve") even where the
kind's builder reads a simulated crack path, and the loop had nothing to fit. Now such a record is accepted for the
kinds that read paths (kind.Kind.reads_paths) and fitted on the path metric alone. The synthetic record: the
self-test's beam (tests/loop/synthetic.py, test lattice) with its notch 50 mm off midspan (a mixed-mode crack,
FORMAT.md §9.2), one run at l_ch = 10^-0.5 m (a grid node), its main crack (metrics.crack_polyline from the notch tip)
written as the measured path; E and G_f known, f_t fitted within [2.6, 4] MPa, i.e. l_ch within 0.20–0.48 m: the
nodes 10^-0.7 … 10^-0.4 m are scanned. Checks: the loader accepts it; the report says "path only" and compares
on the path metric only (no candidate); the loop's run at the truth node (another ramp than the synthetic run's)
puts its crack within Lc/2 of the synthetic one in rms, and the node chosen is no worse there; a centred notch (the
builder reads no path then) and a kind that reads none (wedge splitting) are refused, naming why.
"""

import math
import os
import sys
import tempfile

import numpy as np

from ldemloop import metrics
from ldemloop.dataset import DatasetError, load_dataset
from ldemloop.errors import UnsupportedError
from ldemloop.kinds import get as builder_for
from ldemloop.run import run_loop
from ldemloop.simulate import Runner, SpecimenModel
from ldemloop.synthetic import KINDS

from checks import check, summary  # noqa: E402 (the shared pass/fail count)


E, GF = 30e9, 10 ** -0.5 * 3.2e6 ** 2 / 30e9       # l_ch = 10^-0.5 m at f_t = 3.2 MPa
SPEC = {"span": 0.3, "depth": 0.1, "length": 0.35, "thickness": 0.1, "notch_depth": 0.05, "notch_offset": 0.05}

EXPERIMENT = """[dataset]
format = 1
name = "path_only"
kind = "{kind}"
title = "synthetic path-only record (tests/loop/test_path_only.py)"

[specimens.beam]
{specimen}

[materials.concrete]
young_modulus = {{ value = 30, unit = "GPa", status = "known" }}
tensile_strength = {{ value = 3.0, unit = "MPa", status = "fit", bounds = [2.6, 4.0] }}
fracture_energy = {{ value = {gf}, unit = "J/m^2", status = "known" }}

[loading]
control = "cmod"

[data.crack_path]
type = "path"
file = "crack_path.csv"

[split]
calibration = [{{ data = "crack_path" }}]
held_out = []
"""
BEAM = "span = 0.3\nlength = 0.35\ndepth = 0.1\nthickness = 0.1\nnotch_depth = 0.05\nnotch_offset = {offset}"
WEDGE = KINDS["wedge_splitting"]["specimen"]


def write(folder, kind, specimen, path):
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "experiment.toml"), "w") as f:
        f.write(EXPERIMENT.format(kind=kind, specimen=specimen, gf=GF))
    with open(os.path.join(folder, "crack_path.csv"), "w") as f:
        f.write("x [mm],y [mm]\n" + "".join(f"{x * 1e3:.6f},{y * 1e3:.6f}\n" for x, y in path))
    with open(os.path.join(folder, "PROVENANCE.md"), "w") as f:
        f.write("Synthetic crack path written by tests/loop/test_path_only.py (one ldem run). Not a measurement.\n")


def main(ldem):
    with tempfile.TemporaryDirectory() as tmp:
        b = builder_for("three_point_bending")
        g = b.geometry(SPEC, {}, "test")
        truth = SpecimenModel("truth", b, g, Runner(ldem, os.path.join(tmp, "truth"), 2), 8e-4, 150, 2400.0)
        c = truth.normalised(10 ** -0.5, {})
        tip = np.array([SPEC["length"] / 2 + SPEC["notch_offset"], SPEC["notch_depth"]])
        path = metrics.crack_polyline(c.path, tip, link=g.spacing)
        print(f"  synthetic crack: {len(path)} points, {metrics.arc_length(path)[-1] * 1e3:.1f} mm from the tip")
        folder = os.path.join(tmp, "beam")
        write(folder, "three_point_bending", BEAM.format(offset=0.05), path)
        try:
            ds = load_dataset(folder)
            check("the loader accepts a path-only beam record", True)
        except DatasetError as e:
            check("the loader accepts a path-only beam record", False, str(e))
            return 1
        rep = run_loop(ds, ldem, os.path.join(tmp, "out"), resolution="test", log=print)
        check("the report is of a path-only record", rep.get("record") == "path_only", rep.get("record"))
        md = open(os.path.join(tmp, "out", "report.md")).read()
        check("report.md says it compares on the path metric only", "Path-only record" in md and
              "path metric only" in md, md[:300])
        check("no candidate effect tried", rep["candidates"] == [] and rep["selected_effects"] == [])
        rows = {round(math.log10(r["l_ch"]), 6): r for r in rep["scan"] if r["feasible"]}
        at_truth = rows.get(-0.5)
        check("the truth node is scanned", at_truth is not None, sorted(rows))
        best = rep["fitted_base"]["characteristic_length"]
        best_rms = min(r["calibration_rms_mm"] for r in rows.values())
        print(f"  rms at the truth node {at_truth['calibration_rms_mm']:.2f} mm, best node l_ch = {best:.4g} m "
              f"({best_rms:.2f} mm); Lc = {g.spacing * 1e3:.1f} mm")
        check("the loop's crack at the truth node within Lc/2 of the synthetic one (rms)",
              at_truth["calibration_rms_mm"] < 0.5 * g.spacing * 1e3, f"{at_truth['calibration_rms_mm']:.2f} mm")
        check("the node chosen no worse than the truth node", best_rms <= at_truth["calibration_rms_mm"])
        # a centred notch: the builder reads no path
        folder = os.path.join(tmp, "centred")
        write(folder, "three_point_bending", BEAM.format(offset=0.0), path)
        try:
            run_loop(folder, ldem, os.path.join(tmp, "out_centred"), resolution="test", log=lambda *a: None)
            check("a centred notch's path-only record refused", False, "accepted")
        except UnsupportedError as e:
            check("a centred notch's path-only record refused, naming notch_offset", "notch_offset" in str(e), str(e))
        # a kind that reads no crack path: the loader still asks for a curve
        folder = os.path.join(tmp, "wedge")
        write(folder, "wedge_splitting", WEDGE, path * 0.1)
        try:
            load_dataset(folder)
            check("a wedge-splitting path-only record refused by the loader", False, "accepted")
        except DatasetError as e:
            check("a wedge-splitting path-only record refused by the loader, naming the curve it needs",
                  "needs at least one curve" in str(e), str(e))
    return summary()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
