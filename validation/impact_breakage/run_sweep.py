#!/usr/bin/python3
"""Impact breakage laboratory of Oladele et al. (2021) (SILC), reduced sweeps; prints the table.

usage: run_sweep.py LDEM [--out DIR] [--jobs 2] [--seeds 2] [--studies diameter,cracks,grade]
                         [--quick] [--levels-cracks 0,90,300] [--levels-grade 0,0.5,1]
                         [--radius-scale S] [--studies resolution --radius-scales 1,0.75,0.5]

Each run is silc.toml with the study's tables appended (a generated case file per run).  Per run:
peak plate force (reactions.csv wall_plate_force), broken bonds, fragments (summary.json
fracture.fragments, fragments = connected components of intact bonds), bonds broken by phase
(summary.json texture), wall time, ledger error.  Per level: mean and sd over seeds; for the crack
and grade studies the least-squares slope of peak force against FSA = ((L_min+L_max)/2)^2 N_c
(Oladele et al. 2021 eq. 3) and against the grade, with R^2.  --quick: a D = 5.1 mm specimen, one seed,
two levels per study (the ctest).

--radius-scale S packs every specimen with R -> S*R (silc.toml's 0.3-1.2 mm range; 1:4 kept).
The resolution study (--studies resolution) is the particle-size convergence check: at each S
of --radius-scales, the UCS check of ucs.toml (E and UCS from ucs_analysis.py) and the
D = 10.2 mm homogeneous impact (no cracks, no grains) over the same seeds.  The bond and contact
parameters stay the material values of the case files (see README.md for what that keeps
invariant and what it does not).

Oladele et al. (2021) reference figures (text of §3): peak force about 1.2 kN at grade 0 falling to 0.1 kN at
grade 100% (Fig. 17); peak force decreasing linearly with FSA (Fig. 15, no numbers in the text);
specimen of §2.2: D = 10.2 mm, L = 2D, calibrated E 1.8 GPa, UCS 27.9 MPa (Table 2)."""
import argparse
import concurrent.futures as cf
import csv
import json
import os
import re
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
BALL_R = 25.44e-3
CRACK_SIDE = (0.8e-3, 2.0e-3)  # Oladele et al. (2021) §2.3
GRAIN_SIZE = 2.5e-3            # our choice: the seed does not state its grain size
REF_GRADE = {0.0: 1200.0, 1.0: 100.0}  # N, Oladele et al. (2021) §3.2 text
OVERRIDES = []  # ldem run --set KEY=VALUE ... for every run (--set)
import ucs_analysis  # noqa: E402  (E and UCS of a ucs.toml run; next to this script, first on the module path)


def scale_radius(text, scale, scale_kt=False):
    """The packing range [R_min, R_max] of a case text times scale (the one `radius = [a, b]`);
    with scale_kt also the contacts' tangential stiffness k_t [N/m] (a spring stiffness of a
    geometrically similar packing scales with R, so k_t -> S*k_t keeps the contacts similar)."""
    if scale == 1.0:
        return text  # the case file as it is (the sweeps of README.md)
    pat = re.compile(r"^radius = \[([0-9.eE+-]+), ([0-9.eE+-]+)\]$", re.M)
    found = pat.findall(text)
    if len(found) != 1:
        raise ValueError(f"expected one 'radius = [R_min, R_max]' line, found {len(found)}")
    r0, r1 = (float(v) * scale for v in found[0])
    text = pat.sub(f"radius = [{r0:.6g}, {r1:.6g}]", text)
    if scale_kt:
        kt = re.compile(r"^tangential_stiffness = ([0-9.eE+-]+)$", re.M)
        if len(kt.findall(text)) != 1:
            raise ValueError("expected one 'tangential_stiffness = k_t' line")
        text = kt.sub(lambda m: f"tangential_stiffness = {float(m.group(1)) * scale:.6g}", text)
    return text


def ucs_text(seed, scale=1.0, scale_kt=False):
    base = open(os.path.join(HERE, "ucs.toml")).read()
    base = base.replace("seed = 1\n", f"seed = {seed}\n", 1)
    return scale_radius(base, scale, scale_kt)


