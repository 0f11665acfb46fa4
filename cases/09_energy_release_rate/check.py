#!/usr/bin/python3
"""Step 9 of the ladder: the energy release rate of a growing crack, from the ledger and from K.

    /usr/bin/python3 cases/09_energy_release_rate/check.py build/app/ldem [--out DIR]
                     [--markdown FILE]

Runs cases/09_energy_release_rate/case.toml (one quasi-static run, ~1 min), then at every step
reads the crack length a (the farthest midpoint of a broken bar of the crack plane, from
results.h5 /state/break_time: a bar broken in a quasi-static step carries that step's
pseudo-time), the remote stress sigma = F/(b·Lc) (reactions.csv) and the ledger's W - U
(energy.csv).  Over the steps in which the crack grows it compares
  - Irwin: K^2/E' with K = sigma·sqrt(pi·a)·F(a/b) (Feddersen/Tada), against G_f;
  - the ledger: the least-squares slope of W - U against the crack area t·a, against K^2/E';
  - the crack plane: G_f·(sum of A_f of the bars broken) per t·da, against G_f;
prints the step table and the checks, and exits 1 if a check fails (2 if the run fails).
"""

import argparse
import math
import os
import shutil
import sys
import tempfile

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
from ldemloop import fracture_mechanics as fm  # noqa: E402  (the package: scripts/setup.sh)

CASE = os.path.join(HERE, "case.toml")
E = 3.24e9
NU = 0.25
GF = 352.3
LC = 2.5e-5
B = 32          # half-width, modules
H = 64          # height, modules
A0 = 16 * LC    # notch: half-length
E_PRIME = fm.plane_strain_modulus(E, NU)


