"""The loop on one dataset: build, simulate, fit, residual, candidates, selection, report.

`run_loop(...)` returns the report dict (also written to OUT_DIR/report.json, report.md, *.png). It
dispatches only on dataset.kind (through the registry kinds.KIND_MODULES) and on the data's axes.
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.stats import qmc

from . import budget as budget_mod
from . import effects as effects_mod
from . import forward, metrics, report, residual, selection, uncertainty
from .fit import Problem, bound_flags, material_params
from .observe import observations
from .simulate import E_REF, EPS_REF, LOG_LCH_STEP, FeatureMissing, Runner, SpecimenModel, Infeasible
from .dataset import Dataset, for_material, load_dataset
from .errors import UnsupportedError
from .kind import TableKind
from .kinds import get as kind_of

# Quasi-static increments per run. All runs of a specimen share the control ramp 0 → final_control; the
# peak then falls at 5–15 % of the ramp, i.e. 20–60 increments up to the peak (peak load within ~0.5 %).
STEPS = 150
# The normalised final control covers the measured range down to the lowest f_t/E of the bounds, but at
# most this factor below the starting f_t/E (beyond its end the model keeps its last, tail, value; a fit of
# the Grégoire beams with a factor 1.5 went to 2.5x below the start and lost the tail).
CONTROL_MARGIN = 4.0
# An unnotched beam peaks at a CMOD 20x below the end of its record: at least this many increments up to
# the measured peak (the peak load then within ~1 %), at most MAX_STEPS (cost: ~13 ms per secant iteration).
STEPS_TO_PEAK = 12
MAX_STEPS = 300


def _measured_range(spec_obs, g, builder):
    """(the largest measured control, the smallest control at a measured peak) of a specimen's observations, in
    the solver's control quantity (m)."""
    need, peak_at = 0.0, math.inf
    for o in spec_obs:
        ratio = builder.control_per_abscissa(o.x_quantity, g)
        need = max(need, float(np.max(o.x)) * ratio)
        peak_at = min(peak_at, float(o.x[np.argmax(o.y)]) * ratio)
    return need, peak_at


def _final_control(spec_obs, g, f_over_E, f_over_E_min, builder):
    """Normalised final CMOD of a specimen's runs and the number of steps, from the measured range of its
    observations: the range is covered down to the smallest f_t/E the bounds allow (but at most
    CONTROL_MARGIN times below the start), with at least STEPS_TO_PEAK increments up to the measured peak at
    the starting f_t/E, STEPS..MAX_STEPS in all."""
    b0 = max(f_over_E_min, f_over_E / CONTROL_MARGIN) / EPS_REF
    need, peak_at = _measured_range(spec_obs, g, builder)
    # a builder may run past the measured range (a crack path grows after a record that stops at the peak)
    final = need / b0 * builder.PATH_EXTENSION
    lo, hi = builder.STEPS_RANGE or (STEPS, MAX_STEPS)
    steps = int(np.clip(math.ceil(STEPS_TO_PEAK * final * (f_over_E / EPS_REF) / max(peak_at, 1e-12)), lo, hi))
    return final, steps


# The ramp checked at the base fit. The ramp above is sized at the dataset's starting values; a fit that moves
# f_t/E or l_ch far from them (a notched beam run blind: l_ch moved ~7x, the peak at the first of 150 increments)
# leaves the fitted model's peak within the first increments of it, resolved by one or two secant steps. Fewer
# than this many increments up to the fitted model's peak and the specimen's ramp is sized again from the fitted
# parameters and the base fit redone on it (once). Half of STEPS_TO_PEAK: the starting ramp aims at 12 or more,
# and a fit that lands within a factor 2 of the start keeps it (and its runs, already in the cache).
MIN_FITTED_PEAK_INCREMENTS = STEPS_TO_PEAK // 2


def _ramp_from_fit(final, steps, load, need_fitted, steps_range):
    """The ramp (final control, steps) sized from the fitted model, or None when the ramp at the starting values
    already resolves it.

    final, steps: the specimen's ramp (normalised control, increments); load: the fitted base model's normalised
    load at each of its steps (SimCurve.load); need_fitted: the measured range at the fitted f_t/E (normalised).
    The fitted model's peak control x_p = i_p·final/steps (i_p: the increment of its largest load) gets
    STEPS_TO_PEAK increments, at most the range's upper end; where that is too few for the whole ramp, the ramp is
    shortened to CONTROL_MARGIN times the measured range at the fitted f_t/E (never below the range itself, never
    longer than before). A model still rising at the ramp's end has no peak to size from: None."""
    load = np.asarray(load, float)
    i_p = int(np.argmax(load))
    if i_p >= MIN_FITTED_PEAK_INCREMENTS or i_p >= len(load) - 1:
        return None
    lo, hi = steps_range
    x_p = max(i_p, 1) * final / steps
    new_final = min(final, max(CONTROL_MARGIN * need_fitted, x_p * hi / STEPS_TO_PEAK))
    new_final = float(f"{new_final:.6g}")     # (the case text, the cache key, free of round-off)
    new_steps = int(np.clip(math.ceil(STEPS_TO_PEAK * new_final / x_p), lo, hi))
    return new_final, new_steps


def _resize_ramps(problem, theta, obs, specimens, geoms, models, builder, model_at_ramp, log):
    """Each specimen whose fitted base model peaks within its ramp's first MIN_FITTED_PEAK_INCREMENTS increments
    gets the ramp sized from the fitted parameters (_ramp_from_fit): its model (and geometry) replaced in `models`
    and `geoms`, which the problem reads, and the change recorded in its run_control (report.json). Returns the
    specimens resized."""
    mat, _ = problem.split(theta, None)
    b_fit = (mat["tensile_strength"] / mat["young_modulus"]) / EPS_REF
    l_ch = problem.l_ch(theta)
    out = []
    for spec in specimens:
        m = models[spec]
        c = m.normalised(l_ch, {})
        if isinstance(c, Infeasible):
            continue
        need, _ = _measured_range([o for o in obs if o.specimen == spec], geoms[spec], builder)
        new = _ramp_from_fit(m.final_control, m.steps, c.load, need / b_fit, builder.STEPS_RANGE or (STEPS, MAX_STEPS))
        if new is None:
            continue
        i_p = int(np.argmax(c.load))
        g, models[spec] = model_at_ramp(spec, new)
        g.run_control["sized_from_fit"] = {
            "starting_steps": m.steps, "starting_final_cmod_normalised": m.final_control,
            "fitted_peak_increment_on_starting_ramp": i_p,
            "fit_on_starting_ramp": {k: float(v) for k, v in theta.items()},
            "reason": f"the base fit's model peaked at increment {i_p} of the ramp sized at the starting values "
                      f"(fewer than {MIN_FITTED_PEAK_INCREMENTS}): ramp sized again from the fitted parameters, "
                      f"base fit redone on it"}
        geoms[spec] = g
        log(f"  {spec}: the base fit ({report.fmt_theta(theta)}) peaks at increment {i_p} of {m.steps}: ramp sized "
            f"from the fit, {new[1]} increments to {new[0]:.4g} (was {m.steps} to {m.final_control:.4g}); base fit "
            "redone")
        out.append(spec)
    return out


def _path_results(ds, problem, geoms, theta, effect, anchor):
    """The crack-path comparison of a parameter set: for each measured path, the main simulated crack
    (metrics.crack_polyline from the notch tip nearest the path's start) and its deviation (mm) and
    initial kink angle (deg from the notch direction) against the measured one. None without paths."""
    if not ds.paths:
        return None
    r = problem.predict(theta, effect, anchor)
    if isinstance(r, Infeasible):
        return None
    out = []
    for name, path in ds.paths.items():
        spec = path.specimen or next(iter(ds.specimens))
        out.append(metrics.compare_path(ds, name, path, problem.last_curves.get(spec), geoms.get(spec)))
    return out


