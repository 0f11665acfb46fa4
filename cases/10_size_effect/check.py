#!/usr/bin/python3
"""Step 10 of the ladder: Bažant's size effect on geometrically similar notched beams.

    /usr/bin/python3 cases/10_size_effect/check.py build/app/ldem [--full] [--out DIR]
                     [--jobs N] [--markdown FILE]

Runs cases/10_size_effect/case.toml at several depths D (S = 4·D, a0 = D/2, every length scaled
with D at fixed Lc and material, by --set overrides), reads the peak load P (reactions.csv),
sigma_N = 3·P·S/(2·t·D²), and fits Bažant's law sigma_N = B·f_t/sqrt(1 + D/D_0) by his linear
regression (loop/ldemloop/fracture_mechanics.py; docs/theory.md §10).  It checks that the
strength falls with D, that the law fits, that every beam lies below LEFM and that the apparent
fracture energy of the largest beams (the size-effect method's G_f from the slope of 1/sigma_N² in
D) does not exceed the bars' G_f; it reports the fit's B, D_0 and c_f = D_0·g/g′ against l_ch and
its large-size limit (B·f_t)²·D_0·g(a0)/E′ against G_f, prints the tables and exits 1 if a check
fails (2 if a run fails).

Quick (the ctest): the concrete of cases/06 on Lc = 10 mm (l_ch = 39·Lc), D = 4, 8, 16 Lc (a
range of 4).  --full: D = 4 to 32 Lc (a range of 8), and the PMMA of steps 8-9 on Lc = 50 µm
(l_ch = 3.5·Lc), a lattice too coarse for its process zone; --markdown FILE writes the tables.
"""

import math
import os
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
from ldemloop import fracture_mechanics as fm  # noqa: E402  (the package: scripts/setup.sh)

CASE = os.path.join(HERE, "case.toml")
ALPHA0 = 0.5
NU = 0.25
MATERIALS = {
    # name: (E, G_f, eps_p, rho, Lc, final opening at D = 4 Lc)
    "concrete": (20e9, 113.0, 1.2e-4, 2400.0, 0.01, 7.5e-5),
    "pmma": (3.24e9, 352.3, 0.025, 1190.0, 5e-5, 4.5e-5),
}


def beam_sets(material, depth, steps):
    young, gf, eps_p, rho, lc, cmod4 = MATERIALS[material]
    span = 4 * depth
    x_notch = (2 * depth + 0.25) * lc
    # Final opening: the peak's opening grows about as D^0.55 (measured on D = 4-16); 1.3-1.6
    # times it; the check refuses a run whose largest load is at its last step.
    cmod = cmod4 * (depth / 4) ** 0.55
    box = lambda x, y: f"{{min=[{x},{y},0.0],max=[{x},{y},{lc}]}}"  # noqa: E731
    return [f"material.young_modulus={young}", f"material.fracture_energy={gf}",
            f"material.peak_strain={eps_p}", f"material.density={rho}",
            f"lattice.spacing={lc}", f"lattice.modules=[{span},{depth},1]",
            f"lattice.notch[0].from=[{x_notch},0.0]",
            f"lattice.notch[0].to=[{x_notch},{ALPHA0 * depth * lc}]",
            f"node_sets.left_support.box={box(0.0, 0.0)}",
            f"node_sets.right_support.box={box(span * lc, 0.0)}",
            f"node_sets.load.box={{min=[{2 * depth * lc},{depth * lc},0.0],"
            f"max=[{(2 * depth + 1) * lc},{depth * lc},{lc}]}}",
            f"node_sets.mouth_left.box={box(2 * depth * lc, 0.0)}",
            f"node_sets.mouth_right.box={box((2 * depth + 1) * lc, 0.0)}",
            f"quasi_static.final_control={cmod}", f"quasi_static.steps={steps}"]


