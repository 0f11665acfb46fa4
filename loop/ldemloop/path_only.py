"""The loop on a path-only record: a dataset with measured crack paths and no load curve (FORMAT.md §3.2, "Path-only
records").

A crack path is geometry. The runs scale exactly in E and f_t at fixed brittleness l_ch = E·G_f/f_t² (simulate.py)
and the path does not scale, so on a given lattice a path depends on l_ch (and the shape parameters) alone: it can
identify l_ch at most, never E, f_t or G_f separately. The loop therefore scans the l_ch nodes of the cache's grid
(simulate.LOG_LCH_STEP) within the range the material's bounds allow (at most MAX_NODES, evenly spread), runs the
base model at each (linear softening, homogeneous; on a ramp sized from the peak expected at the node, `node_ramp`,
and run again on a ramp twice as long while its crack is shorter than the measured path), and keeps the node whose
main simulated crack (metrics.compare_path: the broken bars connected to the notch tip) lies closest to the calibration paths: the
mean over them of the rms distance of the measured points to it, in mm. Held-out paths are compared at that node.
No candidate effect is tried (the effects are scored on curves). `report.json` → `record` = "path_only" and
report.md say all this, with the metric at every node scanned and whether the path told the nodes apart at all
(IDENTIFIED_SPREAD).
"""

from __future__ import annotations

import json
import math
import os
import time

import numpy as np

from . import metrics, report
from .errors import UnsupportedError
from .fit import material_params
from .simulate import EPS_REF, LOG_LCH_STEP, Infeasible, Runner, SpecimenModel

# At most this many l_ch nodes are scanned (13 nodes = 1.2 decades at the grid's 0.1 decade; a wider range is
# sampled evenly): one run each, and a path changes little between neighbouring nodes.
MAX_NODES = 13
# The first ramp of the run at a node: its peak control guessed at PEAK_GUESS × EPS_REF × D at the starting l_ch
# (D the specimen's characteristic size; the self-test's notched beam peaks at a CMOD of 5–6 ε0·D) and scaled to
# the node by Bažant's size-effect law (node_ramp), PEAK_INCREMENTS increments to it, the ramp END_RATIO times as
# long; a ramp is at most FINAL_CAP × ε0·D long and MAX_STEPS increments.
PEAK_GUESS = 5.0
PEAK_INCREMENTS = 36
END_RATIO = 4.0
FINAL_CAP = 2000.0
MAX_STEPS = 400
# The metric must differ by more than this fraction between the best and the worst node scanned for the path to
# have told the l_ch nodes apart (otherwise l_ch is reported as not identified by the path).
IDENTIFIED_SPREAD = 0.10


# A run's main crack must reach this fraction of the longest measured path of its specimen; a shorter one is redone
# on a ramp twice as long (the same increment), at most GROWTH_REDOS times: the measured path's far points would
# otherwise be compared with the end of a crack the run stopped growing.
GROWN_FRACTION = 0.95
GROWTH_REDOS = 3


def _tip(ds, spec, first):
    """The notch tip the first measured path of specimen spec starts from (metrics.notch_tip, as compare_path)."""
    path = next(p for p in ds.paths.values() if (p.specimen or first) == spec)
    return metrics.notch_tip(ds.specimens[spec].get("notches") or [], np.array([path.x[0], path.y[0]]))[0]


def lch_range(mp) -> tuple:
    """(smallest, largest, starting) l_ch = E·G_f/f_t² over the material's fixed values and fitted bounds."""
    lo = {p.name: p.lo for p in mp.free}
    hi = {p.name: p.hi for p in mp.free}
    st = {p.name: p.start for p in mp.free}
    lo.update(mp.fixed), hi.update(mp.fixed), st.update(mp.fixed)
    for k in ("young_modulus", "tensile_strength", "fracture_energy"):
        if k not in lo:
            raise UnsupportedError(f"materials: {k} is neither known nor fitted")
    return (lo["young_modulus"] * lo["fracture_energy"] / hi["tensile_strength"] ** 2,
            hi["young_modulus"] * hi["fracture_energy"] / lo["tensile_strength"] ** 2,
            st["young_modulus"] * st["fracture_energy"] / st["tensile_strength"] ** 2)