EXACT_RUN_S = 0.5   # mean CPU time of a run [s] below which candidates use exact curves (see run_loop)
IDENTIFIED_GAIN = selection.IDENTIFIED_GAIN   # (defined and justified there; it blocks a selection)


def node_of(l_ch: float) -> float:
    """The l_ch grid node nearest to l_ch (simulate.LOG_LCH_STEP)."""
    return 10 ** (round(math.log10(l_ch) / LOG_LCH_STEP) * LOG_LCH_STEP)


def _same_node(a: float, b: float) -> bool:
    return abs(math.log10(a / b)) < 1e-9


def _refit_anchored(problem, e, ctx, anchor, starts, tried=None):
    """Refit with the effect as an increment at the node `anchor`; while the refit's l_ch moves to another
    node, re-anchor there and refit (at most 3 times). Returns the refit with the lowest calibration objective
    and its anchor, not the last one (a refit at a new anchor starts from the previous one and can end worse),
    each refit's objective taken with the increment at its own l_ch node, where the candidate is then evaluated
    (an objective at an anchor far from the refit's l_ch rests on a wrong increment and would favour it). Every
    refit also starts from the given starts (the effect switched off). The starts themselves are candidates too,
    each at its own l_ch node: with the effect switched off they are the base model, so the refit kept is never
    worse than the base model on the calibration points (a refit that moved to another node can be: its increment
    there differs from the one it was fitted with). tried: a list the anchors fitted at are appended to."""
    best = None
    first = list(starts)
    for st in first:
        node = node_of(problem.l_ch(st))
        objective = problem.objective(st, e, node)
        if best is None or objective < best[0]["objective"]:
            best = ({"theta": dict(st), "objective": objective, "evaluations": 1, "converged": True}, node)
    for _ in range(3):
        f = problem.fit(e, starts=starts, anchor=anchor)
        if tried is not None:
            tried.append(anchor)
        moved = node_of(problem.l_ch(f["theta"]))
        same = _same_node(moved, anchor)
        objective = f["objective"] if same else problem.objective(f["theta"], e, moved)
        if best is None or objective < best[0]["objective"]:
            best = (dict(f, objective=objective), moved)
        if same:
            break
        anchor = moved
        starts = [f["theta"]] + first
    return best


def _lch_nodes_in_bounds(problem) -> tuple:
    """(lowest, highest) l_ch grid node the base parameters' bounds reach (l_ch = E·G_f/f_t² is monotonic in each,
    so its extremes are at corners of the bounds' box)."""
    free = problem.material.free
    values = []
    for corner in range(2 ** len(free)):
        th = {p.name: (p.hi if corner >> i & 1 else p.lo) for i, p in enumerate(free)}
        values.append(problem.l_ch({**{p.name: p.start for p in free}, **th}))
    return node_of(min(values)), node_of(max(values))


def _walk_anchors(problem, e, ctx, best, starts, tried, search=None):
    """The anchored refit's local search over its anchor: from the node of the best refit's l_ch, a refit anchored at
    each neighbouring l_ch node (one grid step up and down, within the nodes the bounds reach) not fitted at yet; the
    walk moves to the lower objective (each with the increment at its own l_ch node, as _refit_anchored compares
    them) and stops where neither neighbour lowers it. Why: a refit is drawn to its anchor, where its increment is
    exact, and elsewhere rests on an increment at the wrong brittleness, so a refit anchored far from the truth
    settles near its anchor and the re-anchoring of _refit_anchored never leaves it (a 3PB beam 10 modules deep
    with a 2-module slot planted at f_t = 3 MPa, l_ch = 0.2 m, base fit 0.7·f_t: the refits anchored at the base
    fit's and the starting values' nodes, 0.40 and 0.32 m, ended at w = 2.0 modules, f_t = 2.26 MPa, calibration
    RMS 0.036, against the 1 % noise at the truth's own node; the walk: 0.25, 0.20 m, w = 2.04 modules, f_t =
    3.00 MPa, RMS 0.010). It finds a local minimum of the objective over the nodes only: _scan_anchors looks
    further. A walk the budget stops keeps the best refit so far (the one without the walk at worst) and says so in
    `search` (a dict, see _anchored_search). Returns (best refit, its anchor)."""
    lo, hi = _lch_nodes_in_bounds(problem)
    step = 10 ** LOG_LCH_STEP
    while True:
        node = node_of(problem.l_ch(best[0]["theta"]))
        better = None
        for nb in (node / step, node * step):
            nb = node_of(nb)
            if nb < lo * (1 - 1e-9) or nb > hi * (1 + 1e-9) or any(_same_node(nb, t) for t in tried):
                continue
            try:
                fa = _refit_anchored(problem, e, ctx, nb, [best[0]["theta"]] + list(starts), tried)
            except budget_mod.BudgetExhausted as x:
                if search is not None:
                    search.update(finished=False, stopped=f"walk at {nb:.4g} m: {x}")
                return best
            if fa[0]["objective"] < (better or best)[0]["objective"]:
                better = fa
        if better is None:
            return best
        best = better


# The anchored refit's coarse scan (_scan_anchors): every ANCHOR_SCAN_STRIDE-th l_ch node of the bounds, counted
# from the walk's node. The walk itself tried that node's neighbours, so with a stride of 2 every node of the bounds
# is then a node fitted at or the neighbour of one, and the walk from the best scanned node reaches its neighbours.
# A stride of 1 would fit at every node: the product grid's runs, what the anchored path exists to avoid.
ANCHOR_SCAN_STRIDE = 2
# How far from the walk's node the scan looks [decades of l_ch]. What it looks for is the node an effect's pull moved
# the base fit away from: in blind runs on synthetic beams the base fit's f_t came out 21–41 % low, and l_ch =
# E·G_f/f_t² then 1.6–2.9x high, at most 0.46 decade (the mixed_mode pair of tests/loop/test_anchored_refit.py:
# 0.82·f_t, 0.17 decade). Half a decade covers that with four scanned nodes at most, where the whole bounds (two
# decades) made ten; a base fit further off is beyond it. It bounds where the scan looks, not what the scan costs:
# the discs' self-tests took about twice as long with the scan either way, so it is off by default (run_loop).
ANCHOR_SCAN_RADIUS = 0.5


def _scan_nodes(node, lo, hi, stride=ANCHOR_SCAN_STRIDE) -> list:
    """The scan's anchors: the l_ch nodes k·stride grid steps from `node` (k ≠ 0) within [lo, hi], coarse to fine:
    the multiples of the largest power of 2 first (so that a scan the budget stops is still spread over the bounds),
    at each level the nearer before the farther, the lower l_ch first."""
    k_lo = math.ceil(round(math.log10(lo / node) / LOG_LCH_STEP, 6))
    k_hi = math.floor(round(math.log10(hi / node) / LOG_LCH_STEP, 6))
    ks = [k for k in range(k_lo, k_hi + 1) if k and k % stride == 0]

    def level(k):   # the exponent of the largest power of 2 dividing k / stride
        m = abs(k) // stride
        return (m & -m).bit_length()
    ks.sort(key=lambda k: (-level(k), abs(k), k))
    return [node_of(node * 10 ** (k * LOG_LCH_STEP)) for k in ks]


# How l_ch = E·G_f/f_t² follows each base parameter (the exponent), in the order in which one is chosen to carry it
# (_refit_in_cell): G_f if it is fitted, else E, else f_t.
_LCH_CARRIERS = (("fracture_energy", 1.0), ("young_modulus", 1.0), ("tensile_strength", -2.0))
CELL_COORDINATE = "log10_lch_in_cell"


