#!/usr/bin/python3
"""Step 8 of the ladder: the critical stress of a centre-cracked plate against Griffith/Irwin.

    /usr/bin/python3 cases/08_griffith_plate/check.py build/app/ldem [--full] [--out DIR]
                     [--jobs N] [--markdown FILE]

Runs cases/08_griffith_plate/case.toml for several crack half-lengths a (--set overrides of the
plate, the notch and the mouth gauges), reads the peak of the remote stress sigma = F/(b·Lc) from
reactions.csv and compares it with LEFM, sigma_c = K_Ic/(sqrt(pi·a)·F(a/b)), K_Ic = sqrt(E'·G_f),
E' the lattice's plane-strain modulus, F Feddersen's secant with Tada's polynomial
(loop/ldemloop/fracture_mechanics.py; docs/theory.md §10).  It prints the table and the
checks, and exits 1 if a check fails (2 if a run fails).

Quick (the ctest, three runs): Lc = 25 µm (l_ch = 7·Lc), a = 4, 8, 16 Lc.  --full adds the longer
and shorter cracks, a taller plate (the finite-height effect), twice the steps (the peak's
sampling) and the coarse lattice Lc = 50 µm (l_ch = 3.5·Lc), where LEFM stops holding because the
process zone is not resolved; --markdown FILE writes the tables for validation/ladder/README.md.
"""

import math
import os
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
from ldemloop import fracture_mechanics as fm  # noqa: E402  (the package: scripts/setup.sh)

CASE = os.path.join(HERE, "case.toml")
E = 3.24e9
NU = 0.25
GF = 352.3
EPS_P = 0.025
E_PRIME = fm.plane_strain_modulus(E, NU)
K_IC = math.sqrt(E_PRIME * GF)
F_T = E * EPS_P
L_CH = fm.characteristic_length(E, GF, F_T)


def plate_sets(lc, b, h, a, steps, cmod_factor):
    """Overrides for a half plate b x h modules, notch to a modules along y = (h/2 + 1/4)·Lc."""
    y_notch = (h / 2 + 0.25) * lc
    y_up, y_low = (h / 2 + 1) * lc, (h / 2) * lc
    # Final opening: cmod_factor times the LEFM opening at the centre of a Griffith crack at
    # sigma_c, 4·sigma_c·a/E' = 4·sqrt(G_f·a/(pi·E')) (Tada p. 5.1), widened by the process zone
    # (the peak's opening was measured at 1.05-1.30 times LEFM's for a = 16-2 Lc at l_ch = 7 Lc,
    # about 1 + 0.1·l_ch/a).  The runs end a few steps after the peak: the steps of the crack's
    # unstable growth after it cost most of a run's iterations.  The check refuses a run whose
    # largest load is at its last step.
    lefm_cmod = 4.0 * math.sqrt(GF * a * lc / (math.pi * E_PRIME))
    cmod = cmod_factor * lefm_cmod * (1.0 + 0.1 * L_CH / (a * lc))
    return [f"lattice.spacing={lc}", f"lattice.modules=[{b},{h},1]",
            f"lattice.notch[0].from=[0.0,{y_notch}]", f"lattice.notch[0].to=[{a * lc},{y_notch}]",
            f"node_sets.mouth_upper.box={{min=[0.0,{y_up},0.0],max=[0.0,{y_up},{lc}]}}",
            f"node_sets.mouth_lower.box={{min=[0.0,{y_low},0.0],max=[0.0,{y_low},{lc}]}}",
            f"quasi_static.final_control={cmod}", f"quasi_static.steps={steps}"]


def critical_stress(ldem, work, run):
    lc, b, h, a, steps = run["lc"], run["b"], run["h"], run["a"], run["steps"]
    out = os.path.join(work, f"L{lc * 1e6:g}um_b{b}_h{h}_a{a}_s{steps}")
    summary, wall = fm.run_case(ldem, CASE, out, plate_sets(lc, b, h, a, steps, run["cmod"]))
    r = fm.read_csv(out, "reactions.csv")
    force = r["y_max_y_force"]
    i = int(force.argmax())
    if i == len(force) - 1:
        sys.exit(f"check.py: {out}: the load still rises at the last step; raise the final opening")
    sigma_c = force[i] / (b * lc * lc)  # half plate: width b, thickness one module
    lefm = K_IC / (math.sqrt(math.pi * a * lc) * fm.centre_crack_factor(a / b))
    print(f"  ran Lc = {lc * 1e6:g} µm, b = {b}, h = {h}, a = {a} Lc, {steps} steps: {wall:.1f} s",
          flush=True)
    return dict(run, sigma_c=sigma_c, lefm=lefm, peak_step=i, wall=wall,
                k_eff=sigma_c * math.sqrt(math.pi * a * lc) * fm.centre_crack_factor(a / b))


