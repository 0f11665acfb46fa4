#!/usr/bin/python3
"""The builders of the plane kinds (wedge splitting, Brazilian disc, uniaxial tension and compression, L-shaped
panel) on synthetic data made with ldem itself, and their clear errors for malformed datasets.

    /usr/bin/python3 tests/loop/test_kinds.py LDEM KIND
    KIND = wedge_splitting | brazilian_disc | uniaxial_tension | uniaxial_compression | l_shaped_panel

For KIND: a synthetic dataset in the documented format (FORMAT.md) is written from one quasi-static run of
the kind's builder at the "test" lattice with E known, f_t = F_T_TRUE and G_f such that l_ch = E·G_f/f_t²
sits on a node of the cache's l_ch grid (simulate.LOG_LCH_STEP; between nodes the model is interpolated and
cannot reproduce the truth exactly); 1 % white noise (seeded) is added to the ordinate. The loop's base fit
(no candidate effects) starts at 0.8·f_t within [0.7, 1.4]·f_t and must recover f_t within F_T_TOL. Then
malformed copies of the dataset must make the CLI exit 2 with a message naming the key.

Tolerance: the loop's runs use another control ramp than the synthetic run (the loop picks its own final
control and step count from the data and the bounds), so the two curves agree to the quasi-static tolerance
(1e-3) and the step discretisation of the peak; 1 % noise on 120 points moves a one-parameter fit of the load
level by ~0.1 %. Measured: with 150 synthetic steps the errors were 0.7–1.3 % (bounds [0.7, 1.4]) and
0.2–1.4 % (bounds [0.6, 1.6]) over the four kinds; with 60 synthetic steps the disc's first drop (at step ~8)
was resolved so coarsely that a change of the search range alone moved the fit by 11 %: the synthetic run
must resolve the peak as finely as the loop's. 2 % covers the measured spread and is far below a wrong
ordinate scaling (the area, 2/πDt) or a wrong channel, which give errors of tens of percent.

uniaxial_compression: the truth and the base model both crush at c = 8 (specimens.COMPRESSION_BASE_RATIO), so
the fitted f_t is exactly the UCS's scale (UCS ∝ f_t at fixed c, l_ch) and the same 2 % applies. Then the
compressive parameter: the `mohr_coulomb` candidate must report itself not available while f_t is fitted (c·f_t
not separable), and with tensile_strength given as known at 0.75 × the truth (G_f fitted, the whole curve
calibrating) it must fit c so that
the UCS of a direct run at the fitted c is the synthetic one within UCS_TOL. Tolerance: the c grid
(effects.CompressiveFailure.COMPRESSION_GRID, a factor 2^(1/4) per node) interpolates the UCS within 0.8 %, the
effect enters as an increment at an l_ch node (simulate.SpecimenModel.curve; the refit moves l_ch), plus the
2 % of the base fit above: 4 %. A candidate that did not act (c left at 8) would miss by 25 %.
"""

import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "loop"))
sys.path.insert(0, os.path.join(ROOT, "validation", "measured"))

from ldemloop import metrics  # noqa: E402
from ldemloop.run import run_loop  # noqa: E402
from ldemloop.simulate import EPS_REF, LOG_LCH_STEP, Runner, SpecimenModel  # noqa: E402
from ldemloop.specimens import builder_for  # noqa: E402

E_TRUE = 30e9
F_T_TRUE = 3.0e6
LCH_TRUE = 10 ** (-10 * LOG_LCH_STEP)          # 0.1 m: on a grid node
G_F_TRUE = LCH_TRUE * F_T_TRUE ** 2 / E_TRUE   # 30 J/m²
F_T_TOL = 0.02
UCS_TOL = 0.04
NOISE = 0.01
STEPS = 150        # of the synthetic run: as many as the loop's runs (run.STEPS), so both resolve the peak alike
POINTS = 120

