"""Closed forms and run helpers shared by the fracture-mechanics rungs of the ladder (cases/08-10).

Imported by cases/08_griffith_plate/check.py, cases/09_energy_release_rate/check.py and
cases/10_size_effect/check.py (docs/theory.md §10 states the formulas and their sources).
Debian python3 with numpy only.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


# ---- the lattice as an elastic solid (docs/theory.md §1, constitutive/nayfeh_hefzy.hpp) --------
def lattice_constants(young, poisson):
    """C11, C12, C44 of the infinite cubic lattice (Nayfeh-Hefzy rigidities)."""
    delta = 9.0 * poisson / (4.0 - 8.0 * poisson)
    phi = (9.0 + 8.0 * delta) / (18.0 + 24.0 * delta)
    c11 = (2.0 + 8.0 * delta / 9.0) * phi * young
    c12 = 8.0 * delta / 9.0 * phi * young
    return c11, c12, c12


def plane_strain_modulus(young, poisson):
    """E' of the lattice in plane strain (eps_zz = 0, sigma_xx = 0): (C11^2 - C12^2)/C11.

    For the isotropic solid this is E/(1 - nu^2); the lattice's C11, C12 match it for every nu
    (docs/theory.md §1), so E' = E/(1 - nu^2) exactly along a lattice axis.
    """
    c11, c12, _ = lattice_constants(young, poisson)
    return (c11 * c11 - c12 * c12) / c11


def characteristic_length(young, fracture_energy, tensile_strength):
    """Hillerborg's l_ch = E·G_f/f_t^2 [Hillerborg 1976]."""
    return young * fracture_energy / tensile_strength**2


# ---- stress-intensity factors -------------------------------------------------------------------
def centre_crack_factor(a_over_b):
    """F(a/b) of K = sigma·sqrt(pi·a)·F for a centre crack 2a in a plate of width 2b under remote
    tension (infinite height).  Feddersen's secant sqrt(sec(pi·a/2b)) (Feddersen 1966, ASTM STP 410)
    with Tada's polynomial, 0.1 % for any a/b (Tada, Paris & Irwin, The Stress Analysis of Cracks
    Handbook, 3rd ed. 2000, p. 2.2)."""
    lam = a_over_b
    return (1.0 - 0.025 * lam**2 + 0.06 * lam**4) * math.sqrt(1.0 / math.cos(math.pi * lam / 2.0))


def bend_g(alpha):
    """g(alpha) = K^2/(sigma_N^2·D) of a single-edge-notched beam in three-point bending, S/D = 4,
    sigma_N = 3·P·S/(2·t·D^2): Srawley's fit (J. E. Srawley, Int. J. Fracture 12 (1976) 475-476;
    ASTM E399), 0.5 % for 0 <= alpha <= 1:
    K = sigma_N·sqrt(D)·sqrt(alpha)·[1.99 - alpha(1-alpha)(2.15 - 3.93 alpha + 2.7 alpha^2)]
        / ((1 + 2 alpha)(1 - alpha)^(3/2))."""
    p = 1.99 - alpha * (1.0 - alpha) * (2.15 - 3.93 * alpha + 2.7 * alpha**2)
    return alpha * p * p / ((1.0 + 2.0 * alpha) ** 2 * (1.0 - alpha) ** 3)


def bend_g_prime(alpha, h=1e-6):
    return (bend_g(alpha + h) - bend_g(alpha - h)) / (2.0 * h)


def fit_power_law(x, y):
    """Least-squares exponent m and prefactor C of y = C·x^m (in logs)."""
    m, lnc = np.polyfit(np.log(x), np.log(y), 1)
    return m, math.exp(lnc)


def fit_bazant(size, sigma_n, f_t):
    """Bažant's size-effect law sigma_N = B·f_t/sqrt(1 + D/D_0) (Bažant 1984) by his linear
    regression (f_t/sigma_N)^2 = A + C·D, B = 1/sqrt(A), D_0 = A/C (Bažant & Planas 1998).
    Returns B, D_0 and the regression's coefficient of determination."""
    y = (f_t / np.asarray(sigma_n)) ** 2
    c, a = np.polyfit(np.asarray(size), y, 1)
    resid = y - (a + c * np.asarray(size))
    r2 = 1.0 - float(np.sum(resid**2)) / float(np.sum((y - y.mean()) ** 2))
    return 1.0 / math.sqrt(a), a / c, r2


# ---- running ldem ------------------------------------------------------------------------------
def run_case(ldem, case_toml, out, sets, threads=1):
    """ldem run CASE --out OUT --no-plots -q -t THREADS --set ...; returns (summary, wall)."""
    cmd = [ldem, "run", case_toml, "--out", out, "--no-plots", "-q", "-t", str(threads)]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        sys.stderr.write(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
        sys.exit(2)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f), wall


def read_csv(out, name):
    return np.genfromtxt(os.path.join(out, name), delimiter=",", names=True)


def check_ldem(path):
    ldem = os.path.abspath(path)
    if not os.access(ldem, os.X_OK):
        sys.exit(f"{path} is not an executable")
    return ldem


def series_arguments(doc, prefix):
    """The command line of a ladder check that runs a series (cases/08, cases/10): LDEM, --full,
    --out, --jobs, --markdown. Returns (args, the checked ldem path, the work folder, which exists)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("ldem")
    ap.add_argument("--full", action="store_true", help="the validation series (~10 min)")
    ap.add_argument("--out", help="keep the runs in this folder")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--markdown", help="write the tables to this file (markdown)")
    args = ap.parse_args()
    ldem = check_ldem(args.ldem)
    work = os.path.abspath(args.out) if args.out else tempfile.mkdtemp(prefix=prefix)
    os.makedirs(work, exist_ok=True)
    return args, ldem, work


# ---- tables ------------------------------------------------------------------------------------
def markdown_table(head, rows):
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def print_table(head, rows):
    table = [tuple(head)] + [tuple(str(c) for c in r) for r in rows]
    widths = [max(len(r[i]) for r in table) for i in range(len(head))]
    for i, r in enumerate(table):
        print("  ".join(c.rjust(w) for c, w in zip(r, widths)))
        if i == 0:
            print("  ".join("-" * w for w in widths))


class Checks:
    """Pass/fail rows: quantity, measured, closed form, error, tolerance."""

    def __init__(self):
        self.rows = []

    def rel(self, quantity, value, theory, tol):
        err = value / theory - 1.0
        self.rows.append((quantity, f"{value:.4g}", f"{theory:.4g}", f"{100 * err:+.1f}%",
                          f"{100 * tol:.3g}%", abs(err) <= tol))

    def abs(self, quantity, value, theory, tol):
        err = value - theory
        self.rows.append((quantity, f"{value:.4g}", f"{theory:.4g}", f"{err:+.3g}", f"{tol:.3g}",
                          abs(err) <= tol))

    def report(self):
        head = ("check", "ldem", "closed form", "error", "tolerance", "result")
        print_table(head, [r[:5] + ("PASS" if r[5] else "FAIL",) for r in self.rows])
        failed = sum(not r[5] for r in self.rows)
        print(f"{len(self.rows) - failed}/{len(self.rows)} PASS")
        return 1 if failed else 0

    def markdown(self):
        head = ("check", "ldem", "closed form", "error", "tolerance", "result")
        return markdown_table(head, [r[:5] + ("PASS" if r[5] else "FAIL",) for r in self.rows])