def case_text(diameter, seed, cracks=0, grade=None, quick=False, interface=None, scale=1.0,
              scale_kt=False):
    base = scale_radius(open(os.path.join(HERE, "silc.toml")).read(), scale, scale_kt)
    length = 2.0 * diameter
    base = base.replace("radius = 5.1e-3, height = 20.4e-3",
                        f"radius = {diameter / 2:.6g}, height = {length:.6g}")
    base = base.replace("seed = 1\n", f"seed = {seed}\n", 1)
    base = base.replace("centre = [0.0, 0.0, 45.85e-3]",
                        f"centre = [0.0, 0.0, {length + BALL_R + 1e-5:.8g}]")
    if quick:
        base = base.replace("end_time = 2.5e-4", "end_time = 1.2e-4")
    extra = ""
    if cracks > 0:
        extra += (f"\n[particles.cracks]\ncount = {cracks}\nside = [{CRACK_SIDE[0]}, "
                  f"{CRACK_SIDE[1]}]\nseed = {seed}\n")
    if grade is not None:
        extra += (f"\n[particles.grains]\nsize = {GRAIN_SIZE}\ngrade = {grade}\n"
                  f"weak_factor = 0.5\nseed = {seed}\n")
        if interface is not None:
            extra += f"interface_factor = {interface}\n"
    # The tables must sit inside [particles]: insert before [particles.bond].
    return base.replace("[particles.bond]", extra.lstrip("\n") + "\n[particles.bond]", 1) \
        if extra else base