def _refit_in_cell(problem, e, node, starts, tried):
    """A refit anchored at `node` with its l_ch held in the node's cell (within half a grid step of it,
    simulate.LOG_LCH_STEP), where the increment at the node is exact or nearly: the fit's coordinates are the other
    parameters and log10(l_ch/node) in [−half, half], one base parameter (the first fitted of _LCH_CARRIERS) following
    from them; where its bounds stop it, the next fitted one of _LCH_CARRIERS takes the rest (each clipped to its
    bounds). Its objective is then that of the node itself; a refit free to move its l_ch goes where the increment,
    wrong away from its anchor, looks best. Returns (refit, node) as _refit_anchored does; a plain anchored refit
    where no fitted parameter moves l_ch."""
    free = {p.name: p for p in problem.material.free}
    carriers = [(free[k], k_exp) for k, k_exp in _LCH_CARRIERS if k in free]
    tried.append(node)
    if not carriers:
        return dict(problem.fit(e, starts=starts, anchor=node)), node
    cp = carriers[0][0]
    half = 0.5 * LOG_LCH_STEP * (1 - 1e-6)      # (inside: node_of gives the cell's own node)
    cell = effects_mod.Param(CELL_COORDINATE, "log10", -half, half, start=0.0)

    def to_problem(th):
        out = {k: v for k, v in th.items() if k != CELL_COORDINATE}
        out.setdefault(cp.name, cp.start)
        target = node * 10 ** th.get(CELL_COORDINATE, 0.0)
        for p, exponent in carriers:
            ratio = target / problem.l_ch(out)
            if abs(math.log(ratio)) < 1e-12:
                break
            out[p.name] = min(max(out[p.name] * ratio ** (1.0 / exponent), p.lo), p.hi)
        return out

    def to_view(th):
        out = {k: v for k, v in th.items() if k != cp.name}
        out[CELL_COORDINATE] = min(max(math.log10(problem.l_ch(th) / node), -half), half)
        return out

    view = copy.copy(problem)
    view.parameters = lambda effect: [p for p in problem.parameters(effect) if p.name != cp.name] + [cell]
    view.objective = lambda theta, effect, anchor=None, part="calibration": problem.objective(
        to_problem(theta), effect, anchor, part)
    f = view.fit(e, starts=[to_view(st) for st in starts], anchor=node)
    return dict(f, theta=to_problem(f["theta"])), node


def _scan_anchors(problem, e, ctx, best, starts, tried, search):
    """The anchored refit's global search over its anchor, after the walk: at each node of _scan_nodes around the
    walk's result not fitted at yet, a refit held in that node's l_ch cell (_refit_in_cell), from the given starts
    (the effect switched off; not from the walk's result, which would draw the refit back to it); if one has a lower
    objective than the walk's result (each with the increment at its own node, as _refit_anchored compares them),
    the walk again from it. Why: the objective over the nodes can have a local minimum on a plateau between the
    base fit's node and the truth's, where the walk stops; and a refit anchored at a node but free to move its l_ch
    goes where the increment, wrong away from its anchor, looks best (tests/loop/test_anchored_refit.py --case
    mixed_mode: a centred and an eccentric notched beam, `test` lattice, s_d = 0.707 planted, base fit 0.82·f_t at
    the node 0.32 m. Free refits anchored at 0.25 and 0.16 m moved to 0.32 and 0.40 m, objectives 1.34e-3 and
    2.19e-3 there, against 1.22e-3 at 0.32 m: the walk stopped there at s_d 1.05. Held in their cells: 1.22e-3 at
    0.32 m, 1.21e-3 at 0.25 m, 1.03e-4, the noise's, at the truth's 0.20 m, 7.6e-4 at 0.16 m, 1.8e-3 at 0.13 m).
    The walk's result is kept unless a scanned refit beats it, so where the walk already reached the best node the
    candidate is unchanged (its runs are more). A scan the budget stops keeps the best refit so far and says so in
    `search`. Returns (best refit, its anchor)."""
    lo, hi = _lch_nodes_in_bounds(problem)
    walked = best
    centre = node_of(problem.l_ch(best[0]["theta"]))
    reach = 10 ** (ANCHOR_SCAN_RADIUS * (1 + 1e-9))
    for node in _scan_nodes(centre, max(lo, centre / reach), min(hi, centre * reach)):
        if any(_same_node(node, t) for t in tried):
            continue
        try:
            fa = _refit_in_cell(problem, e, node, list(starts), tried)
        except budget_mod.BudgetExhausted as x:
            search.update(finished=False, stopped=f"scan at {node:.4g} m: {x}")
            return best
        search["scanned"].append(node)
        if fa[0]["objective"] < best[0]["objective"]:
            best = fa
    if best is not walked:
        search["improved_by_scan"] = True
        best = _walk_anchors(problem, e, ctx, best, starts, tried, search)
    return best


# The share of what a candidate's ledger has left after its walk that the scan (and a walk from its result) may
# spend. The rest stays for the parts after the candidates, which get only what the candidates left (the selected
# candidate's check on a finer lattice among them: without it the selection is blocked, selection.lattice_error_blocks);
# a scan over a wide l_ch range (two decades: ten nodes) would otherwise take a candidate's whole share every time.
ANCHOR_SCAN_SHARE = 0.5


def _spending_at_most(meter, share):
    """A context in which the thread's ledger (budget.Meter.current) may spend at most `share` of what it has left;
    a run beyond it raises BudgetExhausted there. Outside it the ledger is as it was (its allowance, and `refused`
    where only the smaller allowance refused a run: the candidate itself was not stopped)."""
    led = meter.current() if meter is not None else None
    if led is None:
        return contextlib.nullcontext()

    @contextlib.contextmanager
    def limited():
        full, refused = led.allowance_s, led.refused
        led.allowance_s = led.spent_s + share * max(0.0, full - led.spent_s)
        try:
            yield
        finally:
            led.allowance_s, led.refused = full, refused
    return limited()


def _enters_by_increment(e, ctx) -> bool:
    """Whether the effect changes the simulated case (shape keys: an increment at an anchor node); one acting through
    the material or the gauges alone (compliance, size_effect, support_friction, ...) gives the same curves at every
    anchor, and a scan of anchors would only add base runs at the nodes scanned."""
    p = {q.name: q.start if q.start is not None else q.lo for q in e.params(ctx)}
    p.update(e.neutral(ctx))
    return bool(e.shape(p, ctx))


def _anchored_search(problem, e, ctx, first, starts, scan_limit=contextlib.nullcontext, scan=True,
                     no_scan="none: the effect does not change the simulated case, its curves are the same at every "
                             "anchor"):
    """The candidate's refit on the anchored path: a refit at each first anchor (first: [(node, its starts)], the
    lower objective kept), the walk from it (_walk_anchors), the coarse scan and a walk from the scan's best if it is
    lower (_scan_anchors). starts: those of the walk and the scan (the base fit, the effect switched off). Returns
    (refit, its anchor, search) with search = {"anchors": the nodes fitted at, in order; "scanned": the scan's;
    "improved_by_scan"; "finished": False with "stopped" where the budget stopped the walk or the scan (the best
    refit so far is kept)}; a budget exhausted at the first anchors is raised (the candidate is not finished).
    scan_limit(): the context the scan runs in (_spending_at_most: its share of the budget); scan False: no scan
    (an effect that does not enter by an increment, _enters_by_increment)."""
    tried, seen, f = [], [], None
    for a0, st0 in first:
        if any(_same_node(a0, t) for t in seen):
            continue
        seen.append(a0)
        fa = _refit_anchored(problem, e, ctx, a0, st0, tried)
        if f is None or fa[0]["objective"] < f[0]["objective"]:
            f = fa
    search = {"anchors": tried, "scanned": [], "improved_by_scan": False, "finished": True}
    f = _walk_anchors(problem, e, ctx, f, starts, tried, search)
    if not scan:
        search["scan"] = no_scan
    elif search["finished"]:
        with scan_limit():
            f = _scan_anchors(problem, e, ctx, f, starts, tried, search)
    return f[0], f[1], search


