"""Running ldem and reading what a run writes: the one helper of the validation scripts (validation/*/).

    from ldemloop import ldemrun
    p = ldemrun.run(ldem, "case.toml", "out/run", sets=["solver.end_time=1e-5"], threads=1)
    r = ldemrun.read_csv("out/run/reactions.csv")      # column name -> float array
    s = ldemrun.read_summary("out/run")                 # summary.json as a dict

The file formats are docs/results_format.md's. The loop itself runs ldem through simulate.Runner (its cache);
this module is for scripts that run a case once and read it back.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import tomllib

import numpy as np


def command(ldem: str, case: str, out: str, sets=(), threads: int | None = None, quiet: bool = True,
            plots: bool = False, extra=()) -> list:
    """The command line of `ldem run CASE --out OUT [--set K=V ...] [--threads N] [--quiet] [--no-plots]`."""
    cmd = [ldem, "run", case, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    if threads is not None:
        cmd += ["--threads", str(threads)]
    if quiet:
        cmd.append("--quiet")
    if not plots:
        cmd.append("--no-plots")
    return cmd + list(extra)


def run(ldem: str, case: str, out: str, sets=(), threads: int | None = None, quiet: bool = True,
        plots: bool = False, extra=(), check: bool = True, **kwargs) -> subprocess.CompletedProcess:
    """Run one case (output captured as text); check: raise RuntimeError with the tail of stderr and the exit
    status if ldem does not exit 0 (ldem's exit codes: README.md)."""
    cmd = command(ldem, case, out, sets, threads, quiet, plots, extra)
    p = subprocess.run(cmd, capture_output=True, text=True, **kwargs)
    if check and p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr[-2000:]}")
    return p


def read_csv(path: str) -> dict:
    """A CSV of a run (reactions.csv, energy.csv, fracture.csv) as column name -> float array."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {h: np.array([float(r[i]) for r in body]) for i, h in enumerate(head)}


def read_summary(out: str) -> dict:
    """summary.json of a run folder."""
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def platens_at_contact(ldem, case, outdir, sets=()):
    """--set overrides that put every [[wall]] of a case at the packing's extreme along its
    normal (the first sphere just touches it at t = 0).  A 3D curved or coarse packing leaves a
    gap of ~1e-6 m below a nominal platen position; a platen that then meets the specimen while
    moving books its first contact step's work at once (½ of it not yet stored), and with almost
    no external work yet the run's runaway check (driver/run.cpp: |balance| > ½ of the energy
    scale) stops the run at that step (measured on the 3D disc).  One step of the case is run to
    read the packing (/geometry of results.h5); the particles' overrides in sets apply."""
    import h5py  # only here: the 2D route does not need it
    spec = tomllib.load(open(case, "rb"))
    d = os.path.join(outdir, "packing_" + os.path.splitext(os.path.basename(case))[0])
    cmd = [ldem, "run", case, "--out", d, "--quiet", "--no-plots", "--threads", "1",
           "--set", "solver.end_time=1e-12"] + [a for s in sets for a in ("--set", s)]
    subprocess.run(cmd, capture_output=True, text=True, check=True)
    with h5py.File(os.path.join(d, "results.h5"), "r") as h:
        x = h["/geometry/reference_position"][:]
        r = h["/geometry/radius"][:]
    out = []
    for i, w in enumerate(spec.get("wall", [])):
        n = np.asarray(w["normal"], float)
        n /= np.linalg.norm(n)
        p0 = np.asarray(w["point"], float)
        gap = float(np.min((x - p0) @ n - r))  # > 0: the platen stands off the packing
        p = p0 + gap * n
        out.append(f"wall[{i}].point=[{p[0]:.17g}, {p[1]:.17g}, {p[2]:.17g}]")
    return out



def first_peak(force, drop=0.03):
    """Row of the failure load: the maximum before the force first falls more than `drop` below
    its running maximum (once past 30% of the overall maximum, so start-up wiggles do not count).
    A 3D disc between flat platens splits, then its halves are crushed under the widening
    platen contacts and the force rises again, past the splitting load (measured on the
    calibration disc: 8.27 MPa at the split, 10.29 MPa at the end of the run, σ_b 255.8 MPa);
    the first peak is the splitting (tensile) failure.  3% is above the row-to-row wiggle of the
    rising branch (< 1% in these runs) and below the drop after the split (4–14% measured)."""
    run = np.maximum.accumulate(force)
    past = np.nonzero((force < (1 - drop) * run) & (run > 0.3 * np.max(force)))[0]
    return int(np.argmax(force[:past[0]] if len(past) else force))
