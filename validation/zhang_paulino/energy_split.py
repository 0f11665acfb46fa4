#!/usr/bin/python3
"""Where Zhang–Paulino case 1's fracture energy goes, per lattice spacing: the bars that broke, and the bars that
softened without breaking (how many, how far from the crack, how much they spent).

    /usr/bin/python3 validation/zhang_paulino/energy_split.py LDEM [--modules 60,86,120,180,240,300] [--members 3]
                     [--out DIR] [--report energy_split.md]

Why: under the resolution study's `strong_jitter` rule (resolution_study.py: ε_p, G_f and l_ch fixed, node
jitter 0.25·Lc) the fracture energy per broken-bar area rises with refinement, 1.21 G_f at Lc = 0.05 mm to
1.91 G_f at 1/120 mm (resolution_study.md). A broken bar dissipates exactly its G_f·A_f (the fracture-area
calibration, docs/theory.md), so the excess above 1 is spent by bars that passed their peak strain and then
unloaded. This script measures that part and its spatial spread, to tell two explanations apart:
- the softened-but-unbroken bars fill a band of fixed physical width around the crack. Each such bar spends a
  part of its G_f·A_f, and a bar's G_f·A_f per unit volume is G_f·A_f/(Lc³) ∝ G_f/Lc (the crack-band scaling
  of the bar law: Bažant & Oh 1983, Mater. Struct. 16:155). The excess then grows as 1/Lc;
- the band is a fixed number of modules wide: the excess is then independent of Lc.

Each member is a strong_jitter member of the resolution study (same seeds, same overrides), run with only its
first and last snapshot. From its results.h5 the script recomputes every bar's dissipated energy from its
history variable ε_max and its law's columns (EA, L0, ε_p, ε_u: the bilinear law's envelope work up to ε_max
minus the energy the secant unloading returns; ½·EA·ε_p·ε_u·L0 for a broken bar) and checks the sum against
the ledger's fracture term (energy.csv), so the split is the law's own account. Distances: from each softened
bar's midpoint to the nearest broken bar's midpoint, in the plate's plane.

Cost: 18 members, about 500 CPU-seconds (most of it the 1/80 and 1/100 mm members).

Writes energy_split.md (the table) next to this script unless --report says otherwise; members run under --out
(default out/zhang_paulino_energy_split) and their results.h5 are deleted once read (unless --keep).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys

import h5py
import numpy as np

from ldemloop import ensemble

HERE = os.path.dirname(os.path.abspath(__file__))
# the study's case, spacings and rule overrides, from the script beside this one
_spec = importlib.util.spec_from_file_location("resolution_study", os.path.join(HERE, "resolution_study.py"))
rs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rs)

RULE = "strong_jitter"
# Two checks of the energy recomputed here from ε_max (the split is only as good as it):
# - the broken bars' sum against broken_bars.csv's dissipated_energy (ldem's own formula, the same bars): the
#   same numbers summed in another order, so 1e-9 relative; a wrong formula is off by tens of percent;
# - every bar's sum against summary.json's fracture_law, the same sum at the same state: 1e-9 relative too.
# The state is the final one, t_N. The history ε_max stored with it (results.h5's /state and last snapshot)
# is the committed one, the maximum over the positions x_0 … x_{N−1} at which forces were computed; the
# ledger's last row measures the bars at x_N as well (docs/results_format.md). So the strain at x_N, from the
# last snapshot's displacement, enters the history here; without it the sums differ by the last step's
# softening, 5e-5–9e-5 of the total on the Zhang–Paulino members.
BROKEN_TOLERANCE = 1e-9
LEDGER_TOLERANCE = 1e-9


def dissipated_energy(ea, l0, eps_p, eps_u, eps_max):
    """Energy the bilinear (Rocha) bar law has dissipated at history ε_max [J], per bar (arrays).
    Envelope: linear to (ε_p, EA·ε_p), then linear softening to zero force at ε_u; unloading is secant (to the
    origin), so the energy stored at ε_max is ½·F(ε_max)·ε_max·L0."""
    e = np.minimum(eps_max, eps_u)
    soft = e > eps_p
    f_max = np.where(soft, ea * eps_p * (eps_u - e) / (eps_u - eps_p), ea * e)
    envelope = np.where(soft, 0.5 * ea * eps_p ** 2 + ea * eps_p * ((eps_u - eps_p) ** 2 - (eps_u - e) ** 2)
                        / (2.0 * (eps_u - eps_p)), 0.5 * ea * e ** 2)
    return l0 * (envelope - 0.5 * f_max * e)


def member_split(member_dir):
    """The split of one member's fracture energy (a dict), from its results.h5 and energy.csv."""
    with h5py.File(os.path.join(member_dir, "results.h5"), "r") as h:
        law = h["/bars"].attrs.get("law", b"")
        law = law.decode() if isinstance(law, bytes) else str(law)
        if law and law != "rocha_bilinear":
            raise SystemExit(f"{member_dir}: bar law {law!r}; this script knows the bilinear one only")
        x = h["/geometry/reference_position"][:]
        conn = h["/bars/connectivity"][:].astype(np.int64)
        ea, l0 = h["/bars/stiffness"][:], h["/bars/rest_length"][:]
        eps_p, eps_u = h["/bars/peak_strain"][:], h["/bars/ultimate_strain"][:]
        area = h["/bars/fracture_area"][:]
        notch = h["/bars/initially_broken"][:].astype(bool)
        eps_max = h["/state/max_strain"][:]
        broke = h["/state/break_time"][:] >= 0.0
        last_time = float(h["/snapshots/time"][-1])
        u = h["/snapshots/displacement"][-1].reshape(-1, 3)
    with open(os.path.join(member_dir, "summary.json")) as f:
        energy = json.load(f)["energy"]
    if last_time != float(energy["time"]):
        raise SystemExit(f"{member_dir}: the last snapshot is at t = {last_time:g} s, the ledger's last row at "
                         f"{float(energy['time']):g} s; the split needs the final state's displacement")
    # the history as the ledger's last row has it: ε_max and the strain at the final positions x_N (a mirror
    # bar's two ends are one node, so its strain here is −1 and it keeps ε_max: should one soften in the last
    # step, the check against fracture_law would say so)
    xn = x + u
    strain_now = np.linalg.norm(xn[conn[:, 1]] - xn[conn[:, 0]], axis=1) / l0 - 1.0
    eps_max = np.maximum(eps_max, strain_now)
    # the ledger's fracture (work done on the bars minus what they store) and the law's account (Σ of the
    # bars' dissipated_energy(ε_max)); they differ by the scheme's numerical dissipation (docs/theory.md §6)
    ledger, law = float(energy["fracture"]), float(energy["fracture_law"])
    d = np.where(notch, 0.0, dissipated_energy(ea, l0, eps_p, eps_u, eps_max))
    listed = np.genfromtxt(os.path.join(member_dir, "broken_bars.csv"), delimiter=",", names=True)
    listed_energy = float(np.sum(np.atleast_1d(listed["dissipated_energy"]))) if listed.size else 0.0
    broken = broke & ~notch
    softened = (eps_max > eps_p) & ~broke & ~notch
    mid = 0.5 * (x[conn[:, 0], :2] + x[conn[:, 1], :2])
    if broken.any() and softened.any():
        from scipy.spatial import cKDTree
        dist, _ = cKDTree(mid[broken]).query(mid[softened])
    else:
        dist = np.zeros(0)
    w = d[softened]
    return {"ledger": ledger, "law": law, "law_recomputed": float(d.sum()), "broken_listed": listed_energy, "broken_energy": float(d[broken].sum()),
            "broken_area": float(area[broken].sum()), "softened_energy": float(w.sum()),
            "softened_bars": int(softened.sum()), "broken_bars": int(broken.sum()),
            # energy-weighted distance quantiles of the softened bars from the crack [m]
            "distance_50": _weighted_quantile(dist, w, 0.5), "distance_90": _weighted_quantile(dist, w, 0.9),
            # the softened bars' mean share of their own G_f·A_f (how far along the softening branch)
            "softened_fraction": float(w.sum() / max(1e-300, (0.5 * ea * eps_p * eps_u * l0)[softened].sum()))}