def el_haddad(a_m, b_m):
    """El Haddad, Topper & Smith (1979): sigma_c = K_Ic/(F·sqrt(pi·(a + a_0))), a_0 =
    (K_Ic/f_t)^2/pi: the short-crack interpolation between f_t and LEFM."""
    a0 = (K_IC / F_T) ** 2 / math.pi
    return K_IC / (fm.centre_crack_factor(a_m / b_m) * math.sqrt(math.pi * (a_m + a0)))


def main():
    args, ldem, work = fm.series_arguments(__doc__, "ldem_griffith_")

    fine = dict(lc=2.5e-5, b=32, h=64, steps=30, cmod=1.15)
    runs = [dict(fine, a=a) for a in (4, 8, 16)]
    if args.full:
        runs += [dict(fine, a=a) for a in (2, 6, 12, 20, 24)]
        runs += [dict(fine, a=16, h=128), dict(fine, a=16, steps=60)]
        coarse = dict(lc=5e-5, b=24, h=48, steps=40, cmod=2.0)
        runs += [dict(coarse, a=a) for a in (2, 4, 6, 8, 12)]
    try:
        with ThreadPoolExecutor(max(1, args.jobs)) as pool:
            res = list(pool.map(lambda r: critical_stress(ldem, work, r), runs))
    finally:
        if not args.out:
            shutil.rmtree(work, ignore_errors=True)

    def find(lc, a, h=None, steps=None):
        for r in res:
            if r["lc"] == lc and r["a"] == a and r["h"] == (h or 2 * r["b"]) and \
                    r["steps"] == (steps or (30 if lc == 2.5e-5 else 40)):
                return r
        raise KeyError((lc, a, h, steps))

    head = ("Lc [µm]", "l_ch/Lc", "b/Lc", "h/Lc", "steps", "a/Lc", "a/l_ch", "a/b", "σ_c [MPa]",
            "LEFM [MPa]", "σ_c/LEFM", "El Haddad [MPa]", "K_eff/K_Ic", "wall [s]")
    rows = []
    for r in sorted(res, key=lambda r: (-r["lc"], r["h"], r["steps"], r["a"])):
        a_m, b_m = r["a"] * r["lc"], r["b"] * r["lc"]
        rows.append((f"{r['lc'] * 1e6:g}", f"{L_CH / r['lc']:.2f}", r["b"], r["h"], r["steps"],
                     r["a"], f"{a_m / L_CH:.2f}", f"{r['a'] / r['b']:.3f}",
                     f"{r['sigma_c'] / 1e6:.2f}", f"{r['lefm'] / 1e6:.2f}",
                     f"{r['sigma_c'] / r['lefm']:.3f}", f"{el_haddad(a_m, b_m) / 1e6:.2f}",
                     f"{r['k_eff'] / K_IC:.3f}", f"{r['wall']:.0f}"))
    print(f"\nK_Ic = sqrt(E'·G_f) = {K_IC / 1e6:.4f} MPa·m^1/2 (E' = {E_PRIME / 1e9:.4g} GPa), "
          f"f_t = E·eps_p = {F_T / 1e6:.0f} MPa, l_ch = {L_CH * 1e3:.4f} mm\n")
    fm.print_table(head, rows)

    checks = fm.Checks()
    long_crack = find(2.5e-5, 16)
    # Long crack (a = 16 Lc = 2.3 l_ch, a/b = 0.5) on the resolved lattice (l_ch = 7 Lc): its
    # strength is LEFM's.  Tolerance 5 %: Tada's F is exact to 0.1 %; the plate's finite height
    # (half-height = b, fixed grips, where Tada's F assumes an infinite strip) and the sampling of
    # the peak by 30 steps (the load rises 5 % a step before the first bars soften, much less near
    # the peak) are measured by --full (its "height" and "steps" rows: doubling the height moves
    # the peak by +0.2 %, doubling the steps by +1.0 %); a process zone of a fraction of l_ch
    # ahead of a crack 2.3·l_ch long would lower sigma_c by a few % (Bažant's equivalent crack
    # a + c_f).  Measured -1.0 %.
    checks.rel("sigma_c(a = 16 Lc) / LEFM", long_crack["sigma_c"], long_crack["lefm"], 0.05)
    # sigma_c ∝ a^(-1/2): the exponent of sigma_c·F(a/b) between a = 8 and 16 Lc (a/l_ch 1.15 and
    # 2.3).  Tolerance 0.05: two peaks each within the 2 % sampling and height errors above move the
    # exponent of a factor-2 pair by at most ln(1.04/0.96)/ln 2 ≈ 0.1; half of that, because both
    # errors move both peaks the same way (measured -0.483).
    pair = [find(2.5e-5, a) for a in (8, 16)]
    m, _ = fm.fit_power_law([r["a"] for r in pair],
                            [r["sigma_c"] * fm.centre_crack_factor(r["a"] / r["b"]) for r in pair])
    checks.abs("exponent of sigma_c·F(a/b) in a, a = 8-16 Lc", m, -0.5, 0.05)
    # Where LEFM stops holding: a crack half as long as l_ch (a = 4 Lc = 0.57 l_ch) carries less
    # than LEFM says (its process zone is as long as the crack; El Haddad's interpolation gives
    # 0.79·LEFM).  One-sided: below LEFM by more than the 3 % the long cracks agree to, and above
    # the El Haddad estimate (measured 0.926).
    short = find(2.5e-5, 4)
    a_m, b_m = short["a"] * short["lc"], short["b"] * short["lc"]
    eh = el_haddad(a_m, b_m)
    ratio = short["sigma_c"] / short["lefm"]
    checks.rows.append(("sigma_c/LEFM, short crack a = 4 Lc", f"{ratio:.4g}",
                        f"{eh / short['lefm']:.3f} to 0.97", "-", "range",
                        eh / short["lefm"] <= ratio <= 0.97))
    if args.full:
        # The error budget of the long-crack row: the finite height and the peak's sampling must
        # each stay within the 2 % it allows them (twice the height, twice the steps).
        tall = find(2.5e-5, 16, h=128)
        checks.rel("height: sigma_c(h = 128) / sigma_c(h = 64), a = 16", tall["sigma_c"],
                   long_crack["sigma_c"], 0.02)
        fine_steps = find(2.5e-5, 16, steps=60)
        checks.rel("steps: sigma_c(60 steps) / sigma_c(30 steps), a = 16", fine_steps["sigma_c"],
                   long_crack["sigma_c"], 0.02)
    print()
    status = checks.report()
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(f"K_Ic = √(E′·G_f) = {K_IC / 1e6:.4f} MPa·√m (E′ = {E_PRIME / 1e9:.4g} GPa), "
                    f"f_t = E·ε_p = {F_T / 1e6:.0f} MPa, l_ch = {L_CH * 1e3:.4f} mm.\n\n")
            f.write(fm.markdown_table(head, rows) + "\n\n")
            for lc in sorted({r["lc"] for r in res}, reverse=True):
                # Cracks at least l_ch long in the plate of height 2b and at most half its width.
                plain = [r for r in res if r["lc"] == lc and r["h"] == 2 * r["b"]
                         and r["steps"] == (30 if lc == 2.5e-5 else 40)]
                long = [r["sigma_c"] / r["lefm"] for r in plain
                        if r["a"] * lc >= L_CH and r["a"] <= r["b"] / 2]
                short = [(r["a"], r["sigma_c"] / r["lefm"]) for r in plain if r["a"] * lc < L_CH]
                if long:
                    f.write(f"On Lc = {lc * 1e6:g} µm (l_ch = {L_CH / lc:.2f}·Lc) the cracks with "
                            f"l_ch ≤ a ≤ b/2 carry {min(long):.3f}–{max(long):.3f} of LEFM "
                            f"(K_eff² = {min(long) ** 2:.3f}–{max(long) ** 2:.3f}·E′·G_f)")
                    f.write("; shorter: " + ", ".join(f"a = {a}·Lc {q:.3f}" for a, q in short)
                            if short else "")
                    f.write(".\n")
            f.write("\n" + checks.markdown() + "\n")
    return status


if __name__ == "__main__":
    sys.exit(main())