# per kind: specimen keys (SI), loading keys, the measured curve (x, y quantity, file units), the final
# control of the synthetic run (normalised: reference material, simulate.E_REF / EPS_REF), and a malformed
# variant (text replacement in experiment.toml) with the key its error must name
KINDS = {
    "wedge_splitting": {
        "specimen": 'width = 0.1\nheight = 0.1\nthickness = 0.1\nnotch_depth = 0.05\nload_line_depth = 0.0125',
        "spec": {"width": 0.1, "height": 0.1, "thickness": 0.1, "notch_depth": 0.05, "load_line_depth": 0.0125},
        "loading": 'control = "cmod"', "load": {},
        "x": ("cmod", "mm", 1e3), "y": ("splitting_force", "kN", 1e-3), "final": 1.5e-4,
        "bad": ("notch_depth = 0.05", "notch_depth = 0.12", "specimens.block.notch_depth"),
    },
    "brazilian_disc": {
        "specimen": 'diameter = 0.1\nthickness = 0.05', "spec": {"diameter": 0.1, "thickness": 0.05},
        "loading": 'control = "displacement"\nbearing_width = 0.02', "load": {"bearing_width": 0.02},
        "x": ("platen_displacement", "mm", 1e3), "y": ("stress", "MPa", 1e-6), "final": 1.5e-4,
        "bad": ("bearing_width = 0.02", "bearing_width = 0.2", "loading.bearing_width"),
        # the lattice disc has no peak: after the splitting drop the two halves, pressed by the strips,
        # carry a rising load (no compressive failure of bars): the record stops at the first drop, all of
        # it calibrates
        "record": "first_drop",
        "split": 'calibration = [{ data = "curve" }]\nheld_out = []',
    },
    "l_shaped_panel": {
        "specimen": 'size = 0.5\ncutout_size = 0.25\nthickness = 0.1\nload_offset = 0.03',
        "spec": {"size": 0.5, "cutout_size": 0.25, "thickness": 0.1, "load_offset": 0.03},
        "loading": 'control = "displacement"', "load": {},
        "x": ("displacement", "mm", 1e3), "y": ("load", "kN", 1e-3), "final": 4e-4,
        "bad": ("cutout_size = 0.25", "cutout_size = 0.6", "specimens.block.cutout_size"),
        # at the test lattice (14 modules) bars at the clamped edge's corner break too; at 18 the crack
        # runs from the re-entrant corner (specimens.PANEL_MODULES)
        "resolution": "coarse",
    },
    "uniaxial_compression": {
        "specimen": 'shape = "prism"\nwidth = 0.05\ndepth = 0.05\nlength = 0.1',
        "spec": {"shape": "prism", "width": 0.05, "depth": 0.05, "length": 0.1},
        "loading": 'control = "displacement"\nstress_state = "compression"', "load": {},
        "x": ("strain", "-", 1.0), "y": ("stress", "MPa", 1e-6), "final": 1e-4,
        "bad": ('shape = "prism"', 'shape = "cylinder"', "specimens.block.diameter"),
    },
    "uniaxial_tension": {
        "specimen": 'shape = "prism"\nwidth = 0.05\ndepth = 0.05\nlength = 0.1',
        "spec": {"shape": "prism", "width": 0.05, "depth": 0.05, "length": 0.1},
        "loading": 'control = "displacement"\nstress_state = "tension"', "load": {},
        "x": ("strain", "-", 1.0), "y": ("stress", "MPa", 1e-6), "final": 2.5e-5,
        "bad": ('shape = "prism"', 'shape = "cylinder"', "specimens.block.diameter"),
    },
}

def resolution_of(kind: str) -> str:
    """The lattice a kind's synthetic data are made on, and the loop is run on: KINDS[kind]["resolution"], else test."""
    return KINDS[kind].get("resolution", "test")


EXPERIMENT = """[dataset]
format = 1
name = "{name}"
kind = "{kind}"
title = "synthetic {kind} made with ldem (tests/loop/test_kinds.py)"

[specimens.block]
{specimen}

[materials.concrete]
young_modulus = {{ value = {E}, status = "known" }}
tensile_strength = {{ value = {ft0}, status = "fit", bounds = [{lo}, {hi}] }}
fracture_energy = {{ value = {gf}, status = "known" }}
density = {{ value = 2400, status = "known" }}

[loading]
{loading}

[data.curve]
type = "curve"
file = "curve.csv"
x = "{xq}"
y = "{yq}"

[split]
{split}
"""
SPLIT = 'calibration = [{ data = "curve", part = "pre_peak" }]\nheld_out = [{ data = "curve", part = "post_peak" }]'


failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


def make_dataset(folder, kind, ldem, cache):
    k = KINDS[kind]
    b = builder_for(kind)
    g = b.geometry(k["spec"], k["load"], resolution_of(kind))
    model = SpecimenModel("synthetic", b, g, Runner(ldem, cache, 2), k["final"], STEPS, 2400.0)
    c = model.direct(E_TRUE, F_T_TRUE, G_F_TRUE, {})
    xq, yq = k["x"][0], k["y"][0]
    x = c.channels[xq]
    y = c.load * (b.ordinate_factor(yq, g) if hasattr(b, "ordinate_factor") else 1.0)
    ip = int(np.argmax(y))
    if k.get("record") == "first_drop":
        # the first increment after which the load falls by more than 2 %; the record ends just after it
        ip = next(i for i in range(1, len(y) - 1) if y[i + 1] < 0.98 * y[i])
        xs = np.linspace(x[ip] * 1.1 / POINTS, 1.1 * x[ip], POINTS)
    else:
        # the record: up to the peak and as far again (or the run's end), on the model's monotonic branch
        xs = np.linspace(x[ip] * 2 / POINTS, min(2 * x[ip], x.max()), POINTS)
    ys = metrics.model_at(xs, x, y)
    ys = ys + np.random.default_rng(7).normal(0.0, NOISE * float(np.max(y)), POINTS)
    write_dataset(folder, kind, xs, ys, "tests/loop/test_kinds.py", (0.7, 1.4), k.get("split", SPLIT))
    return float(np.max(y)), int(ip), len(y) - 1