def _evaluate(problem: Problem, theta: dict, effect, anchor=None):
    """Metrics of a parameter set: per observation, on calibration / held-out / whole, plus structure. The model
    is compared snap-tolerantly (metrics.model_near): a snap-through of the model (a jump of the load within one
    increment) a fraction of an increment early or late is no misfit, so a few points at a misplaced drop do not
    decide the score of a candidate (measured on a synthetic wedge-splitting test with nothing planted: the base
    model's held-out error was 0.076 with three such points, 0.011 compared this way, and `softening_shape` was
    selected for moving the drops). The fits compare strictly (model_at): the drops' positions carry information
    the fit needs (the beam self-test's grading and heterogeneity cases were lost when the fits used it too)."""
    r = problem.predict(theta, effect, anchor, snap_tolerant=True)
    if isinstance(r, Infeasible):
        return None
    ys, xy = r
    per = []
    all_res = []
    for o, y in zip(problem.obs, ys):
        res = y - o.y
        per.append({"observation": o.name, "specimen": o.specimen, "x": o.x_quantity,
                    "whole": metrics.curve_metrics(o, y),
                    "calibration": metrics.curve_metrics(o, y, o.calibration),
                    "held_out": metrics.curve_metrics(o, y, o.held_out),
                    "structure": metrics.structure(o.x, res, o.y, o.peak)})
        all_res.append(res)
    out = {"observations": per, "y_model": ys, "model_xy": xy}
    for part in ("calibration", "held_out", "whole"):
        v = problem.objective_from(ys, part)
        out[f"rms_{part}"] = math.sqrt(v) if np.isfinite(v) else None
    out["structured"] = any(p["structure"]["structured"] for p in per)
    return out


def _probe(model, l_ch):
    """Simulate (or find in the cache) the base model at the l_ch node nearest l_ch; returns (the run's measured
    cost {"cpu_s", "wall_s"}, as measured when it was simulated, and its cache key). An infeasible node (snap-back)
    moves to a 4x more ductile one, at most 4 times. A run cached before CPU times were kept gives ldem's wall
    time only (summary.json)."""
    import json
    for _ in range(5):
        node = node_of(l_ch)
        r = model.normalised(node, {})
        if not isinstance(r, Infeasible):
            text, _ = model._case(node, {})
            cost = budget_mod.measured_cost(model.runner.root, text)
            if "cpu_s" not in cost:
                with open(os.path.join(model.runner.root, budget_mod.run_key(text), "result", "summary.json")) as f:
                    cost = {"wall_s": float(json.load(f)["wall_seconds"])}
            return cost, budget_mod.run_key(text)
        l_ch *= 4.0
    raise UnsupportedError("the budget's probe run of the base model is infeasible (snap-back) at the "
                           "starting values and 4 more ductile l_ch nodes")


def _charging(meter, ledger):
    """Runs asked for inside the block are charged to the ledger (nothing without a budget)."""
    return meter.charging(ledger) if meter is not None else contextlib.nullcontext()


def _unfinished_report(ds, out_dir, resolution, choice, meter, exhausted, wall):
    """report.json / report.md when the budget does not hold the base fit: nothing was fitted, nothing scored."""
    import json
    rep = {"dataset": ds.name, "kind": ds.kind, "verdict": "not finished: the budget does not hold the base fit",
           "selected_effects": [], "lattice": {"resolution": resolution, "choice": choice},
           "budget": meter.record(),
           "not_finished": [{"name": "base fit", "reason": str(exhausted)}, {"name": "every candidate",
                                                                           "reason": "not started"}],
           "wall_time_s": round(wall, 1)}
    with open(os.path.join(out_dir, "report.json"), "w") as f:
        json.dump(rep, f, indent=1)
    L = [f"# Loop report: {ds.name} ({ds.kind})", "", f"**Verdict: {rep['verdict']}.**", ""]
    L += budget_mod.not_finished_md(rep)
    if choice and choice.get("mode") == "auto":
        L += [budget_mod.describe(choice) + ".", ""]
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(L))
    return rep


# The lattice error (`_lattice_error`): the base model's curves at the fitted parameters on the chosen lattice
# and on the next finer one (or, where there is none or the budget cannot hold it, the next coarser), their
# difference extrapolated to the chosen lattice's own error as if the error were C·Lc^LATTICE_ERROR_ORDER
# (Richardson): e(Lc) = |y(Lc) − y(Lc')| / |1 − (Lc'/Lc)^p|. Order 1: a lattice's peak load and softening
# converge no faster than linearly in Lc where the notch tip and the process zone span a few modules (a higher
# order would give a smaller estimate; 1 errs large).
LATTICE_ERROR_ORDER = 1.0
# The lattice error's runs may take at most this share of the budget the base fit left (else the coarser lattice
# is tried): the candidates keep the rest.
LATTICE_ERROR_SHARE = 0.5


def _lattice_error(problem, base, obs, specimens, geoms, resolution, model_for, mp, score_part, meter, log):
    """The discretisation error of the chosen lattice in the score's metric (RMS / peak on the score part's
    points, root of the mean over curves of the mean square), and the base fit's E, f_t, G_f refitted on the other
    lattice at the fitted l_ch (runs at the same l_ch nodes only; E, f_t scale exactly). Returns the record for
    report.json; "lattice_error" None if no other lattice could be run within the budget."""
    from scipy.optimize import minimize
    i = budget_mod.RESOLUTIONS.index(resolution)
    others = [r for r in (budget_mod.RESOLUTIONS[i + 1:i + 2] + budget_mod.RESOLUTIONS[max(0, i - 1):i])]
    theta = base["theta"]
    l_ch = problem.l_ch(theta)
    rec = {"lattice_error": None, "order": LATTICE_ERROR_ORDER, "tried": []}
    for other in others:
        pairs = {s: model_for(s, other) for s in specimens}
        runs = sum(len(pairs[s][1].runs_for(l_ch, {})) for s in specimens)
        need = sum(len(pairs[s][1].runs_for(l_ch, {})) * pairs[s][1].runner.cost_s for s in specimens) \
            if meter is not None else 0.0
        if meter is not None and need > LATTICE_ERROR_SHARE * meter.remaining_s():
            rec["tried"].append({"resolution": other, "runs": runs, "modelled_s": round(need, 3),
                                 "reason": f"not run: its {runs} run(s) need {need:.3g} s (modelled), more than "
                                           f"{LATTICE_ERROR_SHARE:g} x the {meter.remaining_s():.3g} s the base fit left"})
            continue
        led = meter.ledger(f"lattice error ({other})", need) if meter is not None else None
        other_geoms = {s: g for s, (g, _) in pairs.items()}
        per_newton = {o.name: problem.models[o.specimen].builder.ordinate_factor(o.y_quantity, other_geoms[o.specimen])
                      for o in obs}
        ctx = effects_mod.Context(problem.ctx.kind, obs, problem.ctx.materials, other_geoms,
                                  ordinate_per_newton=per_newton, loading=problem.ctx.loading)
        other_problem = Problem(obs, {s: m for s, (_, m) in pairs.items()}, mp, ctx)
        try:
            with _charging(meter, led):
                here, there = problem.predict(theta, None), other_problem.predict(theta, None)
                if isinstance(there, Infeasible) or isinstance(here, Infeasible):
                    rec["tried"].append({"resolution": other, "reason": "infeasible (snap-back) on that lattice"})
                    continue
                refit = _refit_at_lch(other_problem, theta, mp, l_ch, minimize)
        except budget_mod.BudgetExhausted as e:
            rec["tried"].append({"resolution": other, "reason": f"not finished: {e}"})
            continue
        tot, n, diffs = 0.0, 0, {}
        for o, y0, y1 in zip(obs, here[0], there[0]):
            m = o.held_out if score_part == "held_out" else o.calibration
            if not m.any():
                continue
            ratio = other_geoms[o.specimen].spacing / geoms[o.specimen].spacing
            factor = abs(1.0 - ratio ** LATTICE_ERROR_ORDER)
            d = float(np.sqrt(np.mean(((y1[m] - y0[m]) / o.peak) ** 2)))
            diffs[o.name] = {"difference": d, "spacing_ratio": ratio, "error": d / factor}
            tot += (d / factor) ** 2
            n += 1
        err = math.sqrt(tot / n) if n else None
        props = {}
        for k in ("young_modulus", "tensile_strength", "fracture_energy"):
            v0 = theta.get(k, mp.fixed.get(k))
            v1 = refit["theta"].get(k, v0) if refit else None
            props[k] = {resolution: v0, other: v1, "relative_change": (v1 / v0 - 1.0) if v0 and v1 else None}
        rec.update({"_problem": other_problem, "_base_other": (refit or {}).get("theta", theta),
                    "lattice_error": err, "other_resolution": other, "part": score_part, "observations": diffs,
                    "method": ("finer lattice" if budget_mod.RESOLUTIONS.index(other) > i else "coarser lattice")
                              + f", Richardson with order {LATTICE_ERROR_ORDER:g} (loop/ldemloop/run.py _lattice_error)",
                    "base_properties": props,
                    "refit": None if refit is None else {"objective": refit["objective"], "l_ch_fixed": l_ch,
                                                         "varied": refit["varied"]}})
        log(f"  lattice error of {resolution} (against {other}): {err:.4f} of the peak; base fit on {other} at the "
            f"same l_ch: " + ", ".join(f"{k} {100 * v['relative_change']:+.1f} %" for k, v in props.items()
                                       if v["relative_change"] is not None))
        return rec
    log(f"  lattice error of {resolution}: not estimated ({'; '.join(t['reason'] for t in rec['tried']) or 'no other lattice'})")
    return rec