def nominal_strength(ldem, work, material, depth, steps=50):
    lc = MATERIALS[material][4]
    out = os.path.join(work, f"{material}_D{depth}")
    summary, wall = fm.run_case(ldem, CASE, out, beam_sets(material, depth, steps))
    r = fm.read_csv(out, "reactions.csv")
    load = -r["load_y_force"]
    i = int(load.argmax())
    if i == len(load) - 1:
        sys.exit(f"check.py: {out}: the load still rises at the last step; raise the final opening")
    d = depth * lc
    sigma_n = 1.5 * load[i] * (4 * d) / (lc * d * d)  # 3PS/(2tD²), t = Lc
    print(f"  ran {material} D = {depth} Lc: {wall:.1f} s", flush=True)
    return dict(material=material, depth=depth, sigma_n=sigma_n, peak_step=i, wall=wall)


def analyse(material, res):
    young, gf, eps_p, _, lc, _ = MATERIALS[material]
    f_t = young * eps_p
    l_ch = fm.characteristic_length(young, gf, f_t)
    e_prime = fm.plane_strain_modulus(young, NU)
    g, gp = fm.bend_g(ALPHA0), fm.bend_g_prime(ALPHA0)
    sizes = np.array([r["depth"] * lc for r in res])
    sig = np.array([r["sigma_n"] for r in res])
    b, d0, r2 = fm.fit_bazant(sizes, sig, f_t)
    gf_fit = (b * f_t) ** 2 * d0 * g / e_prime
    rows = []
    for r, d, s in zip(res, sizes, sig):
        lefm = math.sqrt(e_prime * gf / (g * d))
        rows.append((material, f"{lc * 1e3:g}", f"{l_ch / lc:.1f}", r["depth"], f"{d / l_ch:.3f}",
                     f"{s / 1e6:.4g}", f"{s / f_t:.3f}", f"{lefm / 1e6:.4g}", f"{s / lefm:.3f}",
                     f"{b * f_t / math.sqrt(1 + d / d0) / 1e6:.4g}", f"{r['wall']:.0f}"))
    fit = dict(material=material, b=b, d0=d0, r2=r2, gf_fit=gf_fit, gf=gf, l_ch=l_ch, lc=lc,
               c_f=d0 * g / gp, sizes=sizes, sig=sig)
    return rows, fit