def scan_nodes(lmin: float, lmax: float) -> list:
    """The l_ch grid nodes within [lmin, lmax] (at least the one nearest their geometric mean), at most MAX_NODES."""
    i0 = math.ceil(math.log10(lmin) / LOG_LCH_STEP - 1e-9)
    i1 = math.floor(math.log10(lmax) / LOG_LCH_STEP + 1e-9)
    if i1 < i0:
        i0 = i1 = round(0.5 * (math.log10(lmin) + math.log10(lmax)) / LOG_LCH_STEP)
    idx = list(range(i0, i1 + 1))
    if len(idx) > MAX_NODES:
        idx = sorted({int(round(v)) for v in np.linspace(i0, i1, MAX_NODES)})
    return [10 ** (i * LOG_LCH_STEP) for i in idx]


def node_ramp(l_ch: float, l_start: float, size: float, steps_range) -> tuple:
    """(final control, steps) of the first run at l_ch: the peak control PEAK_GUESS·ε0·D expected at the starting
    l_ch, at l_ch by the size-effect law x_p(l_ch) = x_p(l_start)·sqrt((1 + D/l_start)/(1 + D/l_ch)) (nominal
    strength ∝ f_t/sqrt(1 + D/D0) with D0 ∝ l_ch, the control at the peak ∝ the peak load), the ramp END_RATIO·x_p
    in PEAK_INCREMENTS·END_RATIO increments (within the kind's range, if it bounds it). 6 significant digits: the
    case text (the cache key) is free of round-off."""
    x_p = PEAK_GUESS * EPS_REF * size * math.sqrt((1 + size / l_start) / (1 + size / l_ch))
    final = min(END_RATIO * x_p, FINAL_CAP * EPS_REF * size)
    lo, hi = steps_range or (1, MAX_STEPS)
    return float(f"{final:.6g}"), int(np.clip(round(PEAK_INCREMENTS * END_RATIO), lo, hi))


