#!/usr/bin/python3
"""The GranOO study's refractory tests with ldem: Brazilian, compression, three-point bending.

    /usr/bin/python3 validation/refractory/run_study.py [--ldem build/app/ldem] [--out DIR]
        [--ucs 80e6] [--tiny] [--jobs 2] [--dimension 2|3]

Three failure models on the same 2D bonded-disc specimens (README.md):
  hillerborg  each bond's Rocha/Hillerborg softening law, micro parameters of the 2D calibration
              (validation/calibration/calibration.json: E_b, λ, σ_b; G_f tied to σ_b and R_max);
  stress_s000 elastic bonds + the stress criterion of the GranOO study (σ1 > σ_t or σ3 < −σ_c on each
              particle's virial stress) with the GranOO study's own limits σ_t = 13.5, σ_c = 200 MPa;
  stress_cal  the same criterion with σ_t calibrated on the Brazilian target (9.06 MPa, the GranOO study)
              and σ_c on the compressive-strength target --ucs (the GranOO study gives no number for it in
              its text: the default 80 MPa is a placeholder, not a measured value), by secant
              steps on ln σ (strength ∝ limit to first order), as the GranOO study calibrated its limits
              on these two tests; then the three-point bending test is the prediction.
--tiny: particles twice as large (R 0.5–2 mm), hillerborg and stress_s000 only, no calibration
(the ctest, < 60 s).  Prints the table and writes DIR/study.json; pictures (ldem's damage.png /
crack.svg) in each run's folder.
--dimension 3: the same three tests on 3D bonded spheres (*_3d.toml: disc Ø40 × 40 mm and
cylinder Ø50 × 50 mm between platens, bar 25 × 25 × 150 mm), micro parameters of the 3D
calibration (validation/calibration/calibration_3d.json); the stress criterion's σ_t is
calibrated on the Brazilian target alone (σ_c stays at the GranOO study's 200 MPa: no compressive
target exists, README), then compression and 3PB are predictions.  --tiny: spheres R 1.5–3 mm.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import h5py
import numpy as np

from ldemloop.ldemrun import first_peak, platens_at_contact

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

CALS = {d: json.load(open(os.path.join(ROOT, "validation", "calibration", f)))
        for d, f in ((2, "calibration.json"), (3, "calibration_3d.json"))}
CAL = CALS[2]

# The GranOO study (ACerS Bulletin, "Discrete element modeling — a promising method for refractory
# microstructure design"): the castable's macro properties and its reported errors.
SEED000 = {
    "E": 62.04e9, "nu": 0.25, "bts": 9.06e6,
    "sigma_t": 13.5e6, "sigma_c": 200e6,         # calibrated limits of the stress criterion
    "err_manual": {"brazilian": 0.097, "compression": 0.063, "bending": 0.0227},
    "err_auto": {"bending": 0.162, "compression": -0.29},  # AC: 3PB 16.2%, UCS 29.0% lower
}
GEOM = {"brazilian": {"D": 0.04, "t": 0.04}, "compression": {"W": 0.05, "t": 0.05},
        "bending": {"S": 0.125, "b": 0.025, "h": 0.025}}
# 3D: the compression specimen is the Ø50 × 50 mm cylinder (section π D²/4; W stands for D in
# the near-axis share), the disc and the bar as in 2D.
GEOMS = {2: GEOM | {"compression": GEOM["compression"] | {"area": 0.05 * 0.05}},
         3: GEOM | {"compression": {"W": 0.05, "area": math.pi * 0.05 ** 2 / 4}}}
TESTS = ("brazilian", "compression", "bending")
SOFTENING_RATIO = CAL["fixed"]["softening_ratio_longest_bond"]


def bond_table(kind, r_max, cal=CAL):
    p = cal["micro_parameters"]
    base = (f"young_modulus = {p['young_modulus']:.12g}, poisson_ratio = "
            f"{cal['fixed']['poisson_ratio']}, radius_factor = {p['radius_factor']:.12g}")
    if kind == "stress":
        return "particles.bond={ " + base + " }"
    # G_f = SOFTENING_RATIO σ_b² (2 R_max)/(2 E_b), the calibration's rule (calibrate.py).
    gf = SOFTENING_RATIO * p["tensile_strength"] ** 2 * 2 * r_max / (2 * p["young_modulus"])
    return ("particles.bond={ " + base + f", tensile_strength = {p['tensile_strength']:.12g}, "
            f"fracture_energy = {gf:.9g} }}")


def run(args, test, variant, limits=None, tag="", plots=False):
    if args.dimension == 3:
        return run_3d(args, test, variant, limits, tag, plots)
    r_max = 2e-3 if args.tiny else 1e-3
    sets = [bond_table("stress" if limits else "bond", r_max)]
    if limits:
        sets.append("particles.failure={ criterion = \"stress\", tensile_strength = "
                    f"{limits[0]:.9g}, compressive_strength = {limits[1]:.9g} }}")
    if args.tiny:
        sets.append(f"particles.radius=[{r_max / 4:g}, {r_max:g}]")
        if test == "bending":  # supports and nose one R_max (2 mm) + 1 mm deep and wide
            sets += ["node_sets.support_left.box={ min = [-0.0655, -0.0125, -1.0], max = "
                     "[-0.0595, -0.0095, 1.0] }",
                     "node_sets.support_right.box={ min = [0.0595, -0.0125, -1.0], max = "
                     "[0.0655, -0.0095, 1.0] }",
                     "node_sets.load.box={ min = [-0.003, 0.0095, -1.0], max = [0.003, 0.0125, "
                     "1.0] }"]
            if limits:  # the stress-criterion bar peaks at ≈ 0.3 ms (measured): half the run
                sets.append("solver.end_time=5e-4")
    return run_case(args, test, variant, os.path.join(HERE, test + ".toml"), sets, tag, plots,
                    limits)


PLATENS = {}
PLATEN_LOCK = threading.Lock()


def run_3d(args, test, variant, limits, tag, plots):
    """The 3D specimens (*_3d.toml): micro parameters of calibration_3d.json, spheres R 1–2 mm
    (tiny: 1.5–3 mm), platens placed at the packing (calibrate.platens_at_contact)."""
    cal = CALS[3]
    r_max = 3e-3 if args.tiny else 2e-3
    case = os.path.join(HERE, test + "_3d.toml")
    sets = [bond_table("stress" if limits else "bond", r_max, cal)]
    if limits:
        sets.append("particles.failure={ criterion = \"stress\", tensile_strength = "
                    f"{limits[0]:.9g}, compressive_strength = {limits[1]:.9g} }}")
    geo = []
    if args.tiny:
        geo.append(f"particles.radius=[{r_max / 2:g}, {r_max:g}]")
        if test == "bending":  # supports and nose one R_max (3 mm) + 2 mm wide, 3.5 mm deep
            geo += ["node_sets.support_left.box={ min = [-0.0675, -0.0125, -1.0], max = "
                    "[-0.0575, -0.009, 1.0] }",
                    "node_sets.support_right.box={ min = [0.0575, -0.0125, -1.0], max = "
                    "[0.0675, -0.009, 1.0] }",
                    "node_sets.load.box={ min = [-0.005, 0.009, -1.0], max = [0.005, 0.0125, "
                    "1.0] }"]
    if args.tiny and limits:
        # Shorter runs: the full 3D runs with the GranOO study's limits peaked at 0.06 ms (disc), 0.13
        # ms (cylinder), 0.44 ms (bar), measured.  (The tiny Hillerborg disc keeps 0.6 ms: at
        # 0.35 ms it had not split yet.)
        sets.append("solver.end_time=" + {"brazilian": "3.5e-4", "compression": "3e-4",
                                          "bending": "7e-4"}[test])
    sets += geo
    if test == "bending" and not limits and not args.tiny:
        # The Hillerborg bar still rose at 1 ms (2.49 kN, 26 broken bonds: G_f = 156 J/m² makes
        # the bar ductile at this size, README): twice the nose travel.
        sets.append("solver.end_time=2e-3")
    if test in ("brazilian", "compression"):
        # One packing run per specimen, shared by the runs of both pool threads (two threads
        # writing the same packing folder at once corrupted its results.h5).
        with PLATEN_LOCK:
            key = (case, tuple(geo))
            if key not in PLATENS:
                PLATENS[key] = platens_at_contact(args.ldem, case, args.out, geo)
        sets += PLATENS[key]
    res = run_case(args, test, variant, case, sets, tag + "_3d", plots, limits)
    if test == "bending" and not args.tiny and limits and res["peak_row"] > 0.9 * res["rows"]:
        # A bar whose maximum is in the last tenth of the run may not have failed yet (the
        # stress_ratio bar peaked at row 489 of 501, still rising): twice the nose travel, in a
        # folder of its own (so --reuse finds both runs).
        res = run_case(args, test, variant, case, sets + ["solver.end_time=2e-3"],
                       tag + "_3d_long", plots, limits)
    return res


def run_case(args, test, variant, case, sets, tag, plots, limits):
    out = os.path.join(args.out, f"{test}_{variant}{tag}")
    cmd = [args.ldem, "run", case, "--out", out, "--quiet",
           "--threads", "1"] + ([] if plots else ["--no-plots"])
    for s in sets:
        cmd += ["--set", s]
    summary = os.path.join(out, "summary.json")
    if args.reuse and os.path.exists(summary):
        # --reuse: a completed run of the same case with the same overrides is read, not rerun
        # (ldem is deterministic: the same inputs give the same bits).
        old = json.load(open(summary))
        if old.get("status") == "completed" and old.get("overrides") == sets and \
                (not plots or os.path.exists(os.path.join(out, "damage.png"))):
            return analyse(test, out, args.dimension) | {"wall_seconds": old["wall_seconds"],
                                                         "dir": out, "limits": limits,
                                                         "reused": True}
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True,
                       env=dict(os.environ, OMP_WAIT_POLICY="passive"))
    wall = time.time() - t0
    if p.returncode != 0:
        raise RuntimeError(f"ldem failed on {test} {variant}:\n{p.stderr}")
    return analyse(test, out, args.dimension) | {"wall_seconds": wall, "dir": out,
                                                 "limits": limits}


def analyse(test, d, dimension=2):
    r = np.genfromtxt(os.path.join(d, "reactions.csv"), delimiter=",", names=True)
    s = json.load(open(os.path.join(d, "summary.json")))
    g = GEOMS[dimension][test]
    if test == "bending":
        f = -r["load_y_force"]
    else:
        f = 0.5 * (r["wall_top_force"] + r["wall_bottom_force"])
    # The maximum, but for the 3D disc the first peak (calibrate.first_peak: the maximum before
    # the force first drops 3% below its running maximum), as in the 3D calibration: the split
    # disc's halves are crushed under the platens and the force rises again past the splitting
    # load.  (Not for the 3D bar: its load dips 4–15% at single break events on the rising
    # branch, measured, and the maximum is the failure.)
    i = first_peak(f) if dimension == 3 and test == "brazilian" else int(np.argmax(f))
    peak = float(f[i])
    if test == "brazilian":
        strength = 2 * peak / (math.pi * g["D"] * g["t"])
    elif test == "compression":
        strength = peak / g["area"]
    else:
        strength = 3 * peak * g["S"] / (2 * g["b"] * g["h"] ** 2)
    # Where the cracks are: the share of broken bonds (last snapshot) whose midpoint lies within
    # a tenth of the diameter / span of the loaded axis x = 0 (the GranOO study's Figs. 5 and 6: the
    # Brazilian disc splits along the loaded diameter, the bar cracks under the nose).  Bonds
    # spread evenly would give about 25% (disc) and 17% (bar, 2·S/10 of its 150 mm).
    # 3D: at the first snapshot at or after the peak (the crack at failure; the 3D disc is
    # crushed under the platens afterwards: the Hillerborg disc had 76% of its broken bonds
    # within D/10 at the snapshot after its peak and 46% at the end of the run, measured).
    with h5py.File(os.path.join(d, "results.h5"), "r") as h:
        ends = h["/bars/connectivity"][:]
        x = h["/geometry/reference_position"][:, 0]
        snap = -1
        if dimension == 3:
            after = np.nonzero(h["/snapshots/time"][:] >= r["time"][i] - 1e-12)[0]
            snap = int(after[0]) if len(after) else -1
        broken = h["/snapshots/max_strain"][snap] >= h["/bars/ultimate_strain"][:]
    mid = 0.5 * (x[ends[:, 0]] + x[ends[:, 1]])[broken]
    half = {"brazilian": g.get("D", 0) / 10, "compression": g.get("W", 0) / 10,
            "bending": g.get("S", 0) / 10}[test]
    near = float(np.mean(np.abs(mid) < half)) if len(mid) else 0.0
    broken_at = int(np.count_nonzero(broken))
    return {"peak_force": peak, "strength": strength, "peak_row": i, "rows": len(f),
            "max_force": float(np.max(f)),
            "broken_near_axis": near, "broken_at_share_snapshot": broken_at,
            "peak_on_last_rows": i >= len(f) - 3, "peak_time": float(r["time"][i]), "broken_bonds": s["broken_bars"],
            "bonds": s["bars"], "particles": s["particles"]["count"],
            "balance": s["energy"]["max_relative_balance_error"],
            "fracture_J": s["energy"]["fracture"], "steps": s["steps"]}


def secant(args, test, target, index, limits, log, tol=0.03, maxit=4):
    """Scale limits[index] until the test's strength is within tol of target (strength ∝ limit).
    index None: scale both limits by one factor (their ratio σ_c/σ_t kept)."""
    lim = list(limits)
    hist = []
    best = None
    for k in range(maxit):
        res = run(args, test, "cal" if index is not None else "calratio", tuple(lim),
                  tag=f"_{len(log)}")
        if best is None or abs(res["strength"] / target - 1) < abs(best[1]["strength"] / target - 1):
            best = (list(lim), res)
        log.append({"test": test, "limits": list(lim), "strength": res["strength"]})
        hist.append((math.log(lim[index or 0]), math.log(res["strength"])))
        err = res["strength"] / target - 1
        print(f"  calibrating on {test}: σ_t {lim[0] / 1e6:.3f} σ_c {lim[1] / 1e6:.2f} MPa → "
              f"{res['strength'] / 1e6:.3f} MPa ({err:+.1%})", flush=True)
        if abs(err) < tol:
            return lim, res, "reached"
        slope = 1.0
        if len(hist) >= 2 and abs(hist[-1][0] - hist[-2][0]) > 1e-9:
            slope = (hist[-1][1] - hist[-2][1]) / (hist[-1][0] - hist[-2][0])
        # The peak load of a brittle discrete specimen is a noisy function of the limit (a few
        # % from one break sequence to another): a measured slope outside [0.3, 2] is noise, and
        # the step uses the bound instead (strength rises with the limit).
        slope = min(max(slope, 0.3), 2.0)
        if k + 1 < maxit:
            for j in ([index] if index is not None else [0, 1]):
                lim[j] *= math.exp((math.log(target) - hist[-1][1]) / slope)
    # Not reached: the best limits evaluated (not a further, untested step).
    return best[0], best[1], f"max iterations, best {best[1]['strength'] / target - 1:+.1%}"


def pictures(results, dest, dimension):
    """Crack pictures of every run (post/plot_run.py, the damage.png route): the final snapshot
    and, 3D, the snapshot nearest the peak; halved (PIL) into dest/<test>_<model>[_3d][_peak].png."""
    from PIL import Image
    os.makedirs(dest, exist_ok=True)
    plot = os.path.join(ROOT, "post", "plot_run.py")
    sfx = "_3d" if dimension == 3 else ""
    for v, by_test in results.items():
        for t, r in by_test.items():
            subprocess.run([sys.executable, plot, r["dir"], "--quiet", "--times",
                            f"{r['peak_time']:.9g}"], check=True)
            for src, tag in (("damage.png", ""), ("damage_0.png", "_peak")):
                im = Image.open(os.path.join(r["dir"], src))
                # 64-colour palette: a tenth of the RGB file, the line drawing unchanged to the eye
                im.convert("RGB").resize((im.width // 2, im.height // 2), Image.LANCZOS).quantize(
                    64).save(os.path.join(dest, f"{t}_{v}{sfx}{tag}.png"), optimize=True)


def broken_txt(r, dimension):
    """Broken bonds at the end; 3D: also at the snapshot after the peak (where the share is)."""
    if dimension == 3:
        return f"{r['broken_at_share_snapshot']} at the peak, {r['broken_bonds']} at the end"
    return f"{r['broken_bonds']}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ldem", default=os.path.join(ROOT, "build", "app", "ldem"))
    ap.add_argument("--out", default=None, help="default /tmp/ldem_refractory[_3d]")
    ap.add_argument("--ucs", type=float, default=80e6,
                    help="compressive-strength target [Pa] (placeholder: the GranOO study gives none)")
    ap.add_argument("--tiny", action="store_true")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--reuse", action="store_true",
                    help="read completed runs with the same overrides from OUT instead of rerunning")
    ap.add_argument("--pictures", default=None, metavar="DIR",
                    help="write the crack pictures of every run into DIR (halved)")
    ap.add_argument("--dimension", type=int, choices=[2, 3], default=2,
                    help="2D bonded discs (*.toml) or 3D bonded spheres (*_3d.toml)")
    args = ap.parse_args()
    if args.out is None:
        args.out = "/tmp/ldem_refractory" + ("_3d" if args.dimension == 3 else "")
    os.makedirs(args.out, exist_ok=True)
    t0 = time.time()
    s000 = (SEED000["sigma_t"], SEED000["sigma_c"])
    results = {}
    with ThreadPoolExecutor(args.jobs) as pool:
        futs = {}
        for test in reversed(TESTS):  # the longest (bending) first
            # tiny: no Hillerborg compression (no peak: README); 3D tiny: no Hillerborg bar
            # either (at R 1.5–3 mm, G_f = 234 J/m², it does not fail within 1 ms)
            if not (args.tiny and (test == "compression" or
                                   (test == "bending" and args.dimension == 3))):
                futs[("hillerborg", test)] = pool.submit(run, args, test, "hillerborg", None,
                                                         "", not args.tiny)
            futs[("stress_s000", test)] = pool.submit(run, args, test, "stress_s000", s000, "",
                                                      not args.tiny)
        calib = {}
        if not args.tiny and args.dimension == 3:
            # 3D: σ_t on the Brazilian target alone, σ_c at the GranOO study's 200 MPa (no compressive
            # target with a source exists, README); compression and 3PB are then predictions.
            # Three secant steps show it (measured): the Brazilian strength saturates at 7.92 MPa
            # once σ_t no longer acts, crushing at σ_c = 200 MPa under the platens caps it; the
            # limits found are not run on the other tests.
            log = []
            lim, rb, st_b = secant(args, "brazilian", SEED000["bts"], 0, list(s000), log,
                                   maxit=3)
            calib = {"sigma_t": lim[0], "sigma_c": lim[1], "brazilian": st_b,
                     "compression": "not calibrated (the GranOO study's 200 MPa)", "rounds": 1,
                     "runs": log}
            # Second calibration: both limits × one factor (the GranOO study's ratio σ_c/σ_t = 14.8
            # kept), so that the compressive limit does not cap the Brazilian load (with σ_c =
            # 200 MPa the disc is crushed under the platens first, README).
            log_r = []
            lim_r, rr, st_r = secant(args, "brazilian", SEED000["bts"], None, list(s000), log_r)
            calib["ratio"] = {"sigma_t": lim_r[0], "sigma_c": lim_r[1], "brazilian": st_r,
                              "runs": log_r}
            for test in TESTS:
                futs[("stress_ratio", test)] = pool.submit(run, args, test, "stress_ratio",
                                                           tuple(lim_r), "", True)
        elif not args.tiny:
            # The two limits interact (crushing under the platens caps the Brazilian load, so
            # σ_c moves the Brazilian strength too): alternate the two secant searches until a
            # round starts with both tests within the tolerance (at most 2 rounds).
            log = []
            lim = list(s000)
            for rnd in range(2):
                before = len(log)
                lim, rb, st_b = secant(args, "brazilian", SEED000["bts"], 0, lim, log)
                lim, rc, st_c = secant(args, "compression", args.ucs, 1, lim, log)
                if len(log) - before == 2 and st_b == st_c == "reached":
                    break  # one run each: both within the tolerance at the same limits
            calib = {"sigma_t": lim[0], "sigma_c": lim[1], "brazilian": st_b,
                     "compression": st_c, "rounds": rnd + 1, "runs": log}
            for test in TESTS:
                futs[("stress_cal", test)] = pool.submit(run, args, test, "stress_cal",
                                                         tuple(lim), "", True)
        for key, f in futs.items():
            results.setdefault(key[0], {})[key[1]] = f.result()
    wall = time.time() - t0

    if args.dimension == 3:
        print(f"\nGranOO-study refractory tests, ldem 3D bonded spheres ("
              f"{'tiny, R 1.5–3 mm' if args.tiny else 'R 1–2 mm'}); {wall:.0f} s wall")
    else:
        print(f"\nGranOO-study refractory tests, ldem 2D bonded discs ({'tiny, R 0.5–2 mm' if args.tiny else 'R 0.25–1 mm'});"
              f" {wall:.0f} s wall")
    if calib.get("ratio"):
        c = calib["ratio"]
        print(f"stress criterion, both limits × one factor (stress_ratio): σ_t = "
              f"{c['sigma_t'] / 1e6:.3f} MPa, σ_c = {c['sigma_c'] / 1e6:.2f} MPa ({c['brazilian']})")
    if calib:
        print(f"stress criterion calibrated: σ_t = {calib['sigma_t'] / 1e6:.3f} MPa ({calib['brazilian']}),"
              f" σ_c = {calib['sigma_c'] / 1e6:.2f} MPa ({calib['compression']}); the GranOO study: 13.5 / 200 MPa")
    names = {"brazilian": "Brazilian σ_t = 2F/(πDt)",
             "compression": "compression F/(πD²/4)" if args.dimension == 3 else "compression F/(W t)",
             "bending": "3PB σ_f = 3FS/(2bh²)"}
    targets = {"brazilian": SEED000["bts"],
               "compression": args.ucs if calib and args.dimension == 2 else None,
               "bending": None}
    print("| test | model | peak force [kN] | strength [MPa] | vs target | broken bonds | share within"
          " 1/10 of the axis | max balance error | run [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for test in TESTS:
        for v in results:
            if test not in results[v]:
                continue
            r = results[v][test]
            tgt = targets[test]
            vs = f"{r['strength'] / tgt - 1:+.1%}" if tgt else "–"
            flag = " (peak on last rows)" if r["peak_on_last_rows"] else ""
            if r["max_force"] > 1.01 * r["peak_force"]:  # 3D: the force rose again later
                flag += f" (later max {r['max_force'] / 1e3:.3f} kN)"
            print(f"| {names[test]} | {v} | {r['peak_force'] / 1e3:.3f} | {r['strength'] / 1e6:.3f}{flag}"
                  f" | {vs} | {broken_txt(r, args.dimension)} / {r['bonds']} | {r['broken_near_axis']:.0%} |"
                  f" {r['balance']:.2%} |"
                  f" {r['wall_seconds']:.0f} |")
    print("targets: Brazilian 9.06 MPa (the GranOO study); compression "
          + (f"{args.ucs / 1e6:g} MPa (placeholder: the GranOO study gives no number)"
             if targets["compression"] else "none")
          + "; 3PB: prediction (the GranOO study gives only its errors: 2.27% with its calibrated criterion,"
          " 16.2% plug-and-play; Brazilian 9.7%, compression 6.3% with the calibrated criterion)")
    for v in results:
        if "bending" not in results[v]:
            continue
        b, f = results[v]["brazilian"], results[v]["bending"]
        print(f"  {v}: 3PB flexural / Brazilian strength = {f['strength'] / b['strength']:.3f}")
    json.dump({"results": results, "calibration": calib, "wall_seconds": wall,
               "tiny": args.tiny, "ucs_target": args.ucs, "seed000": SEED000,
               "dimension": args.dimension},
              open(os.path.join(args.out, "study.json"), "w"), indent=1)
    print(f"study: {os.path.join(args.out, 'study.json')}")
    if args.pictures:
        pictures(results, args.pictures, args.dimension)
    # Checks (the ctest runs --tiny): the ledger closes to 1% of the maximum external work
    #; the stress-criterion runs pass their peak (failure within the run); the
    # Hillerborg runs crack along the loaded axis: more than half of the Brazilian disc's broken
    # bonds within D/10 of it (twice an even spread) and more than a third of the bar's within
    # S/10 (twice an even spread).  (The stress criterion's cracks are not checked: with seed
    # 000's limits it crushes under the platens, README.md.)
    bad = [f"{v}/{t}: balance {r['balance']:.2%}" for v in results for t, r in results[v].items()
           if r["balance"] > 0.01]
    for v in results:
        for t, r in results[v].items():
            if v.startswith("stress") and (r["peak_on_last_rows"] or r["broken_bonds"] == 0):
                bad.append(f"{v}/{t}: no failure within the run")
            bound = {"brazilian": 0.5, "bending": 1.0 / 3.0}.get(t)
            if v == "hillerborg" and bound and r["broken_near_axis"] <= bound:
                bad.append(f"{v}/{t}: only {r['broken_near_axis']:.0%} of the broken bonds near x = 0")
    if bad:
        print("FAILED: " + "; ".join(bad))
        sys.exit(1)


if __name__ == "__main__":
    main()
