#!/usr/bin/python3
"""The builders of the plane kinds on synthetic data made with ldem itself, and their clear errors for malformed
datasets: every kind whose module has an `example` (ldemloop/kinds/<kind>.py; ldemloop.synthetic.KINDS).

    /usr/bin/python3 tests/loop/test_kinds.py LDEM KIND [--quick]

For KIND: a synthetic dataset (ldemloop/synthetic.py) in the documented format (FORMAT.md) is written from one quasi-static run of
the kind's builder at the example's lattice ("test" unless the example names another) with E known, f_t = F_T_TRUE and G_f such that l_ch = E·G_f/f_t²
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

--quick: the kind's quick variant of its example (ldemloop.synthetic.quick_example: a cheaper specimen or lattice),
the same checks and tolerances. four_point_shear has one (its example runs on `coarse`, ~8 s a run; the quick one
on `test`, ~0.3 s); the full example stays the reference, run by hand without --quick.

four_point_shear (both variants): the synthetic run's crack must grow from the notch tip, since a beam that
cracks in bending under an inner load or support first would be a bending test with a notch, not a shear test, and
its f_t would still come back (the data are the model's own). Its broken bars off the top and bottom faces (the
faces' bars at the plates' edges break in bearing on every lattice) must lie within CRACK_DX of the notch plane and
reach CRACK_RISE above the notch tip: the crack from the notch curves by about a module over its first three
(mixed mode, measured -1.25 Lc at `test`, 0 at `coarse`), a bending crack starts at an inner point's section,
2.25 Lc or more from the notch plane at `test` (measured: with load shares 0.7/0.3 the inner support's section
cracks from the top face at +3.25 Lc before the peak).

uniaxial_compression: the truth and the base model both crush at c = 8 (kinds/uniaxial_compression.py, COMPRESSION_BASE_RATIO), so
the fitted f_t is exactly the UCS's scale (UCS ∝ f_t at fixed c, l_ch) and the same 2 % applies. Then the
compressive parameter: the `mohr_coulomb` candidate must report itself not available while f_t is fitted (c·f_t
not separable), and with tensile_strength given as known at 0.75 × the truth (G_f fitted, the whole curve
calibrating) it must fit c so that
the UCS of a direct run at the fitted c is the synthetic one within UCS_TOL. Tolerance: the c grid
(effects.CompressiveFailure.COMPRESSION_GRID, a factor 2^(1/4) per node) interpolates the UCS within 0.8 %, the
effect enters as an increment at an l_ch node (simulate.SpecimenModel.curve; the refit moves l_ch), plus the
2 % of the base fit above: 4 %. A candidate that did not act (c left at 8) would miss by 25 %.
"""

import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

from ldemloop.kinds import get as builder_for
from ldemloop.run import run_loop
from ldemloop.simulate import Runner, SpecimenModel
from ldemloop.synthetic import (E_TRUE, F_T_TOL, F_T_TRUE, G_F_TRUE, KINDS, SPLIT, STEPS, UCS_TOL, make_dataset,
                                quick_example)

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


failed = 0
CRACK_DX = 1.5      # [Lc] the crack's broken bars off the faces, from the notch plane (docstring)
CRACK_RISE = 2.0    # [Lc] how far above the notch tip the crack must have grown in the synthetic run


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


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


def crack_from_notch(kind, example, path):
    """four_point_shear: the synthetic run's broken bars off the faces lie at the notch plane, above its tip."""
    g = builder_for(kind).geometry(example["spec"], example["load"], example.get("resolution", "test"))
    lc = g.spacing
    if path is None or not len(path):
        check(f"{kind}: the synthetic run has a crack", False, "no broken bar")
        return
    inner = path[(path[:, 1] > 0.5 * lc) & (path[:, 1] < g.depth - 0.5 * lc)]
    dx = (inner[:, 0] - g.notch_x) / lc if len(inner) else np.zeros(0)
    rise = (float(inner[:, 1].max()) - g.notch_depth) / lc if len(inner) else 0.0
    print(f"      crack: {len(path)} broken bars, {len(inner)} off the faces at {dx.min() if len(dx) else 0:+.2f}.."
          f"{dx.max() if len(dx) else 0:+.2f} Lc from the notch plane, up to {rise:.2f} Lc above its tip")
    check(f"{kind}: the crack grows from the notch tip (off the faces within {CRACK_DX} Lc of the notch plane, "
          f"{CRACK_RISE} Lc above its tip)", len(dx) > 0 and np.abs(dx).max() <= CRACK_DX and rise >= CRACK_RISE,
          f"dx {np.round(dx, 2).tolist()}, rise {rise:.2f} Lc")


def main():
    args = [a for a in sys.argv[1:] if a != "--quick"]
    ldem, kind = args[0], args[1]
    example = KINDS[kind]
    if "--quick" in sys.argv[1:]:
        example = quick_example(kind)
        if example is None:
            print(f"{kind}: its example has no quick variant (ldemloop/kinds/{kind}.py, example['quick'])")
            return 2
    tmp = tempfile.mkdtemp(prefix=f"ldem_kind_{kind}_")
    try:
        folder = os.path.join(tmp, f"synthetic_{kind}")
        peak, ip, last, path = make_dataset(folder, kind, ldem, os.path.join(tmp, "truth"), example)
        check(f"{kind}: the synthetic run peaks inside its ramp (step {ip} of {last})", 3 < ip < 0.8 * last, ip)
        if kind == "four_point_shear":
            crack_from_notch(kind, example, path)
        rep = run_loop(folder, ldem, os.path.join(tmp, "out"), jobs=2, resolution=example.get("resolution", "test"),
                       log=lambda *a: None,
                       only_effects=[])
        ft = rep["fitted_base"]["tensile_strength"]
        err = ft / F_T_TRUE - 1
        print(f"      fitted f_t = {ft / 1e6:.6f} MPa (truth {F_T_TRUE / 1e6:g}), error {100 * err:+.4f} %; "
              f"{rep['simulations']} simulations, {rep['wall_time_s']} s")
        check(f"{kind}: base fit recovers f_t within {100 * F_T_TOL:g} %", abs(err) < F_T_TOL, err)
        # malformed: a geometry that cannot be built -> exit 2 naming the key
        old, new, key = example["bad"]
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
        other = example["unsupported_x"]
        axis = os.path.join(tmp, f"axis_{kind}")
        shutil.copytree(folder, axis)
        xq = example["x"][0]
        open(os.path.join(axis, "experiment.toml"), "w").write(t.replace(f'x = "{xq}"', f'x = "{other}"'))
        csv = open(os.path.join(axis, "curve.csv")).read().replace(f"{xq} [", f"{other} [")
        if other == "time":
            csv = csv.replace(f"{other} [{example['x'][1]}]", f"{other} [s]")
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
