#!/usr/bin/python3
"""The dynamic_strength loop (loop/ldemloop/kinds/dynamic_strength.py): censored rows, the rate fit, the folds, and one real
run of the whole loop on a measured dataset at the "test" resolution (a 4 x 8-module plate, ~20 runs).

    /usr/bin/python3 tests/loop/test_strength.py LDEM
"""

import os
import shutil
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))

from ldemloop.kinds import dynamic_strength as strength

failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


# A censored row (did not fail at 100 MPa) is wrong only if the model says it fails below 100 MPa.
row = {"material": "a", "strain_rate": 50.0, "strength": 100e6, "censored": True}
check("censored: a model above the bound has no residual", strength._residual(row, 150e6) == 0.0)
check("censored: a model below the bound has the relative shortfall",
      abs(strength._residual(row, 80e6) + 0.2) < 1e-15, strength._residual(row, 80e6))
row2 = dict(row, censored=False)
check("failed row: the signed relative residual", abs(strength._residual(row2, 150e6) - 0.5) < 1e-15)

# The rate fit recovers a planted DIF law (exact data: ε̇₀ = 50 /s, n = 0.8) from three materials; 1e-3 relative
# is the Nelder–Mead tolerance on log10 ε̇₀ and n (xatol 1e-4) with margin.
ucs = {"a": 100e6, "b": 50e6, "c": 200e6}
rates = np.logspace(1, 2.5, 12)
rows = [{"material": m, "strain_rate": float(r), "strength": ucs[m] * (1 + (r / 50.0) ** 0.8), "censored": False}
        for m in ucs for r in rates]
ref, n = strength._fit_rate(rows, ucs)
check("rate fit recovers eps0 = 50 /s, n = 0.8", abs(ref / 50 - 1) < 1e-3 and abs(n / 0.8 - 1) < 1e-3, (ref, n))
folds, kind = strength._folds(rows)
check("three materials: leave-one-material-out folds", kind == "material" and len(folds) == 3
      and sorted(i for _, f in folds for i in f) == list(range(len(rows))))
folds, kind = strength._folds([r for r in rows if r["material"] != "c"])
check("two materials: rate-bin folds", kind == "rate-bin" and len(folds) == 3)

# The mohr_coulomb candidate: the bars' compressive limit, tried where compression drives failure only.
from ldemloop import effects, simulate
mc = next(e for e in effects.EFFECTS if e.name == "mohr_coulomb")
check("mohr_coulomb: not tried on bending", not mc.available(effects.Context("three_point_bending", [], {}, {}))[0])
check("mohr_coulomb: tried on a Brazilian disc", mc.available(effects.Context("brazilian_disc", [], {}, {}))[0])
g = type("G", (), {"modules": (4, 4, 1), "spacing": 0.01})()
text = simulate.material_toml(0.1, {"compressive_inverse_ratio": 0.125}, g, 2400.0)
check("mohr_coulomb: c = 8, g = 64 in the material", "compressive_strength_ratio = 8.0" in text
      and "compressive_fracture_energy_ratio = 64.0" in text, text)
check("mohr_coulomb: neutral = the base material", "compressive" not in simulate.material_toml(
    0.1, {"compressive_inverse_ratio": 0.0}, g, 2400.0))

# The whole loop on the measured compressive-strength dataset, 4-module plate.
ldem = sys.argv[1]
from ldemloop.dataset import load_dataset
ds = load_dataset(os.path.join(ROOT, "validation", "measured", "rae2021_rock_strength"))
out = tempfile.mkdtemp(prefix="ldem_strength_")
try:
    rep = strength.DynamicStrength().run_loop(ds, ldem, out, jobs=2, resolution="test", log=lambda *a: None)
    # The QS solver in small strain scales exactly with ε_p and DIF: round-off only (1e-9).
    check("fit check runs reproduce the closed-form fit",
          max(abs(v) for v in rep["fit_check_runs_relative_deviation"].values()) < 1e-9,
          rep["fit_check_runs_relative_deviation"])
    rc = rep["candidates"][0]["ldem_check"]
    check("ldem's rate_dependence gives DIF x UCS", max(abs(v["ldem_over_dif_ucs_minus_1"]) for v in rc.values()) < 1e-9,
          rc)
    check("every censored row is classified", rep["censored_rows"] == 23, rep["censored_rows"])
    check("report and picture written", all(os.path.exists(os.path.join(out, f))
                                            for f in ("report.json", "report.md", "strength_rate.png")))
    print(f"  test lattice: before {rep['error_before']:.3f}, after {rep['error_after']:.3f}, "
          f"selected {rep['selected_effects']}")
finally:
    shutil.rmtree(out, ignore_errors=True)
print(f"{14 - failed} passed, {failed} failed")
sys.exit(1 if failed else 0)