def write_dataset(folder, kind, xs, ys, writer, ft_bounds, split):
    """A dataset folder in the documented format (FORMAT.md) for the curve (xs, ys) in SI units: curve.csv in the
    kind's file units, experiment.toml with E and G_f known and f_t fitted from 0.8·F_T_TRUE within
    ft_bounds·F_T_TRUE, the split, and PROVENANCE.md naming the writer."""
    k = KINDS[kind]
    xq, xu, xf = k["x"]
    yq, yu, yf = k["y"]
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "curve.csv"), "w") as f:
        f.write(f"# synthetic ({kind}, {writer})\n{xq} [{xu}],{yq} [{yu}]\n")
        for a, v in zip(xs, ys):
            f.write(f"{a * xf:.9g},{v * yf:.9g}\n")
    with open(os.path.join(folder, "experiment.toml"), "w") as f:
        f.write(EXPERIMENT.format(name=os.path.basename(folder), kind=kind, specimen=k["specimen"],
                                  loading=k["loading"], E=E_TRUE, ft0=0.8 * F_T_TRUE, lo=ft_bounds[0] * F_T_TRUE,
                                  hi=ft_bounds[1] * F_T_TRUE, gf=G_F_TRUE, xq=xq, yq=yq, split=split))
    with open(os.path.join(folder, "PROVENANCE.md"), "w") as f:
        f.write(f"Synthetic data written by {writer} (one ldem quasi-static run plus 1 % white "
                "noise). Not a measurement.\n")


def compressive_parameter(folder, ldem, tmp, peak):
    """The compressive ratio c of a compression dataset: fixed beside a fitted f_t (the `mohr_coulomb` candidate
    reports why it is not tried), a base parameter when f_t is known (UCS recovered within UCS_TOL)."""
    rep = run_loop(folder, ldem, os.path.join(tmp, "out_mc"), jobs=2, resolution="test", log=lambda *a: None,
                   only_effects=["mohr_coulomb"])
    mc = next(c for c in rep["candidates"] if c["name"] == "mohr_coulomb")
    check("uniaxial_compression: mohr_coulomb not tried (the base model crushes), with the reason",
          not mc["available"] and "c·f_t" in mc.get("reason", ""), mc)
    check("uniaxial_compression: c not fitted while f_t is fitted",
          "compressive_strength_ratio" not in rep["fitted_base"], rep["fitted_base"])
    known = os.path.join(tmp, "known_ft")
    shutil.copytree(folder, known)
    t = open(os.path.join(known, "experiment.toml")).read()
    ft_known = 0.75 * F_T_TRUE
    t = t.replace(f"tensile_strength = {{ value = {0.8 * F_T_TRUE}, status = \"fit\", bounds = [{0.7 * F_T_TRUE}, "
                  f"{1.4 * F_T_TRUE}] }}", f"tensile_strength = {{ value = {ft_known}, status = \"known\" }}")
    t = t.replace(f"fracture_energy = {{ value = {G_F_TRUE}, status = \"known\" }}",
                  f"fracture_energy = {{ value = {G_F_TRUE}, status = \"fit\", bounds = [{0.5 * G_F_TRUE}, "
                  f"{2 * G_F_TRUE}] }}")
    # the whole curve calibrates: the rising branch of a compression test is nearly linear, so a fit to the
    # points before the peak alone is free to overshoot it (measured: c = 17.4, UCS +35 %); the peak and the
    # drop after it identify c
    assert SPLIT in t
    t = t.replace(SPLIT, 'calibration = [{ data = "curve" }]\nheld_out = []')
    assert 'status = "known" }' in t and t.count('"fit"') == 1, t
    open(os.path.join(known, "experiment.toml"), "w").write(t)
    rep = run_loop(known, ldem, os.path.join(tmp, "out_known"), jobs=2, resolution="test", log=lambda *a: None,
                   only_effects=[])
    th = rep["fitted_base"]
    if "compressive_strength_ratio" not in th:
        check("uniaxial_compression: c fitted when f_t is known", False, th)
        return
    cr, gf = th["compressive_strength_ratio"], th["fracture_energy"]
    b = builder_for("uniaxial_compression")
    g = b.geometry(KINDS["uniaxial_compression"]["spec"], {}, "test")
    model = SpecimenModel("check", b, g, Runner(ldem, os.path.join(tmp, "truth"), 2),
                          KINDS["uniaxial_compression"]["final"], STEPS, 2400.0)
    c = model.direct(E_TRUE, ft_known, gf, {"compressive_inverse_ratio": 1.0 / cr})
    ucs = float(np.max(c.load * b.ordinate_factor("stress", g)))
    err = ucs / peak - 1
    print(f"      f_t known at {ft_known / 1e6:g} MPa: fitted c = {cr:.3f} (c·f_t = {cr * ft_known / 1e6:.2f} MPa, "
          f"truth 8 x {F_T_TRUE / 1e6:g}), G_f = {gf:.4g} (truth {G_F_TRUE:.4g}); UCS of a direct run "
          f"{ucs / 1e6:.4f} MPa vs synthetic {peak / 1e6:.4f} MPa, error {100 * err:+.2f} %; "
          f"{rep['simulations']} simulations, {rep['wall_time_s']} s")
    check(f"uniaxial_compression: with f_t known c is fitted, UCS within {100 * UCS_TOL:g} %", abs(err) < UCS_TOL, err)