def run(ds, builder, ldem, out_dir, jobs=2, resolution="auto", cache_dir=None, log=print) -> dict:
    """The path-only loop on dataset ds (no curve); writes out_dir/report.json and report.md, returns the report."""
    t0 = time.time()
    if not getattr(builder, "reads_paths", False):
        raise UnsupportedError(f"kind {ds.kind}: the dataset has crack paths only, and this kind's builder does not "
                               "read a simulated crack path (no load curve to fit either)")
    mats = sorted({(p.material or next(iter(ds.materials))) for p in ds.paths.values()}, key=str)
    if len(mats) > 1:
        raise UnsupportedError("a path-only record of several materials: give one material per dataset")
    material = ds.materials[mats[0]]
    mp = material_params(material, mats[0], builder)
    choice = {"mode": "explicit", "chosen": resolution}
    if resolution == "auto":
        resolution = "test"
        choice = {"mode": "auto", "chosen": resolution,
                  "reason": "a path-only record has no load curve to size the cost model by: the coarsest lattice "
                            "(give --resolution for a finer one)"}
    density = material["density"].value if "density" in material and material["density"].value else 2400.0
    os.makedirs(out_dir, exist_ok=True)
    runner = Runner(ldem, cache_dir or out_dir, jobs)
    cal_names = {s.data for s in ds.split.calibration}
    held_names = {s.data for s in ds.split.held_out}
    specs = sorted({p.specimen or next(iter(ds.specimens)) for p in ds.paths.values()})
    lmin, lmax, lstart = lch_range(mp)
    geoms, sizes = {}, {}
    for spec in specs:
        g = builder.geometry(ds.specimens[spec], ds.loading_for(spec), resolution)
        sizes[spec] = builder.characteristic_size(g)
        final, steps = node_ramp(lstart, lstart, sizes[spec], builder.STEPS_RANGE)
        g.run_control = {"ramp": "per l_ch node (path_only.node_ramp), doubled while the crack is short",
                         "first_final_normalised": final, "first_steps": steps}
        geoms[spec] = g
    nodes = scan_nodes(lmin, lmax)
    measured_length = {spec: max(p.length for p in ds.paths.values() if (p.specimen or specs[0]) == spec)
                       for spec in specs}
    redone = []

    def grown(spec, lch, length):
        """The run at lch on its node's ramp, redone on a ramp twice as long (twice the increments, at most
        MAX_STEPS) at most GROWTH_REDOS times while its main crack is shorter than GROWN_FRACTION of the longest
        measured path of the specimen."""
        g = geoms[spec]
        final, steps = node_ramp(lch, lstart, sizes[spec], builder.STEPS_RANGE)
        cap = FINAL_CAP * EPS_REF * sizes[spec]
        c = None
        for attempt in range(GROWTH_REDOS + 1):
            c = SpecimenModel(spec, builder, g, runner, final, steps, density).normalised(lch, {})
            if isinstance(c, Infeasible) or c.path is None or final >= cap * (1 - 1e-6):
                return c
            sim = metrics.crack_polyline(c.path, _tip(ds, spec, specs[0]), link=g.spacing)
            if metrics.arc_length(sim)[-1] >= GROWN_FRACTION * length or attempt == GROWTH_REDOS:
                return c
            final = float(f"{min(2 * final, cap):.6g}")
            steps = min(2 * steps, (builder.STEPS_RANGE or (1, MAX_STEPS))[1])
            redone.append(lch)
        return c
    log(f"{ds.name}: kind {ds.kind}, path-only record ({len(ds.paths)} path(s), no load curve): scanning "
        f"{len(nodes)} l_ch node(s) {nodes[0]:.4g}–{nodes[-1]:.4g} m on the {resolution} lattice")
    scan = []
    for lch in nodes:
        curves = {spec: grown(spec, lch, measured_length[spec]) for spec in specs}
        if any(isinstance(c, Infeasible) for c in curves.values()):
            scan.append({"l_ch": lch, "feasible": False})
            continue
        res = [metrics.compare_path(ds, name, p, curves[p.specimen or specs[0]], geoms[p.specimen or specs[0]])
               for name, p in ds.paths.items()]
        if not all(r["predicted"] for r in res):
            raise UnsupportedError(f"kind {ds.kind}: " + next(r["reason"] for r in res if not r["predicted"])
                                   + " for this specimen (a centred notch in three-point bending: give notch_offset "
                                   "or notch_angle)")
        row = {"l_ch": lch, "feasible": True, "_paths": res,
               "calibration_rms_mm": float(np.mean([r["deviation_mm"]["rms"] for r in res if r["path"] in cal_names])),
               "held_out_rms_mm": (float(np.mean([r["deviation_mm"]["rms"] for r in res if r["path"] in held_names]))
                                   if any(r["path"] in held_names for r in res) else None),
               "end_load_over_peak": {s: float(c.load[-1] / np.max(c.load)) for s, c in curves.items()}}
        log(f"  l_ch {lch:.4g} m: calibration path rms {row['calibration_rms_mm']:.2f} mm")
        scan.append(row)
    ok = [r for r in scan if r["feasible"]]
    if not ok:
        raise UnsupportedError("no feasible l_ch node within the bounds (every run refused: snap-back)")
    best = min(ok, key=lambda r: r["calibration_rms_mm"])
    values = [r["calibration_rms_mm"] for r in ok]
    spread = (max(values) - min(values)) / max(min(values), 1e-12)
    identified = len(ok) > 1 and spread > IDENTIFIED_SPREAD
    # the nodes the path does not tell from the best (within IDENTIFIED_SPREAD of its metric): l_ch is fixed to
    # their range only
    tied = [r for r in ok if r["calibration_rms_mm"] <= best["calibration_rms_mm"] * (1 + IDENTIFIED_SPREAD) + 1e-9]
    interval = [tied[0]["l_ch"], tied[-1]["l_ch"]]
    on_end = len(ok) > 1 and (tied[0] is ok[0] or tied[-1] is ok[-1])
    verdict = ("path only: the crack path does not tell the l_ch nodes apart (l_ch not identified)" if not identified
               else f"path only: l_ch within {interval[0]:.4g}–{interval[1]:.4g} m on the crack path"
               + (" (at an end of the range scanned)" if on_end else "") if len(tied) > 1
               else "path only: l_ch fitted on the crack path" + (" (at an end of the range scanned)" if on_end else ""))
    rep = {
        "dataset": ds.name, "kind": ds.kind, "record": "path_only", "verdict": verdict,
        "metric": "crack path: rms distance of the measured points to the main simulated crack [mm] (metrics.compare_path)",
        "note": ("The dataset has crack paths and no load curve: the loop compares on the path metric only. A crack "
                 "path depends on the brittleness l_ch = E·G_f/f_t² alone (the runs scale exactly in E and f_t at "
                 "fixed l_ch; a path does not scale): E, f_t and G_f are not identified separately, and no candidate "
                 "effect is tried (effects are scored on curves)."),
        "fitted_base": {"characteristic_length": best["l_ch"]}, "l_ch_interval": interval,
        "l_ch_range": {"min": lmin, "max": lmax, "start": lstart},
        "identified": bool(identified), "metric_spread": spread, "best_on_range_end": bool(on_end),
        "scan": report._clean(scan),
        "paths": {"base": report._clean(best["_paths"]), "selected": report._clean(best["_paths"])},
        "selected_effects": [], "candidates": [],
        "lattice": {"resolution": resolution, "choice": choice, "log10_lch_grid_step": LOG_LCH_STEP,
                    "specimens": {s: g.describe() for s, g in geoms.items()}},
        "simulations": {"run": len(runner.log), "cache_hits": runner.cache_hits,
                        "ramps_doubled": len(redone)},
        "wall_time_s": round(time.time() - t0, 1),
    }
    with open(os.path.join(out_dir, "report.json"), "w") as f:
        json.dump(rep, f, indent=1)
    L = [f"# Loop report: {ds.name} ({ds.kind})", "", f"**Verdict: {verdict}.**", "",
         "**Path-only record**: " + rep["note"], "",
         f"Lattice: `{resolution}`" + (f" ({choice['reason']})" if "reason" in choice else "") + ".", "",
         f"l_ch range from the material's bounds: {lmin:.4g}–{lmax:.4g} m (start {lstart:.4g} m); best node "
         f"**l_ch = {best['l_ch']:.4g} m** (nodes within {IDENTIFIED_SPREAD:.0%} of its metric: "
         f"{interval[0]:.4g}–{interval[1]:.4g} m); the metric's spread over the nodes scanned: {spread * 100:.1f} %"
         + ("" if identified else f" (below {IDENTIFIED_SPREAD:.0%}: not identified)")
         + ("; an end of the range scanned is among them" if on_end else "") + ".", "",
         "| l_ch [m] | calibration rms [mm] | held-out rms [mm] |", "|---|---|---|"]
    for r in scan:
        if not r["feasible"]:
            L.append(f"| {r['l_ch']:.4g} | infeasible (snap-back) | |")
            continue
        h = "" if r["held_out_rms_mm"] is None else f"{r['held_out_rms_mm']:.2f}"
        L.append(f"| {r['l_ch']:.4g} | {r['calibration_rms_mm']:.2f} | {h} |")
    L += ["", "| path | part | mean [mm] | rms [mm] | max [mm] | kink simulated [deg] | kink measured [deg] |",
          "|---|---|---|---|---|---|---|"]
    for p in best["_paths"]:
        d = p["deviation_mm"]
        part = "calibration" if p["path"] in cal_names else "held out" if p["path"] in held_names else "unused"
        L.append(f"| {p['path']} | {part} | {d['mean']:.2f} | {d['rms']:.2f} | {d['max']:.2f} | "
                 f"{p.get('kink_angle_simulated_deg', float('nan')):.1f} | "
                 f"{p.get('kink_angle_measured_deg', float('nan')):.1f} |")
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    log(f"  {verdict}: l_ch = {best['l_ch']:.4g} m, calibration path rms {best['calibration_rms_mm']:.2f} mm")
    return rep