def _weighted_quantile(v, w, q):
    if not len(v):
        return float("nan")
    i = np.argsort(v)
    c = np.cumsum(w[i])
    return float(v[i][np.searchsorted(c, q * c[-1])])


def run_spacing(ldem, modules, n, out, jobs, keep=False):
    lc, sets = rs.spacing_sets(modules)
    rsets, perturb, _, _ = rs.rule_sets(RULE, lc)
    sets = sets + rsets + [f"output.snapshot_interval={rs.END_TIME!r}"]
    folder = os.path.join(out, f"Lc{lc * 1e3:.4f}")
    args = [rs.CASE, "--ldem", ldem, "--n", str(n), "--out", folder, "--jobs", str(jobs), "--no-plots"]
    for p in perturb:
        args += ["--perturb", p]
    for s in sets:
        args += ["--set", s]
    code = ensemble.main(args)
    if code != 0:
        raise SystemExit(f"ensemble at {modules} modules exited {code}")
    rows = []
    for m in sorted(os.listdir(folder)):
        p = os.path.join(folder, m)
        if m.startswith("member_") and os.path.isfile(os.path.join(p, "results.h5")):
            rows.append(member_split(p))
            for f in () if keep else ("results.h5", "results.xdmf", "checkpoint.h5"):
                if os.path.isfile(os.path.join(p, f)):
                    os.remove(os.path.join(p, f))
    return lc, rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ldem")
    ap.add_argument("--modules", default="60,86,120,180,240,300", help="modules across the 3 mm plate, comma-separated")
    ap.add_argument("--members", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default=os.path.join("out", "zhang_paulino_energy_split"))
    ap.add_argument("--report", default=os.path.join(HERE, "energy_split.md"))
    ap.add_argument("--keep", action="store_true", help="keep the members' results.h5")
    a = ap.parse_args()
    g = rs.FRACTURE_ENERGY
    table = []
    worst = worst_broken = 0.0
    for modules in (int(m) for m in a.modules.split(",")):
        lc, rows = run_spacing(os.path.abspath(a.ldem), modules, a.members, a.out, a.jobs, a.keep)
        for r in rows:
            worst = max(worst, abs(r["law_recomputed"] - r["law"]) / r["law"])
            worst_broken = max(worst_broken, abs(r["broken_energy"] - r["broken_listed"]) / r["broken_listed"])
        med = lambda k: float(np.median([r[k] for r in rows]))  # noqa: E731
        per_area = [r["ledger"] / (g * r["broken_area"]) for r in rows]
        law_per_area = [r["law"] / (g * r["broken_area"]) for r in rows]
        excess = [r["softened_energy"] / (g * r["broken_area"]) for r in rows]
        table.append((lc, len(rows), float(np.median(per_area)), float(np.median(law_per_area)),
                      med("broken_energy") / med("law"),
                      float(np.median(excess)), float(np.median([e * lc for e in excess])) * 1e3,
                      med("softened_bars") / med("broken_bars"), med("distance_50") / lc, med("distance_90") / lc,
                      med("distance_50") * 1e3, med("distance_90") * 1e3, med("softened_fraction")))
        print(f"Lc = {lc * 1e3:.4f} mm: {len(rows)} members, fracture energy / (G_f·A_broken) "
              f"{table[-1][2]:.3f} (law {table[-1][3]:.3f}), softened bars {table[-1][5]:.3f} of it", flush=True)
    ok = worst <= LEDGER_TOLERANCE and worst_broken <= BROKEN_TOLERANCE
    head = ("| Lc [mm] | members | fracture energy / (G_f·A): ledger | law | broken bars' share of the law's | "
            "softened bars / (G_f·A) | "
            "that × Lc [mm] | softened per broken bar | softened bars' distance from the crack, 50 % / 90 % "
            "of their energy [Lc] | the same [mm] | softened bars' energy / their G_f·A_f |")
    lines = ["# Zhang–Paulino case 1: where the fracture energy goes (generated)", "",
             f"Written by `/usr/bin/python3 validation/zhang_paulino/energy_split.py build/app/ldem --modules "
             f"{a.modules} --members {a.members}`; what it measures and why: the script's header. Rule "
             f"`{RULE}` of resolution_study.py (same members). Medians over the members. A = the broken bars' "
             "fracture area; \"softened\" = bars past their peak strain that did not break.", "",
             head, "|" + "---|" * (head.count("|") - 1)]
    for t in table:
        lines.append(f"| {t[0] * 1e3:.4f} | {t[1]} | {t[2]:.3f} | {t[3]:.3f} | {t[4]:.3f} | {t[5]:.3f} | {t[6]:.4f} | "
                     f"{t[7]:.2f} | {t[8]:.2f} / {t[9]:.2f} | {t[10]:.3f} / {t[11]:.3f} | {t[12]:.3f} |")
    lines += ["", "The dissipated energy recomputed from ε_max, largest relative difference over the members: broken "
              f"bars against broken_bars.csv {worst_broken:.1e} (tolerance {BROKEN_TOLERANCE:g}), all bars against "
              f"summary.json's fracture_law {worst:.1e} (tolerance {LEDGER_TOLERANCE:g}): "
              f"{'agrees' if ok else 'DISAGREES'}."]
    with open(a.report, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines[4:]))
    print(f"report: {a.report}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