def main():
    args, ldem, work = fm.series_arguments(__doc__, "ldem_size_")

    runs = [("concrete", d) for d in ((4, 8, 16, 32) if args.full else (4, 8, 16))]
    if args.full:
        runs += [("pmma", d) for d in (4, 8, 16, 32)]
    # Largest first, so that the long run starts at once and the small ones fill the other job.
    runs.sort(key=lambda m: -m[1])
    try:
        with ThreadPoolExecutor(max(1, args.jobs)) as pool:
            res = list(pool.map(lambda m: nominal_strength(ldem, work, *m), runs))
    finally:
        if not args.out:
            shutil.rmtree(work, ignore_errors=True)

    head = ("material", "Lc [mm]", "l_ch/Lc", "D/Lc", "D/l_ch", "σ_N [MPa]", "σ_N/f_t",
            "LEFM [MPa]", "σ_N/LEFM", "Bažant fit [MPa]", "wall [s]")
    rows, fits = [], {}
    for material in MATERIALS:
        mine = sorted((r for r in res if r["material"] == material), key=lambda r: r["depth"])
        if mine:
            more, fits[material] = analyse(material, mine)
            rows += more
    fm.print_table(head, rows)
    fit_head = ("material", "sizes D/Lc", "B", "D_0/Lc", "D_0/l_ch", "c_f/l_ch", "r²",
                "G_f(fit)/G_f")
    fit_rows = [(m, f"{int(f['sizes'][0] / f['lc'])}-{int(f['sizes'][-1] / f['lc'])}",
                 f"{f['b']:.3f}", f"{f['d0'] / f['lc']:.2f}", f"{f['d0'] / f['l_ch']:.3f}",
                 f"{f['c_f'] / f['l_ch']:.4f}", f"{f['r2']:.4f}", f"{f['gf_fit'] / f['gf']:.3f}")
                for m, f in fits.items()]
    print()
    fm.print_table(fit_head, fit_rows)
    print()

    checks = fm.Checks()
    c = fits["concrete"]
    # A size effect at all: the nominal strength falls with every doubling of D.
    falls = bool(np.all(np.diff(c["sig"]) < 0))
    checks.rows.append(("sigma_N falls with D (concrete)", "yes" if falls else "no", "yes", "-",
                        "-", falls))
    # The law fits: Bažant's regression (f_t/sigma_N)² = A + C·D is a straight line.  Bound r² ≥
    # 0.98: the law is the first two terms of the asymptotic expansion in D_0/D (Bažant & Planas
    # 1998), and the next term bends the line by a few % of its range over a range of 4-8 in D
    # (measured 0.9985 on D = 4-16 Lc, 0.9978 on D = 4-32 Lc).
    checks.rows.append(("Bažant regression r² (concrete)", f"{c['r2']:.4f}", "1", "-", ">= 0.98",
                        c["r2"] >= 0.98))
    # Below LEFM at every size: with a process zone the notched beam carries less than LEFM with
    # the same G_f and approaches it from below as D grows (the equivalent crack a0 + c_f is
    # longer than the notch; Bažant & Planas 1998).  One-sided, no tolerance beyond it (measured
    # 0.46-0.78 of LEFM on D = 4-32 Lc).
    young, gf, eps_p, _, lc, _ = MATERIALS["concrete"]
    e_prime, g = fm.plane_strain_modulus(young, NU), fm.bend_g(ALPHA0)
    lefm = np.sqrt(e_prime * gf / (g * c["sizes"]))
    worst = float(np.max(c["sig"] / lefm))
    checks.rows.append(("max sigma_N/LEFM over the sizes (concrete)", f"{worst:.3f}", "< 1", "-",
                        "-", worst < 1.0))
    # The apparent fracture energy of the two largest beams, g(α0)/(E′·slope of 1/sigma_N² in D)
    # (the size-effect method's G_f from the local slope, RILEM 1990), rises towards the bars'
    # G_f from below as the sizes grow and must not exceed it: a lattice too coarse for its
    # process zone is tougher than G_f (cases/08: 1.56·G_f at l_ch = 3.5·Lc; --full shows the
    # same here for PMMA on Lc = 50 µm).  Bound G_f + 5 %: each peak is read to ~1 % (the load
    # rises by <1 % a step near the peak), 2 % on sigma_N², and the slope of a factor-2 pair
    # doubles it (measured 0.90 on D = 16-32 Lc, 0.80 on D = 8-16 Lc).
    inv = 1.0 / c["sig"][-2:] ** 2
    g_local = g / (e_prime * (inv[1] - inv[0]) / (c["sizes"][-1] - c["sizes"][-2]))
    checks.rows.append(("apparent G_f of the two largest beams / G_f (concrete)",
                        f"{g_local / gf:.3f}", "<= 1", "-", "<= 1.05", g_local / gf <= 1.05))
    status = checks.report()
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(fm.markdown_table(head, rows) + "\n\n" + fm.markdown_table(fit_head, fit_rows)
                    + "\n\n")
            for m, fit in fits.items():
                young, gf, _, _, lc, _ = MATERIALS[m]
                lefm = np.sqrt(fm.plane_strain_modulus(young, NU) * gf / (fm.bend_g(ALPHA0)
                                                                          * fit["sizes"]))
                q = fit["sig"] / lefm
                f.write(f"{m} on Lc = {lc * 1e3:g} mm (l_ch = {fit['l_ch'] / lc:.1f}·Lc): "
                        f"σ_N/LEFM = {q.min():.3f}–{q.max():.3f} over D = "
                        f"{fit['sizes'][0] / lc:.0f}–{fit['sizes'][-1] / lc:.0f}·Lc "
                        f"({'all below' if q.max() < 1 else 'not all below'} LEFM); "
                        f"D_0 = {fit['d0'] / fit['l_ch']:.3f}·l_ch; the size-effect method's G_f "
                        f"= {fit['gf_fit'] / gf:.3f}·G_f.\n")
            f.write("\n" + checks.markdown() + "\n")
    return status


if __name__ == "__main__":
    sys.exit(main())