def _refit_at_lch(problem, theta, mp, l_ch, minimize, effect=None, anchor=None):
    """The base parameters refitted on another lattice with l_ch held: E and/or f_t (those fitted), G_f following
    as l_ch·f_t²/E if it is fitted (if G_f is known and one of E, f_t is, l_ch cannot be held: no refit). Only the
    runs of the l_ch nodes already run are needed. None if there is nothing to vary. With an effect (and its
    anchor): the candidate's model, its own parameters held."""
    free = {p.name for p in mp.free}
    fixed = mp.fixed
    varied = [k for k in ("young_modulus", "tensile_strength") if k in free]
    if "fracture_energy" not in free:
        if varied != ["young_modulus", "tensile_strength"]:
            return None
        varied = ["young_modulus"]      # f_t follows from E at the known G_f and the held l_ch

    def at(u):
        th = dict(theta)
        for k, x in zip(varied, u):
            th[k] = theta[k] * math.exp(x)
        E = th.get("young_modulus", fixed.get("young_modulus"))
        if "fracture_energy" in free:
            th["fracture_energy"] = l_ch * th.get("tensile_strength", fixed.get("tensile_strength")) ** 2 / E
        else:
            th["tensile_strength"] = math.sqrt(E * fixed["fracture_energy"] / l_ch)
        return th

    r = minimize(lambda u: problem.objective(at(u), effect, anchor), np.zeros(len(varied)), method="Nelder-Mead",
                 options={"xatol": 1e-4, "fatol": 1e-10, "maxfev": 400})
    return {"theta": at(r.x), "objective": float(r.fun), "varied": varied}


def _per_material(ds, mats, ldem, out_dir, jobs, resolution, cache_dir, log, only_effects, budget_min, event_steps,
                  lattice_error, t0, **options):
    """A dataset of several materials tested alike (e.g. a normal- and a high-strength series): the loop on each
    material's data alone (dataset.for_material), in OUT_DIR/<material>/, sharing the run cache and, under
    --resolution auto, the budget; OUT_DIR/report.json and report.md list the materials (report.write_materials).
    The materials share no parameter: each has its own E, f_t, G_f, candidates and verdict."""
    reps = {}
    for m in mats:
        sub = for_material(ds, m)
        log(f"{ds.name}: material {m} of {len(mats)} ({', '.join(sub.curves)})")
        reps[m] = run_loop(sub, ldem, os.path.join(out_dir, m), jobs, resolution, cache_dir or out_dir, log,
                           only_effects, None if budget_min is None else budget_min / len(mats), event_steps,
                           lattice_error, **options)
    return report.write_materials(out_dir, ds, reps, time.time() - t0)


