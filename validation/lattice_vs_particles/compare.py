"""The notched plate of cases/05_notched_plate run with the lattice and with bonded discs.

    /usr/bin/python3 validation/lattice_vs_particles/compare.py [--ldem build/app/ldem]
        [--out out/lattice_vs_particles] [--end-time 12e-6] [--threads 1] [--no-plots]

Runs cases/05_notched_plate/case.toml (lattice) and particles.toml (discs; the packing from
pack.toml with the notch cut here, written as packing.csv next to the runs) to the same end
time, then prints the table (peak force, displacement at peak, the first stress wave's force against
ρ·c·v·W·t, broken
bonds/bars, fracture energy from the one ledger, crack extent) and draws
force_displacement.png and cracks.png.  Exit status 1 if a run fails or a ledger does not
close within 1% of the maximum external work.
"""
import argparse
import json
import os
import shutil
import sys
import time

import h5py
import numpy as np

from ldemloop import ldemrun

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
NOTCH_Y, NOTCH_LENGTH = 2.0e-3, 1.0e-3  # the notch of cases/05: y = 2 mm, 0 ≤ x ≤ 1 mm
PLATEAU_WINDOW = (1.1e-6, 1.9e-6)  # [s] between the end of the ramp and the other grip's wave
E, NU, RHO, V, WIDTH, THICKNESS = 3.24e9, 0.25, 1190.0, 5.0, 4e-3, 5e-5


def wave_plateau_force(plane_strain):
    """F = rho c v W t of a grip moving at v into an elastic plate: c the P-wave speed, plane
    strain for the lattice (cases/05: plane_strain = true), plane stress for the 2D discs
    (the calibration measures E, nu in plane stress, validation/calibration/README.md)."""
    modulus = (E * (1 - NU) / ((1 + NU) * (1 - 2 * NU)) if plane_strain else E / (1 - NU**2))
    return RHO * (modulus / RHO) ** 0.5 * V * WIDTH * THICKNESS


def run(ldem, case, out, threads, sets):
    t0 = time.time()
    ldemrun.run(ldem, case, out, sets, threads=threads)
    return time.time() - t0


read_csv = ldemrun.read_csv


def cut_notch(pack_dir, packing_csv):
    """Particles of the generated plate minus those crossing the notch line."""
    with h5py.File(os.path.join(pack_dir, "results.h5"), "r") as f:
        pos = f["geometry/reference_position"][...]
        r = f["geometry/radius"][...]
    cut = (pos[:, 0] - r < NOTCH_LENGTH) & (np.abs(pos[:, 1] - NOTCH_Y) < r)
    # Only discs whose crossing of y = NOTCH_Y lies within the notch length.
    cut &= pos[:, 0] < NOTCH_LENGTH + r
    with open(packing_csv, "w") as out:
        out.write("# dimension = 2\nx,y,z,r\n")
        for (x, y, _), ri in zip(pos[~cut], r[~cut]):
            out.write(f"{x:.17g},{y:.17g},0,{ri:.17g}\n")
    return int(cut.sum()), int((~cut).sum())


def grip_force_and_opening(out):
    """Force on the top grip (y reaction of the y_max rows) and the grip opening."""
    rc = read_csv(os.path.join(out, "reactions.csv"))
    force = [k for k in rc if k.endswith("force") and "y_max" in k]
    disp = [k for k in rc if k.endswith("displacement") and "y_max" in k]
    disp_bottom = [k for k in rc if k.endswith("displacement") and "y_min" in k]
    if not force or not disp:
        raise SystemExit(f"{out}/reactions.csv: no y_max force/displacement column in {list(rc)}")
    opening = rc[disp[0]] - (rc[disp_bottom[0]] if disp_bottom else 0.0)
    return rc["time"], opening, np.abs(rc[force[0]])