def main():
    ldem, kind = sys.argv[1], sys.argv[2]
    tmp = tempfile.mkdtemp(prefix=f"ldem_kind_{kind}_")
    try:
        folder = os.path.join(tmp, f"synthetic_{kind}")
        peak, ip, last = make_dataset(folder, kind, ldem, os.path.join(tmp, "truth"))
        check(f"{kind}: the synthetic run peaks inside its ramp (step {ip} of {last})", 3 < ip < 0.8 * last, ip)
        rep = run_loop(folder, ldem, os.path.join(tmp, "out"), jobs=2, resolution=resolution_of(kind),
                       log=lambda *a: None,
                       only_effects=[])
        ft = rep["fitted_base"]["tensile_strength"]
        err = ft / F_T_TRUE - 1
        print(f"      fitted f_t = {ft / 1e6:.6f} MPa (truth {F_T_TRUE / 1e6:g}), error {100 * err:+.4f} %; "
              f"{rep['simulations']} simulations, {rep['wall_time_s']} s")
        check(f"{kind}: base fit recovers f_t within {100 * F_T_TOL:g} %", abs(err) < F_T_TOL, err)
        # malformed: a geometry that cannot be built -> exit 2 naming the key
        old, new, key = KINDS[kind]["bad"]
        bad = os.path.join(tmp, f"bad_{kind}")
        shutil.copytree(folder, bad)
        t = open(os.path.join(bad, "experiment.toml")).read()
        assert old in t, old
        open(os.path.join(bad, "experiment.toml"), "w").write(t.replace(old, new))
        p = subprocess.run([sys.executable, os.path.join(ROOT, "loop", "ldem_loop.py"), bad, "--ldem", ldem,
                            "--out", os.path.join(tmp, "out_bad")], capture_output=True, text=True)
        check(f"{kind}: malformed dataset ({new}) exits 2 naming {key}",
              p.returncode == 2 and f"experiment.toml: {key}" in p.stderr, (p.returncode, p.stderr[-400:]))
        # a curve whose abscissa the builder cannot simulate -> exit 2 naming the axis and the supported ones
        t = open(os.path.join(folder, "experiment.toml")).read()
        other = {"wedge_splitting": "ctod", "brazilian_disc": "time", "uniaxial_tension": "time",
                 "uniaxial_compression": "time", "l_shaped_panel": "cmod"}[kind]
        axis = os.path.join(tmp, f"axis_{kind}")
        shutil.copytree(folder, axis)
        xq = KINDS[kind]["x"][0]
        open(os.path.join(axis, "experiment.toml"), "w").write(t.replace(f'x = "{xq}"', f'x = "{other}"'))
        csv = open(os.path.join(axis, "curve.csv")).read().replace(f"{xq} [", f"{other} [")
        if other == "time":
            csv = csv.replace(f"{other} [{KINDS[kind]['x'][1]}]", f"{other} [s]")
        open(os.path.join(axis, "curve.csv"), "w").write(csv)
        p = subprocess.run([sys.executable, os.path.join(ROOT, "loop", "ldem_loop.py"), axis, "--ldem", ldem,
                            "--out", os.path.join(tmp, "out_axis")], capture_output=True, text=True)
        check(f"{kind}: an abscissa it cannot simulate ({other}) exits 2 naming it and the supported ones",
              p.returncode == 2 and other in p.stderr and "supported" in p.stderr, (p.returncode, p.stderr[-400:]))
        if kind == "uniaxial_compression":
            compressive_parameter(folder, ldem, tmp, peak)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("passed" if not failed else f"{failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