def run_loop(dataset_dir, ldem, out_dir, jobs=2, resolution="auto", cache_dir=None, log=print,
             only_effects=None, budget_min=None, event_steps=False, lattice_error=False,
             bootstrap_draws=uncertainty.DEFAULT_DRAWS, forward_selection=False, candidate_curves=None,
             anchor_scan=False):
    """The whole loop on a dataset folder (or a loaded Dataset). Raises DatasetError / UnsupportedError (exit 2) or
    SimulationError (exit 1). Several materials: the loop on each (_per_material).
    resolution "auto": the finest lattice whose modelled loop time fits budget_min (budget.py; default
    budget.DEFAULT_BUDGET_MIN). budget_min: the loop starts no run its budget cannot hold (budget.Meter) and reports
    what it did not finish; None with an explicit resolution: no budget. lattice_error: estimate the chosen
    lattice's discretisation error (`_lattice_error`) and select a candidate only if its gain exceeds it (the
    command line's default; off here for the self-tests, whose synthetic data are made on the lattice fitted).
    bootstrap_draws: draws of the selection's bootstrap (uncertainty.py; 0: none). forward_selection: try further
    effects after the first, and pairs where none passes alone (forward.py; `--forward`). Off by default: each step
    refits up to three models of two or three effects on the union of their grids (a wedge-splitting trial with a
    softening kink planted made 934 runs with it, 184 without: validation/loop_blind/README.md).
    candidate_curves: "exact" or "anchored" imposes how the candidates' curves are made (the tests of each path on a
    cheap lattice; the command line's --candidate-curves); None or "auto": by the base fit's run time (EXACT_RUN_S).
    anchor_scan: on the anchored path, after the walk over anchors, the scan of the nodes within ANCHOR_SCAN_RADIUS
    (_scan_anchors; the command line's --anchor-scan). Off by default: it finds the truth's node where the walk
    stops on a plateau (tests/loop/test_anchored_refit.py --case mixed_mode), at about twice the candidates' runs
    (the discs' self-tests 118 → 227 s), which the suite's time cannot hold."""
    t0 = time.time()
    if candidate_curves == "auto":
        candidate_curves = None
    if candidate_curves not in (None, "exact", "anchored"):
        raise ValueError(f"candidate_curves = {candidate_curves!r}: give \"auto\" (or None), \"exact\" or \"anchored\"")
    if budget_min is None and resolution == "auto":
        budget_min = budget_mod.DEFAULT_BUDGET_MIN
    ds = dataset_dir if isinstance(dataset_dir, Dataset) else load_dataset(dataset_dir)
    builder = kind_of(ds.kind)
    if isinstance(builder, TableKind):
        if event_steps:
            log("  --event-steps: not used by this kind's own loop (its runs are strength tables)")
        # a kind with its own loop (tables of strengths, not curves): kind.TableKind
        return builder.run_loop(ds, ldem, out_dir, jobs=jobs, resolution=resolution, cache_dir=cache_dir, log=log,
                                only_effects=only_effects,
                                budget_min=budget_mod.DEFAULT_BUDGET_MIN if budget_min is None else budget_min)
    if not ds.curves and ds.paths:       # a path-only record: the path metric alone (path_only.py)
        from . import path_only
        return path_only.run(ds, builder, ldem, out_dir, jobs, resolution, cache_dir, log)
    obs = observations(ds, builder)
    mats = sorted({o.material for o in obs}, key=str)
    if None in mats:
        raise UnsupportedError(f"data.{next(o.name for o in obs if o.material is None)}: a curve gives its material "
                               "per row (material_column); the loop compares a curve with one material: give material")
    if len(mats) > 1:
        return _per_material(ds, mats, ldem, out_dir, jobs, resolution, cache_dir, log, only_effects, budget_min,
                             event_steps, lattice_error, t0, bootstrap_draws=bootstrap_draws,
                             forward_selection=forward_selection, candidate_curves=candidate_curves,
                             anchor_scan=anchor_scan)
    material = ds.materials[mats[0]]
    mp = material_params(material, mats[0], builder)
    os.makedirs(out_dir, exist_ok=True)
    runner = Runner(ldem, cache_dir or out_dir, jobs)
    start = dict(mp.fixed)
    start.update({p.name: p.start for p in mp.free})
    density = material["density"].value if "density" in material and material["density"].value else 2400.0
    specimens = sorted({o.specimen for o in obs})

    meter = None      # the budget (budget.Meter), once the cost unit is known

    def model_for(spec, res, ramp=None):
        """(geometry, SpecimenModel) of a specimen at a resolution; ramp: (final control, steps) sized from the
        fitted parameters (_ramp_from_fit) instead of the starting values."""
        g = builder.geometry(ds.specimens[spec], ds.loading_for(spec), res)
        lo = {p.name: p.lo for p in mp.free}
        hi = {p.name: p.hi for p in mp.free}
        ft_min = lo.get("tensile_strength", start["tensile_strength"])
        e_max = hi.get("young_modulus", start["young_modulus"])
        fc, steps = ramp or _final_control([o for o in obs if o.specimen == spec], g,
                                           start["tensile_strength"] / start["young_modulus"], ft_min / e_max,
                                           builder)
        g.run_control = {"steps": steps, "final_cmod_normalised": fc, "reference_E": E_REF,
                         "reference_peak_strain": EPS_REF}
        # every run of the model charged to the budget at its modelled cost (budget.py), before it starts
        run_by = (budget_mod.MeteredRunner(runner, meter, meter.unit * budget_mod.cost_count(int(np.prod(g.modules)),
                                                                                            steps))
                  if meter is not None else runner)
        return g, SpecimenModel(spec, builder, g, run_by, fc, steps, density, event_steps)

    def size_at(spec, res):
        g, m = model_for(spec, res)
        return int(np.prod(g.modules)), m.steps

    choice = None
    probe_keys = {}
    if budget_min is not None:
        # the cost unit from one probe per specimen: the base model at the starting values on the coarsest lattice
        start_lch = start["young_modulus"] * start["fracture_energy"] / start["tensile_strength"] ** 2

        def probe(s):
            cost, probe_keys[s] = _probe(model_for(s, budget_mod.RESOLUTIONS[0])[1], start_lch)
            return cost
        if resolution == "auto":
            resolution, choice, unit = budget_mod.pick(probe, size_at, specimens, budget_min, log)
        else:
            unit, probes = budget_mod.probe_unit(probe, size_at, specimens)
            choice = {"mode": "explicit", "chosen": resolution, "budget_min": budget_min, "unit_s": unit,
                      "probe": probes}
            log(f"  budget {budget_min:g} min at {resolution}: probe CPU "
                + ", ".join(f"{s} {p['cpu_s']:.2f} s" for s, p in probes.items()) + f" at {budget_mod.RESOLUTIONS[0]}")
        meter = budget_mod.Meter(60.0 * budget_min, unit)
    geoms, models = {}, {}
    for spec in specimens:
        geoms[spec], models[spec] = model_for(spec, resolution)
    per_newton = {o.name: builder.ordinate_factor(o.y_quantity, geoms[o.specimen]) for o in obs}
    ctx = effects_mod.Context(ds.kind, obs, ds.materials, geoms, ordinate_per_newton=per_newton,
                              loading={s: ds.loading_for(s) for s in specimens})
    problem = Problem(obs, models, mp, ctx)
    log(f"{ds.name}: kind {ds.kind}, {len(obs)} observation(s), fit {[p.name for p in mp.free]}, "
        f"Lc = {', '.join(f'{s}: {g.spacing:.4g} m' for s, g in geoms.items())}")

    base_ledger = meter.ledger("base fit", meter.budget_s) if meter is not None else None
    if meter is not None:
        # the probes were runs of the base model: charged to the base fit at their modelled cost
        with meter.charging(base_ledger):
            for s, k in probe_keys.items():
                meter.admit([(k, meter.unit * budget_mod.cost_count(*size_at(s, budget_mod.RESOLUTIONS[0])))])
    try:
        with _charging(meter, base_ledger):
            initial = _evaluate(problem, start, None)
            runs_before_base = len(runner.used)   # (a probe ran on the test lattice before)
            base = problem.fit(None, starts=problem.base_starts())
            resized = _resize_ramps(problem, base["theta"], obs, specimens, geoms, models, builder,
                                    lambda s, r: model_for(s, resolution, r), log)
            if resized:
                # the base fit again on the ramps sized from its result, from that result and the usual starts
                base = problem.fit(None, starts=[base["theta"]] + list(problem.base_starts()))
            base_eval = _evaluate(problem, base["theta"], None)
    except budget_mod.BudgetExhausted as e:
        log(f"  budget: the base fit is not finished ({e})")
        return _unfinished_report(ds, out_dir, resolution, choice, meter, e, time.time() - t0)
    if meter is not None:
        meter.paid |= set(base_ledger.costs)
    if base_eval is None:
        raise UnsupportedError("no feasible parameter set within the bounds (every run refused: snap-back)")
    held = base_eval["rms_held_out"]
    score_part = "held_out" if held is not None else "calibration"
    base_score = selection.score(base_eval[f"rms_{score_part}"], 0)
    log(f"  base fit: {report.fmt_theta(base['theta'])}, rms calibration {base_eval['rms_calibration']:.4f}, "
        f"held-out {held if held is None else round(held, 4)}, whole {base_eval['rms_whole']:.4f} "
        f"({base['evaluations']} evaluations, {len(runner.log)} runs)")

    base_lch = problem.l_ch(base["theta"])
    # Exact candidate curves when runs are cheap: the effect then enters by runs on the product grid of l_ch and
    # its own parameters (simulate.SpecimenModel.curve with anchor None) instead of as an increment at an anchor
    # node. The increment is first order in the l_ch the refit moves to, and misleads the refit when the base fit
    # lands far from the truth (validation/loop_blind: a wedge-splitting test with ψ = 0.3 planted, base f_t
    # +22 %: ψ = 0.87 found with the increment, 0.29999 exact). The product grid costs a few times the runs, so
    # it is used only when the base fit's runs took under EXACT_RUN_S each on average: their CPU time, whether
    # simulated now or found in the cache (the cost measured when they were simulated), so that the choice does not
    # depend on what other processes share the cores or on what an earlier loop left in the cache.
    runs_ok = [r["cpu_s"] for r in runner.used[runs_before_base:] if r.get("status") == "ok" and "cpu_s" in r]
    exact = bool(runs_ok) and float(np.mean(runs_ok)) < EXACT_RUN_S
    if candidate_curves is not None:
        exact = candidate_curves == "exact"
    if candidate_curves is not None:
        log(f"  candidates with {candidate_curves} curves (imposed by the caller)")
    elif exact:
        log(f"  candidates with exact curves (mean run {np.mean(runs_ok):.2f} s CPU < {EXACT_RUN_S} s)")
    elif runs_ok:
        log(f"  candidates with anchored curves (mean run {np.mean(runs_ok):.2f} s CPU >= {EXACT_RUN_S} s)")
    else:
        log("  candidates with anchored curves (no base run finished to time)")
    start_free = {p.name: p.start for p in mp.free}
    start_lch = problem.l_ch(start_free)
    chosen = [e for e in effects_mod.EFFECTS if only_effects is None or e.name in only_effects]

    # the lattice's own error, before the candidates (its runs are reserved first: a candidate is judged by it)
    lattice = (_lattice_error(problem, base, obs, specimens, geoms, resolution, model_for, mp, score_part, meter, log)
               if lattice_error else None)
    if meter is not None:
        for led in meter.ledgers[1:]:
            meter.paid |= set(led.costs)
    # each available candidate's share of the budget left (budget.py: equal shares, so that which candidates
    # finish does not depend on which thread asks for a run first)
    n_avail = sum(1 for e in chosen if e.available(ctx)[0])
    share = meter.remaining_s() / max(1, n_avail) if meter is not None else None
    not_finished = []

    def try_effect(e, extra_starts=()):
        ok, why = e.available(ctx)
        if not ok:
            return {"name": e.name, "available": False, "reason": why, "signature": e.signature}
        led = meter.ledger(e.name, share) if meter is not None else None
        try:
            with _charging(meter, led):
                return _try_effect(e, extra_starts)
        except budget_mod.BudgetExhausted as x:
            not_finished.append({"name": e.name, "reason": f"candidate stopped by the budget: {x}"})
            return {"name": e.name, "available": True, "finished": False, "signature": e.signature, "score": None,
                    "reason": f"not finished within the budget ({x})"}

    def _try_effect(e, extra_starts=()):
        try:
            # The effect enters as an increment at an l_ch node (simulate.SpecimenModel.curve). Two first
            # anchors: the base fit's node and the node of the dataset's starting values (a strong effect can
            # pull the base fit's l_ch far from the truth, and the increment is then computed at the wrong
            # brittleness); each refit starts with the effect switched off; the lower calibration objective
            # is kept; then the walk over anchors from the best one's node and, with anchor_scan, a coarse scan
            # of the nodes around it (_anchored_search).
            f, anchor, search = None, None, None
            if exact:   # exact curves: one refit from both starting points, no anchor
                f = problem.fit(e, starts=[{**base["theta"], **e.neutral(ctx)}, {**start_free, **e.neutral(ctx)}]
                                + list(extra_starts))
            else:
                first = [(node_of(lch), [{**st0, **e.neutral(ctx)}] + list(extra_starts))
                         for lch, st0 in ((base_lch, base["theta"]), (start_lch, start_free))]
                kw = ({"scan": _enters_by_increment(e, ctx)} if anchor_scan else
                      {"scan": False, "no_scan": "off (run_loop anchor_scan, --anchor-scan)"})
                f, anchor, search = _anchored_search(problem, e, ctx, first,
                                                     [{**base["theta"], **e.neutral(ctx)}] + list(extra_starts),
                                                     lambda: _spending_at_most(meter, ANCHOR_SCAN_SHARE), **kw)
                if not search["finished"]:
                    log(f"  {e.name}: the anchored search stopped by the budget ({search['stopped']}): the best refit "
                        "so far kept")
        except FeatureMissing as fm:
            return {"name": e.name, "available": False, "signature": e.signature,
                    "reason": f"this ldem binary lacks the feature: {fm}"}
        ev = _evaluate(problem, f["theta"], e, anchor)
        if ev is None:
            return {"name": e.name, "available": True, "reason": "no feasible fit", "score": None}
        k = len(e.params(ctx))
        _, eff = problem.split(f["theta"], e)
        return {"name": e.name, "available": True, "signature": e.signature, "added_parameters": k,
                "parameters": e.describe(eff), "raw_parameters": eff,
                "base_parameters": {p.name: f["theta"][p.name] for p in mp.free}, "_theta": f["theta"],
                "rms_calibration": ev["rms_calibration"], "rms_held_out": ev["rms_held_out"],
                "rms_whole": ev["rms_whole"], "lch_over_base_lch": problem.l_ch(f["theta"]) / base_lch, "anchor_lch": anchor,
                "anchor_search": search,
                "score": selection.score(ev[f"rms_{score_part}"], k),
                "structured": ev["structured"], "evaluations": f["evaluations"], "_eval": ev, "_effect": e}

    # scipy's Sobol generator (differential_evolution's init="sobol") loads its direction numbers into module
    # globals on first use, and a second thread starting its fit meanwhile reads them half loaded ("got differing
    # extents" from scipy.stats._sobol._initialize_v) and draws another population: load them here, once, before
    # the candidates' fits run in parallel threads (on the all-known K&R beam with compliance and softening_shape,
    # 2 of 3 concurrent executions fitted a different compliance before this line)
    qmc.Sobol(d=1, scramble=False)
    with ThreadPoolExecutor(max_workers=max(1, min(jobs, 2))) as pool:
        cands = list(pool.map(try_effect, chosen))

    def _combined(names, current=None):
        """[effects] the candidate of several effects at once (forward.py), annotated as selection.annotate does."""
        e = effects_mod.Combined([next(x for x in chosen if x.name == n) for n in names])
        # each part's own refit with the other parts switched off is a start: the model of several effects is then
        # never worse on the calibration points than any of its parts alone
        parts = [c for c in cands if c["name"] in names and c.get("_theta")] + ([current] if current else [])
        c = try_effect(e, [{**e.neutral(ctx), **p["_theta"]} for p in parts])
        if c.get("score") is None:
            return None
        c["bound_flags"] = bound_flags(problem.parameters(c["_effect"]), c["_theta"])
        c["elastic"] = selection.elastic_checks(obs, c["_eval"]["y_model"])
        return c
    not_finished.sort(key=lambda n: [e.name for e in chosen].index(n["name"]))
    # what follows (the base model re-checked at the candidates' base parameters, their flags, the crack paths) uses
    # the runs already made, and whatever it needs new is charged to what is left
    after_ledger = None
    if meter is not None:
        for led in meter.ledgers:
            meter.paid |= set(led.costs)
        after_ledger = meter.ledger("after the candidates", meter.remaining_s())
        meter.set_ledger(after_ledger)
    # The base model at the base parameters of every candidate's refit: a refit may have found a better
    # minimum of the base model itself; then that is the base fit (and "none" is scored there), so an effect
    # is never selected for a better optimisation of the base model.
    for c in cands:
        if c.get("base_parameters"):
            th = dict(c["base_parameters"])
            try:
                value = problem.objective(th, None)
            except budget_mod.BudgetExhausted as x:
                not_finished.append({"name": f"base model at the {c['name']} refit's base parameters",
                                     "reason": f"not evaluated: {x}"})
                continue
            if value < base["objective"]:
                base = dict(base, theta=th, objective=value, improved_by=c["name"])
    if base.get("improved_by"):
        base_eval = _evaluate(problem, base["theta"], None)
        base_score = selection.score(base_eval[f"rms_{score_part}"], 0)
        log(f"  base fit improved from the {base['improved_by']} refit: {report.fmt_theta(base['theta'])}")
    # Does the calibration part determine a candidate's parameters? Its refit's calibration RMS against the base
    # model's (both fitted on the same points): an effect that lowers it by less than IDENTIFIED_GAIN was fitted on
    # nothing the base model could not already match (e.g. a softening shape on a rising branch: its parameters
    # then trade against f_t and are arbitrary). Reported, not used by the selection: the held-out score still
    # says what the effect predicts.
    base_cal = base_eval["rms_calibration"]
    for c in cands:
        cal = c.get("rms_calibration")
        if c.get("score") is not None and cal and base_cal and math.isfinite(cal) and math.isfinite(base_cal):
            c["calibration_gain"] = base_cal / cal - 1.0
            c["identified_by_calibration"] = bool(c["calibration_gain"] >= IDENTIFIED_GAIN)
    for c in cands:
        if c.get("score") is not None:
            note = ""
            if c.get("identified_by_calibration") is False:
                note = "; identified by the calibration part: " + selection.calibration_note(c)
            log(f"  {c['name']}: {report.fmt_theta(c['raw_parameters'])} score {c['score']:.4f} "
                f"(base {base_score:.4f}){note}")
        else:
            log(f"  {c['name']}: {'not finished' if c.get('finished') is False else 'not available'}: "
                f"{c.get('reason')}")
    # bounds, elastic branch, resolution, unconverged runs (selection.annotate): flags, and what blocks a candidate
    def _unconverged(c):
        r = problem.predict(c["_theta"], c["_effect"], c["anchor_lch"]) if c else problem.predict(base["theta"], None)
        if isinstance(r, Infeasible):
            return (0, 0)
        # (unconverged, increments) of the run with the largest share of unconverged increments; the increments are
        # the rows with secant iterations (reactions.csv's row 0 is the initial state, with none)
        return max(((int(v.unconverged), int(np.count_nonzero(v.iterations))) for v in problem.last_curves.values()),
                   key=lambda t: t[0] / max(t[1], 1))
    if lattice is not None:
        # a candidate's gain in the score's metric against the lattice's own error (selection.lattice_error_blocks)
        base_rms = base_eval[f"rms_{score_part}"]
        for c in cands:
            if c.get("score") is not None:
                c["lattice_check"] = {"gain": base_rms - c[f"rms_{score_part}"], "part": score_part,
                                      "lattice_error": lattice["lattice_error"], "resolution": resolution}
    flags = selection.annotate(cands, mp.free, base["theta"], base_eval, obs, geoms, builder,
                               problem.l_ch(base["theta"]), params_of=lambda c: problem.parameters(c["_effect"]),
                               unconverged_of=_unconverged)
    for c in cands:
        if c.get("blocked_by") and selection.passes_score(base_score, c):
            log(f"  {c['name']}: passes the score but is not selected: {'; '.join(c['blocked_by'])}")
    for f in flags:
        log(f"  flag: {f['message']}")
    sel = selection.choose(base_score, cands)
    if (sel is not None and lattice is not None and lattice.get("lattice_error") is not None
            and budget_mod.RESOLUTIONS.index(lattice["other_resolution"]) > budget_mod.RESOLUTIONS.index(resolution)):
        # does the selected candidate's gain survive a refinement of the lattice? (Only where the other lattice is
        # the finer one: a coarser one is no test of it.) Its model and the base model there
        # (selection.lattice_error_blocks reads gain_other); if not, it is blocked and, as for any blocked best
        # candidate, none is selected
        c = next(c for c in cands if c["name"] == sel)
        other = lattice["other_resolution"]
        try:
            if meter is not None:
                meter.set_ledger(meter.ledger(f"{sel} on {other}", meter.remaining_s()))
            # both models with E, f_t refitted there at their own l_ch (scaling: no new l_ch node), the candidate's
            # own parameters held: the gain on the other lattice's held-out (or calibration) points
            from scipy.optimize import minimize
            op = lattice["_problem"]
            cand_theta = c["_theta"]
            fit_c = _refit_at_lch(op, cand_theta, mp, op.l_ch(cand_theta), minimize, c["_effect"], c["anchor_lch"])
            th_c = fit_c["theta"] if fit_c else cand_theta
            rb = op.predict(lattice["_base_other"], None)
            r = op.predict(th_c, c["_effect"], c["anchor_lch"])
            if isinstance(r, Infeasible) or isinstance(rb, Infeasible):
                c["lattice_check"]["gain_other"] = None
                c["lattice_check"]["other_note"] = f"infeasible (snap-back) on {other}"
            else:
                c["lattice_check"]["gain_other"] = (math.sqrt(op.objective_from(rb[0], score_part))
                                                    - math.sqrt(op.objective_from(r[0], score_part)))
            c["lattice_check"]["other_resolution"] = other
        except budget_mod.BudgetExhausted as x:
            c["lattice_check"]["gain_other"] = None
            c["lattice_check"]["other_note"] = f"not evaluated on {other} within the budget ({x})"
            not_finished.append({"name": f"{sel} on the {other} lattice", "reason": str(x)})
        finally:
            if meter is not None:
                meter.set_ledger(after_ledger)
        c["lattice_check"]["checked_other"] = True
        c["blocked_by"] = selection.blocks(c)
        log(f"  {sel} on the {other} lattice: gain {c['lattice_check'].get('gain_other')}"
            + (f" ({c['lattice_check']['other_note']})" if c["lattice_check"].get("other_note") else ""))
        sel = selection.choose(base_score, cands)
    # [effects] forward selection: further effects added to the chosen one, each cross-validated (forward.py)
    fwd = (forward.forward_select(sel, cands, base_score, _combined, log, try_pairs=bool(base_eval["structured"]))
           if forward_selection else {"selected": [sel] if sel else [], "model": None, "steps": []})
    if len(fwd["selected"]) > 1:
        cands.append(fwd["model"])
        sel = fwd["model"]["name"]
    after = next((c for c in cands if c["name"] == sel), None)
    after_eval = after["_eval"] if after else base_eval
    verdict = selection.verdict(sel, after_eval["structured"])
    log(f"  verdict: {verdict}")
    paths_before = _path_results(ds, problem, geoms, base["theta"], None, None)
    paths_after = (_path_results(ds, problem, geoms, after["_theta"], after["_effect"], after["anchor_lch"])
                   if after else paths_before)
    for label, pr in (("base", paths_before), ("selected", paths_after)):
        for p in pr or []:
            if p.get("predicted"):
                log(f"  crack path ({label}) {p['path']}: mean deviation {p['deviation_mm']['mean']:.2f} mm, "
                    f"max {p['deviation_mm']['max']:.2f} mm; kink {p.get('kink_angle_simulated_deg', float('nan')):.1f}"
                    f" deg (measured {p.get('kink_angle_measured_deg', float('nan')):.1f} deg)")
    rep = report.build(ds, obs, geoms, resolution, mp, start, initial, base, base_eval, base_score, score_part,
                       cands, sel, after, after_eval, verdict, runner, time.time() - t0, flags=flags)
    rep["lattice"]["choice"] = choice or {"mode": "explicit", "chosen": resolution}
    if lattice is not None:
        rep["lattice"]["error"] = report._clean(lattice)
    if meter is not None:
        meter.set_ledger(None)
        rep["budget"] = meter.record()
        rep["budget"]["measured_cpu_s"] = round(sum(r.get("cpu_s", 0.0) for r in runner.used), 2)
    rep["not_finished"] = not_finished
    # [effects] the effects named by forward selection, where a structured residual is and how much of the error
    # no mechanism accounts for (residual.py), the selection's stability under resampling (uncertainty.py)
    rep["selected_effects"] = fwd["selected"]
    rep["forward_selection"] = report._clean(fwd["steps"])
    if after_eval["structured"]:
        rep["unexplained"] = report._clean(residual.localise(obs, after_eval["y_model"], cands, paths_after))
        log("  " + residual.summary_line(rep["unexplained"]))
    if bootstrap_draws:
        contenders = [c for c in cands if c.get("score") is not None and c["score"] < base_score]
        rep["uncertainty"] = report._clean(uncertainty.bootstrap(problem, base["theta"], contenders, score_part,
                                                                 sel, bootstrap_draws, log=log))
        u = rep["uncertainty"]
        log(f"  bootstrap ({u['draws']} draws): {u['selected']} chosen in {100 * u['selected_frequency']:.0f} %"
            + (" of the draws: tentative" if u["tentative"] else " of the draws"))
    if paths_before is not None:
        rep["paths"] = {"base": report._clean(paths_before), "selected": report._clean(paths_after),
                        "note": "crack paths are held out; the stress-intensity factors along them are not "
                                "predicted (the lattice gives no K)"}
    report.write(out_dir, rep, obs, initial, base_eval, after_eval, sel, paths=(paths_before, paths_after))
    return rep