def summarise(out, label):
    t, u, f = grip_force_and_opening(out)
    en = read_csv(os.path.join(out, "energy.csv"))
    summary = json.load(open(os.path.join(out, "summary.json")))
    peak = int(np.argmax(f))
    with h5py.File(os.path.join(out, "results.h5"), "r") as h:
        conn = h["bars/connectivity"][...]
        pos = h["geometry/reference_position"][...]
        # Broken during the run (break_time >= 0), the notch's initially broken bars excluded.
        broken = (h["state/break_time"][...] >= 0) & (h["bars/initially_broken"][...] == 0)
    mid = 0.5 * (pos[conn[:, 0]] + pos[conn[:, 1]])
    crack_tip_x = float(mid[broken, 0].max()) if broken.any() else 0.0
    # The first stress wave: mean grip force after the 1 us ramp and before the wave from the
    # other grip arrives (H/c = 4 mm / 1.8 km/s = 2.2 us), PLATEAU_WINDOW.
    window = (t >= PLATEAU_WINDOW[0]) & (t <= PLATEAU_WINDOW[1])
    plateau = float(f[window].mean()) if window.any() else float("nan")
    return {
        "label": label,
        "plateau": plateau,
        "time": t,
        "opening": u,
        "force": f,
        "peak_force": float(f[peak]),
        "opening_at_peak": float(u[peak]),
        "fracture_energy": float(en["fracture"][-1]),
        "external_work": float(en["external_work"][-1]),
        "balance": float(summary["energy"]["max_relative_balance_error"]),
        "broken": int(broken.sum()),
        "links": len(conn),
        "crack_tip_x": crack_tip_x,
        "broken_mid": mid[broken],
        "pos": pos,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--ldem", default=os.path.join(ROOT, "build", "app", "ldem"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "lattice_vs_particles"))
    ap.add_argument("--end-time", type=float, default=12e-6)
    # One thread by default: on a shared 2-core machine a 2-thread run stalls at every barrier
    # when another process holds a core (bench/README.md, "Noise").
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--check", type=float, default=None, metavar="TOL",
                    help="exit 1 unless each wave plateau is within TOL (relative) of theory")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    end = [f"solver.end_time={a.end_time!r}"]

    pack_dir = os.path.join(a.out, "pack")
    run(a.ldem, os.path.join(HERE, "pack.toml"), pack_dir, 1, [])
    case = os.path.join(a.out, "particles.toml")
    shutil.copy(os.path.join(HERE, "particles.toml"), case)
    removed, kept = cut_notch(pack_dir, os.path.join(a.out, "packing.csv"))

    lat_out, par_out = os.path.join(a.out, "lattice"), os.path.join(a.out, "particles")
    t_lat = run(a.ldem, os.path.join(ROOT, "cases", "05_notched_plate", "case.toml"), lat_out,
                a.threads, end)
    t_par = run(a.ldem, case, par_out, a.threads, end)
    lat, par = summarise(lat_out, "lattice"), summarise(par_out, "particles")

    width, thickness = WIDTH, THICKNESS
    lat["plateau_theory"] = wave_plateau_force(True)
    par["plateau_theory"] = wave_plateau_force(False)
    print(f"notched plate 4 x 4 mm, t = 50 um, end time {a.end_time:g} s "
          f"(discs: {kept} kept, {removed} cut for the notch)")
    print(f"{'quantity':<34} {'lattice':>12} {'particles':>12} {'part/lat':>9}")
    rows = [
        ("wave plateau force [N]", "plateau", 1.0),
        ("  theory rho c v W t [N]", "plateau_theory", 1.0),
        ("peak grip force [N]", "peak_force", 1.0),
        ("nominal peak stress F/(W t) [MPa]", "peak_force", 1e-6 / (width * thickness)),
        ("grip opening at peak [um]", "opening_at_peak", 1e6),
        ("fracture energy (ledger) [mJ]", "fracture_energy", 1e3),
        ("fracture energy / (t * W_lig) [J/m2]", "fracture_energy", 1.0 / (thickness * 3e-3)),
        ("external work [mJ]", "external_work", 1e3),
        ("broken bars / bonds", "broken", 1.0),
        ("max balance error [% of max W]", "balance", 100.0),
        ("crack tip x (furthest break) [mm]", "crack_tip_x", 1e3),
    ]
    for name, key, s in rows:
        x, y = lat[key] * s, par[key] * s
        ratio = y / x if x else float("nan")
        print(f"{name:<34} {x:>12.4g} {y:>12.4g} {ratio:>9.3f}")
    print(f"{'links (bars / bonds)':<34} {lat['links']:>12} {par['links']:>12}")
    print(f"{'run time [s]':<34} {t_lat:>12.1f} {t_par:>12.1f}")

    if not a.no_plots:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        for d in (lat, par):
            ax.plot(d["opening"] * 1e6, d["force"], label=d["label"])
        ax.set_xlabel("grip opening [um]")
        ax.set_ylabel("top grip force [N]")
        ax.legend()
        ax.set_title("notched plate: lattice vs bonded discs")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "force_displacement.png"), dpi=120)
        fig, axes = plt.subplots(1, 2, figsize=(9, 4.6))
        for ax, d in zip(axes, (lat, par)):
            ax.plot(d["pos"][:, 0] * 1e3, d["pos"][:, 1] * 1e3, ",", color="0.8")
            m = d["broken_mid"]
            ax.plot(m[:, 0] * 1e3, m[:, 1] * 1e3, ".", ms=2, color="C3")
            ax.plot([0, NOTCH_LENGTH * 1e3], [NOTCH_Y * 1e3] * 2, "k-", lw=2)
            ax.set_aspect("equal")
            ax.set_title(f"{d['label']}: {d['broken']} broken")
            ax.set_xlabel("x [mm]")
        axes[0].set_ylabel("y [mm]")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "cracks.png"), dpi=120)
        print(f"pictures: {a.out}/force_displacement.png, {a.out}/cracks.png")
    status = 0
    for d in (lat, par):
        err = d["plateau"] / d["plateau_theory"] - 1
        print(f"{d['label']}: wave plateau {err:+.1%} against theory")
        if a.check is not None and not abs(err) <= a.check:
            print(f"FAIL: {d['label']} wave plateau off by {err:+.1%} (> {a.check:.0%})")
            status = 1
        if not d["balance"] < 0.01:
            print(f"FAIL: {d['label']} energy balance above 1% of max W")
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