def run_case(ldem, out, tag, text):
    """Writes OUT/TAG/case_in.toml, runs it (one thread, niced, with the --set overrides) into
    OUT/TAG/run; returns (run folder, its summary.json, start time)."""
    d = os.path.join(out, tag)
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "case_in.toml")
    open(path, "w").write(text)
    t0 = time.time()
    p = subprocess.run(["nice", ldem, "run", path, "--out", os.path.join(d, "run"), "--threads",
                        "1"] + OVERRIDES, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{tag}: ldem failed\n{p.stderr[-2000:]}")
    run = os.path.join(d, "run")
    return run, json.load(open(os.path.join(run, "summary.json"))), t0


def run_ucs(ldem, out, tag, text):
    run, s, t0 = run_case(ldem, out, tag, text)
    young, ucs, eps = ucs_analysis.analyse(run)
    return {"tag": tag, "young": young, "ucs": ucs, "strain_peak": eps,
            "young_layer": ucs_analysis.layer_modulus(run),
            "particles": s["particles"]["count"], "bonds": s["particles"]["bonds"],
            "broken": s["broken_bars"], "steps": s["steps"], "wall": time.time() - t0,
            "error": s["energy"]["max_relative_balance_error"]}


def run_one(ldem, out, tag, text):
    run, s, t0 = run_case(ldem, out, tag, text)
    rows = list(csv.DictReader(open(os.path.join(run, "reactions.csv"))))
    t = np.array([float(r["time"]) for r in rows])
    f = np.array([float(r["wall_plate_force"]) for r in rows])
    frag = s.get("fracture", {}).get("fragments", {})
    masses = [m for m in frag.get("masses", []) if m > 0.0]
    total = sum(masses) if masses else 1.0
    return {"tag": tag, "peak": float(f.max()), "t_peak": float(t[f.argmax()]),
            "broken": s["broken_bars"], "bonds": s["particles"]["bonds"],
            "particles": s["particles"]["count"], "steps": s["steps"],
            "cut": s["particles"].get("bonds_not_created_by_cracks", 0),
            "fragments": [m / total for m in masses], "texture": s.get("texture"),
            "wall": time.time() - t0, "error": s["energy"]["max_relative_balance_error"],
            "time": t.tolist(), "force": f.tolist()}


def fit(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    a, b = np.polyfit(x, y, 1)
    r2 = 1.0 - np.sum((y - (a * x + b)) ** 2) / max(np.sum((y - y.mean()) ** 2), 1e-300)
    return a, b, r2


def mean_sd(values):
    x = np.asarray(values, float)
    return x.mean(), (x.std(ddof=1) if len(x) > 1 else 0.0)


def print_resolution(results, scales, out):
    """The particle-size convergence table: per radius scale S, the UCS check and the impact."""
    for r in results:
        if r["study"] == "ucs" and "young_layer" not in r:  # a results.json of an older version
            r["young_layer"] = ucs_analysis.layer_modulus(os.path.join(out, r["tag"], "run"))
    print("\nresolution (R -> S*R of 0.3-1.2 mm; mean / sd over seeds):")
    print("  S | D/(2R_max) | particles | E platens [GPa] | E layers [GPa] | UCS [MPa]"
          " | UCS ledger [%] | UCS run [s]"
          " | peak force [N] | broken bonds (share) | fragments | largest fragment"
          " | impact ledger [%] | impact run [s]")
    peaks = {}
    for v in scales:
        u = [r for r in results if r["study"] == "ucs" and r["level"] == v]
        m = [r for r in results if r["study"] == "resolution" and r["level"] == v]
        if not u or not m:
            continue
        e, el, ucs, pk = (mean_sd([r[k] for r in rs]) for k, rs in
                          (("young", u), ("young_layer", u), ("ucs", u), ("peak", m)))
        br = mean_sd([r["broken"] for r in m])
        share = np.mean([r["broken"] / r["bonds"] for r in m])
        nf = mean_sd([len(r["fragments"]) for r in m])
        big = mean_sd([r["fragments"][0] if r["fragments"] else 1.0 for r in m])
        peaks[v] = pk[0]
        print(f"  {v:g} | {10.2e-3 / (2 * 1.2e-3 * v):.2f}"
              f" | {np.mean([r['particles'] for r in m]):.0f}"
              f" | {e[0] / 1e9:.3f} / {e[1] / 1e9:.3f} | {el[0] / 1e9:.3f} / {el[1] / 1e9:.3f}"
              f" | {ucs[0] / 1e6:.2f} / {ucs[1] / 1e6:.2f}"
              f" | {100 * max(r['error'] for r in u):.3f} | {np.mean([r['wall'] for r in u]):.0f}"
              f" | {pk[0]:.0f} / {pk[1]:.0f} | {br[0]:.0f} / {br[1]:.0f} ({share:.3f})"
              f" | {nf[0]:.0f} / {nf[1]:.0f} | {big[0]:.3f} / {big[1]:.3f}"
              f" | {100 * max(r['error'] for r in m):.3f} | {np.mean([r['wall'] for r in m]):.0f}")
    if len(peaks) >= 2:
        s0, s1 = max(peaks), min(peaks)
        print(f"  peak force S = {s1:g} vs S = {s0:g}: {100 * (peaks[s1] / peaks[s0] - 1):+.1f} %"
              f" (Oladele et al. (2021): about {REF_GRADE[0.0]:.0f} N at 40,000 particles)")
    return all(r.get("young", 1.0) > 0 for r in results)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ldem")
    ap.add_argument("--out", default="/tmp/impact_breakage")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--studies", default="diameter,cracks,grade")
    ap.add_argument("--levels-diameter", default="7.65e-3,10.2e-3,12.75e-3")
    ap.add_argument("--levels-cracks", default="0,30,90,180,300")
    ap.add_argument("--levels-grade", default="0,0.1,0.25,0.5,0.75,1")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--interface-factor", type=float, default=None,
                    help="strength factor of bonds across two strong grains (default: 0.5)")
    ap.add_argument("--radius-scale", type=float, default=1.0,
                    help="pack with R -> S*R (silc.toml: 0.3-1.2 mm) in every study")
    ap.add_argument("--radius-scales", default="1,0.75,0.5",
                    help="the levels S of the resolution study")
    ap.add_argument("--scale-tangential-stiffness", action="store_true",
                    help="with the radius scale, also k_t -> S*k_t (default: k_t as in the case)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="an ldem run override for every run (UCS and impact), repeatable")
    ap.add_argument("--tabulate", action="store_true",
                    help="run nothing: print the tables of the results.json in --out")
    a = ap.parse_args()
    studies = a.studies.split(",")
    for kv in a.set:
        OVERRIDES.extend(["--set", kv])
    d0 = 5.1e-3 if a.quick else 10.2e-3
    seeds = 1 if a.quick else a.seeds
    lv_d = [float(v) for v in a.levels_diameter.split(",")]
    lv_c = [int(v) for v in a.levels_cracks.split(",")]
    lv_g = [float(v) for v in a.levels_grade.split(",")]
    if a.quick:
        lv_d, lv_c, lv_g = [d0], [0, 40], [0.0, 1.0]
    lv_s = [float(v) for v in a.radius_scales.split(",")]
    if not a.radius_scale > 0.0 or not all(v > 0.0 for v in lv_s):
        ap.error("radius scales must be > 0")
    sc, kt = a.radius_scale, a.scale_tangential_stiffness
    jobs = []
    for s in range(1, seeds + 1):
        if "diameter" in studies:
            jobs += [("diameter", d, s, case_text(d, s, quick=a.quick, scale=sc, scale_kt=kt))
                     for d in lv_d]
        if "cracks" in studies:
            jobs += [("cracks", n, s, case_text(d0, s, cracks=n, quick=a.quick, scale=sc,
                                                    scale_kt=kt))
                     for n in lv_c]
        if "grade" in studies:
            jobs += [("grade", g, s, case_text(d0, s, grade=g, quick=a.quick,
                                                interface=a.interface_factor, scale=sc,
                                                scale_kt=kt))
                     for g in lv_g]
        if "resolution" in studies:
            jobs += [("resolution", v, s, case_text(d0, s, quick=a.quick, scale=v, scale_kt=kt))
                     for v in lv_s]
            jobs += [("ucs", v, s, ucs_text(s, v, kt)) for v in lv_s]
    # The finest packings first (they take longest), so that the workers finish together.
    jobs.sort(key=lambda j: (j[1], j[0] != "ucs") if j[0] in ("resolution", "ucs") else (1e9,))
    t0 = time.time()
    results = []
    if a.tabulate:
        results = json.load(open(os.path.join(a.out, "results.json")))
        results = [r for r in results if r["study"] in studies + ["ucs"]]
        jobs = []
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futs = {ex.submit(run_ucs if st == "ucs" else run_one, a.ldem, a.out,
                          f"{st}_{lv:g}_s{s}", txt): (st, lv, s)
                for st, lv, s, txt in jobs}
        for fu in cf.as_completed(futs):
            st, lv, s = futs[fu]
            r = fu.result()
            r.update(study=st, level=lv, seed=s)
            results.append(r)
            if st == "ucs":
                print(f"  {r['tag']}: {r['particles']} particles, E {r['young'] / 1e9:.3f} GPa, "
                      f"UCS {r['ucs'] / 1e6:.2f} MPa, {r['wall']:.0f} s, "
                      f"ledger {100 * r['error']:.3f}%", flush=True)
                continue
            print(f"  {r['tag']}: peak {r['peak']:.0f} N at {1e6 * r['t_peak']:.0f} us, "
                  f"{r['broken']} broken, {len(r['fragments'])} fragments, "
                  f"{r['wall']:.0f} s, ledger {100 * r['error']:.3f}%", flush=True)
    if not a.tabulate:
        json.dump([{k: v for k, v in r.items() if k not in ("time", "force")} for r in results]
                  if "resolution" in studies else results,
                  open(os.path.join(a.out, "results.json"), "w"))
    ok = True
    print(f"\nimpact breakage ({'quick' if a.quick else 'reduced'} sweep, {len(results)} runs, "
          f"{a.jobs} jobs, {time.time() - t0:.0f} s)")
    if "resolution" in studies:
        ok = print_resolution(results, lv_s, a.out) and ok
    for st in studies:
        if st == "resolution":
            continue
        lv = sorted({r["level"] for r in results if r["study"] == st})
        print(f"\n{st}: level | runs | peak force mean / sd [N] | broken bonds | largest fragment"
              + (" | FSA [mm^2]" if st == "cracks" else "")
              + (" | broken in/next to weak phase | Oladele et al. (2021) [N]" if st == "grade" else ""))
        means = []
        for v in lv:
            rs = [r for r in results if r["study"] == st and r["level"] == v]
            pk = np.array([r["peak"] for r in rs])
            means.append(pk.mean())
            line = (f"  {v:g} | {len(rs)} | {pk.mean():.0f} / {pk.std(ddof=1) if len(rs) > 1 else 0:.0f}"
                    f" | {np.mean([r['broken'] for r in rs]):.0f}"
                    f" | {np.mean([r['fragments'][0] if r['fragments'] else 1 for r in rs]):.3f}")
            if st == "cracks":
                line += f" | {((CRACK_SIDE[0] + CRACK_SIDE[1]) / 2 * 1e3) ** 2 * v:.1f}"
            if st == "grade":
                def share(key, what):
                    out = []
                    for r in rs:
                        x = r["texture"][what]
                        tot = x["strong"] + x["interface"] + x["weak"]
                        out.append(x[key] / tot if tot else float("nan"))
                    return np.nanmean(out)
                line += (f" | weak phase {share('weak', 'broken'):.3f} of broken vs "
                         f"{share('weak', 'bonds'):.3f} of bonds; strong-grain interfaces "
                         f"{share('interface', 'broken'):.3f} vs {share('interface', 'bonds'):.3f}"
                         f" | {REF_GRADE.get(v, float('nan')):.0f}")
            print(line)
        if len(lv) >= 2 and st in ("cracks", "grade"):
            xs = [((CRACK_SIDE[0] + CRACK_SIDE[1]) / 2 * 1e3) ** 2 * v if st == "cracks" else v
                  for v in lv]
            slope, icpt, r2 = fit(xs, means)
            unit = "N/mm^2" if st == "cracks" else "N per unit grade"
            print(f"  linear fit of the means: slope {slope:.3g} {unit}, intercept {icpt:.0f} N, "
                  f"R^2 {r2:.3f}")
        if len(lv) >= 2 and st == "diameter":
            slope, icpt, r2 = fit(np.log(lv), np.log(means))
            print(f"  power law F ~ D^{slope:.2f} (R^2 {r2:.3f})")
    imp = [r for r in results if r["study"] != "ucs"]
    worst = max(r["error"] for r in imp) if imp else 0.0
    print(f"\nworst ledger error {100 * worst:.3f}% of the launch energy")
    ok = ok and worst < 0.01 and all(r["peak"] > 0 for r in imp)
    if a.quick:
        # The quick check: every run hits and breaks something, and the weak specimen
        # (grade 1) is weaker than the strong one (grade 0): the direction of Oladele et al. (2021) Fig. 17.
        g = {r["level"]: r["peak"] for r in results if r["study"] == "grade"}
        ok = ok and g[1.0] < g[0.0] and all(r["broken"] > 0 for r in results)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
