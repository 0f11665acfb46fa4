"""`--resolution auto`: the finest lattice whose estimated loop time fits a budget.

The loop's cost is its number of simulations times the cost of one, and the first barely depends on the
lattice: the runs sit on the same l_ch grid and the same effect grids at every resolution (run.py,
effects.py). So one timed probe, the base model at the dataset's starting values on the coarsest lattice, per
specimen, gives the estimate at every resolution:

    T(r) = RUNS_PER_SPECIMEN × Σ_specimens t_probe × (modules(r) / modules(coarsest))^COST_EXPONENT

and `choose` picks the finest r with T(r) ≤ budget (the coarsest if none fits; its estimate is then reported
as over the budget). Nothing here knows a dataset: only its specimens' lattices and one timed run each.
"""

from __future__ import annotations

import time

# Resolutions from the coarsest to the finest (kind.RESOLUTION_MODULES and the kinds' own tables).
RESOLUTIONS = ("test", "coarse", "normal")
# Simulations per specimen of a whole loop (base fit + every candidate's runs), measured: Grégoire beams 132
# runs for 2 specimens (66 each), Kormeling & Reinhardt 108 for 1 (with three Weibull seeds per heterogeneity
# node then, one now on lattices of 150 modules or more), Réthoré plate 52 for 1 with `compliance` only (the
# base fit's l_ch nodes dominate the count).
RUNS_PER_SPECIMEN = 70
# Loop wall time per simulation wall time: the loop keeps up to 2 runs going (--jobs 2) but spends the rest in
# the optimiser; measured (wall / sum of run walls): Grégoire 821/947 s, K&R 495/631 s, Réthoré 2195/2794 s,
# i.e. 0.78–0.87; the probe runs alone, a loop's runs two at a time on the shared machine, slower each: 1.
WALL_PER_RUN_WALL = 1.0
# Run cost against the lattice size: t ∝ modules^COST_EXPONENT (modules = nx·ny·nz of the specimen's lattice).
# Measured on the probe runs of the Grégoire beams (ldem wall, loop's start values, 300 steps): half-notched
# 0.78 s (test, 14 x 4), 4.93 s (coarse, 28 x 8), 99.3 s (normal, 70 x 20); unnotched 0.32, 2.25, 82.8 s:
# exponents 1.33–1.40 from test to coarse, 1.64–1.97 from coarse to normal, 1.51–1.73 from test to normal (a
# factorisation of the 2D lattice grows as modules^1.5, and the bars changing per secant iteration and the
# iterations per step grow with the crack's length in modules). The upper end: the estimate errs long.
COST_EXPONENT = 1.7
DEFAULT_BUDGET_MIN = 15.0


def estimate(probes: dict, modules: dict, runs_per_specimen: float = RUNS_PER_SPECIMEN) -> dict:
    """probes: {specimen: (probe wall s, modules of the probe lattice)}; modules: {resolution: {specimen:
    modules}}. Returns {resolution: estimated loop wall time s}."""
    out = {}
    for r, mods in modules.items():
        t = sum(w * (mods[s] / m0) ** COST_EXPONENT for s, (w, m0) in probes.items())
        out[r] = runs_per_specimen * WALL_PER_RUN_WALL * t
    return out


def choose(estimates: dict, budget_s: float) -> tuple[str, bool]:
    """The finest resolution whose estimate fits the budget; (coarsest, False) if none does."""
    fitting = [r for r in RESOLUTIONS if r in estimates and estimates[r] <= budget_s]
    if fitting:
        return fitting[-1], True
    return next(r for r in RESOLUTIONS if r in estimates), False


def pick(probe_run, lattice_modules, specimens, budget_min: float, log=print,
         runs_per_specimen: float = RUNS_PER_SPECIMEN) -> tuple[str, dict]:
    """Time one probe per specimen on the coarsest lattice and choose.

    probe_run(spec): runs (or finds in the cache) the base model of `spec` at the coarsest resolution and
    returns the wall time of the simulation in s (None if it came from the cache: then it is timed here).
    lattice_modules(spec, resolution): nx·ny·nz of that specimen's lattice at that resolution.
    Returns (resolution, the record for report.json)."""
    coarsest = RESOLUTIONS[0]
    probes = {}
    for s in specimens:
        t0 = time.time()
        w = probe_run(s)
        probes[s] = (w if w is not None else time.time() - t0, lattice_modules(s, coarsest))
    modules = {r: {s: lattice_modules(s, r) for s in specimens} for r in RESOLUTIONS}
    est = estimate(probes, modules, runs_per_specimen)
    budget_s = 60.0 * budget_min
    res, fits = choose(est, budget_s)
    rec = {"mode": "auto", "budget_min": budget_min, "chosen": res, "fits_budget": fits,
           "estimated_loop_min": {r: round(v / 60.0, 2) for r, v in est.items()},
           "probe": {s: {"resolution": coarsest, "wall_s": round(w, 2), "modules": m} for s, (w, m) in probes.items()},
           "modules": modules,
           "model": f"T(r) = {runs_per_specimen:g} runs/specimen x sum of probe wall x (modules(r)/modules({coarsest}))"
                    f"^{COST_EXPONENT:g} (loop/ldemloop/budget.py)"}
    ests = ", ".join(f"{r} {v / 60.0:.1f} min" for r, v in est.items())
    walls = ", ".join(f"{s} {w:.1f} s" for s, (w, _) in probes.items())
    log(f"  resolution auto (budget {budget_min:g} min): probe {walls} at {coarsest}; estimated loop {ests} -> {res}"
        + ("" if fits else " (none fits the budget: the coarsest)"))
    return res, rec


def describe(rec: dict | None) -> str:
    """One line for report.md."""
    if not rec:
        return ""
    est = ", ".join(f"{r} {v:g} min" for r, v in rec["estimated_loop_min"].items())
    return (f"resolution chosen by `--resolution auto` with a budget of {rec['budget_min']:g} min: {rec['chosen']} "
            f"(estimated loop time {est}{'' if rec['fits_budget'] else '; none fits the budget, the coarsest taken'}; "
            f"{rec['model']})")