def law_dissipation(h):
    """Rocha's law: each bar's dissipated energy at its largest strain (docs/theory.md §2)."""
    ea, ep = h["/bars/stiffness"][:], h["/bars/peak_strain"][:]
    er, length = h["/bars/ultimate_strain"][:], h["/bars/rest_length"][:]
    emax, notched = h["/state/max_strain"][:], h["/bars/initially_broken"][:]
    e = np.minimum(emax, er)
    f = np.where(e <= ep, ea * e, ea * ep * (er - e) / (er - ep))
    envelope = 0.5 * ea * ep * ep + 0.5 * (ea * ep + f) * (e - ep)
    return np.where((emax <= ep) | (notched == 1), 0.0, (envelope - 0.5 * f * e) * length)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ldem")
    ap.add_argument("--out", help="keep the run in this folder")
    ap.add_argument("--markdown", help="write the tables to this file (markdown)")
    args = ap.parse_args()
    ldem = fm.check_ldem(args.ldem)
    work = os.path.abspath(args.out) if args.out else tempfile.mkdtemp(prefix="ldem_err_")
    out = os.path.join(work, "run")
    try:
        summary, wall = fm.run_case(ldem, CASE, out, [])
        r = fm.read_csv(out, "reactions.csv")
        e = fm.read_csv(out, "energy.csv")
        with h5py.File(os.path.join(out, "results.h5"), "r") as h:
            conn = h["/bars/connectivity"][:]
            x = h["/geometry/reference_position"][:]
            break_time = h["/state/break_time"][:]
            notched = h["/bars/initially_broken"][:]
            area_f = h["/bars/fracture_area"][:]
            diss = law_dissipation(h)
    finally:
        if not args.out:
            shutil.rmtree(work, ignore_errors=True)
    print(f"  ran {os.path.relpath(CASE)}: {wall:.1f} s", flush=True)

    mid = 0.5 * (x[conn[:, 0]] + x[conn[:, 1]])
    broken = (notched == 0) & (break_time >= 0.0)
    y_notch = (H / 2 + 0.25) * LC
    in_plane = np.abs(mid[:, 1] - y_notch) < 0.5 * LC
    t = e["time"]
    sigma = r["y_max_y_force"] / (B * LC * LC)
    unit = GF * LC * LC  # G_f times one module's crack area
    a = np.empty(len(t))
    area = np.empty(len(t))
    for i, ti in enumerate(t):
        now = broken & (break_time <= ti + 1e-12)
        a[i] = max(A0, mid[now & in_plane, 0].max()) if (now & in_plane).any() else A0
        area[i] = area_f[now].sum()
    k2 = np.array([(s * math.sqrt(math.pi * ai) * fm.centre_crack_factor(ai / (B * LC))) ** 2
                   for s, ai in zip(sigma, a)]) / E_PRIME
    # Growth: the steps whose crack reaches beyond the notch tip by more than the quantum of the
    # crack length (the layer's bar midpoints lie Lc/4 apart).
    grow = a > A0 + 0.3 * LC
    if grow.sum() < 5:
        sys.exit(f"check.py: the crack grew in {grow.sum()} steps only; raise the final opening")

    head = ("step", "a/Lc", "σ [MPa]", "K²/(E′G_f)", "(W−U)/(G_f·Lc²)", "G_f·ΣA_f/(G_f·Lc²)")
    first = max(0, int(np.argmax(grow)) - 3)
    rows = [(int(r["step"][i]), f"{a[i] / LC:.2f}", f"{sigma[i] / 1e6:.2f}",
             f"{k2[i] / GF:.3f}", f"{e['fracture'][i] / unit:.3f}", f"{area[i] / LC**2:.2f}")
            for i in range(first, len(t))]
    fm.print_table(head, rows)

    irwin = k2[grow].mean()
    ledger = np.polyfit(a[grow] * LC, e["fracture"][grow], 1)[0]  # per t·da, t = Lc
    plane = np.polyfit(a[grow] * LC, area[grow] * GF, 1)[0]  # per t·da
    unbroken = diss[~broken].sum()
    # The process zone before growth: W - U at the last step before the crack grows (no bar
    # broken yet, every joule in softening bars); its growth per unit advance is what the ledger
    # pays beyond the crack plane.
    before = e["fracture"][int(np.argmax(grow)) - 1]
    zone_rate = (unbroken - before) / (LC * (a[grow][-1] - a[grow][0]))
    snap = summary["energy"]["snap_through_loss"] / summary["energy"]["fracture"]
    print(f"\ngrowth over {grow.sum()} steps, a = {a[grow][0] / LC:.2f} to {a[grow][-1] / LC:.2f} Lc:"
          f" K²/E′ = {irwin / GF:.3f} ± {k2[grow].std() / GF:.3f} G_f; ledger (dW − dU)/(t·da) ="
          f" {ledger / GF:.3f} G_f; crack plane G_f·dΣA_f/(t·da) = {plane / GF:.3f} G_f; at the end"
          f" unbroken softened bars hold {unbroken / unit:.2f} G_f·Lc² ({before / unit:.2f} before"
          f" growth: the process zone grows by {zone_rate / GF:.3f} G_f per t·da), snap-through loss"
          f" {100 * snap:.1f} % of W − U\n")

    checks = fm.Checks()
    # Irwin: K²/E′ at growth is G_f.  Tolerance 5 %: the crack length is read to the quantum of
    # the layer's bar midpoints (Lc/4 at a ≈ 20 Lc: ±1.3 % on a, ±2 % on K² with F's change),
    # and the plate's finite height (half-height = b; Tada's F is for an infinite strip) adds
    # under 2 % at a/b ≤ 0.5 (cases/08 --full) and more as a/b reaches 0.7 here (measured +3.3 %).
    checks.rel("K²/E′ at growth / G_f (Irwin)", irwin / GF, 1.0, 0.05)
    # The ledger against K: the same G by energy.  Tolerance 12 %: the ledger also pays the
    # bars that soften around the tip without breaking; that process zone builds up while the
    # crack grows from the notch (here from ~0.6 to ~1.5 G_f·Lc² over ~7 Lc of growth, i.e.
    # +0.13 G_f per unit advance, read from the law's account of the unbroken bars), which K from
    # the last broken bar does not see (measured ledger/K²/E′ = 1.09).
    checks.rel("ledger (dW − dU)/(t·da) / (K²/E′)", ledger / irwin, 1.0, 0.12)
    # The crack stays one layer of bars: its broken bars' fracture areas add up to t·da (the
    # areas of a layer are Lc² per module, docs/theory.md §2).  Tolerance 5 %: the front's
    # quantum Lc/4 at each end of a growth of ~7 Lc (measured 1.00).
    checks.rel("crack plane G_f·dΣA_f/(t·da) / G_f", plane / GF, 1.0, 0.05)
    # The growth was followed in equilibrium: the energy the control could not follow (W - U -
    # the law's dissipation) is a small part of the fracture energy, so the ledger's slope is an
    # equilibrium G.  Bound 5 % (measured 2 %).
    checks.rows.append(("snap-through loss / (W − U)", f"{snap:.3g}", "0", "-", "< 0.05",
                        abs(snap) < 0.05))
    status = checks.report()
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(fm.markdown_table(head, rows) + "\n\n")
            f.write(f"Growth over {grow.sum()} steps, a = {a[grow][0] / LC:.2f} to "
                    f"{a[grow][-1] / LC:.2f}·Lc. At the end the unbroken softened bars hold "
                    f"{unbroken / unit:.2f}·G_f·Lc² (the process zone and its wake). "
                    f"Run time {wall:.0f} s.\n\n")
            f.write(checks.markdown() + "\n")
    return status


if __name__ == "__main__":
    sys.exit(main())
