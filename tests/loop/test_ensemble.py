#!/usr/bin/python3
"""`ldem ensemble` (loop/ldemloop/ensemble.py): a tiny ensemble of the Zhang–Paulino plate, run with local
processes (through the ldem binary's handover) and on a local Dask cluster, gives byte-identical tables and
report; its members are the seeded realisations (member 1 = `ldem run` with jitter seed 2, bit for bit) and
differ from each other; bad command lines exit 2 naming the option.

    /usr/bin/python3 tests/loop/test_ensemble.py LDEM

Case: cases/zhang_paulino/case1_homogeneous.toml on a 30 × 30 lattice of Lc = 0.1 mm (k_r = 1.2 > 1), 10 µs
(the crack branches at about 6 µs), 3 members with node jitter 0.05 Lc (about 0.6 s of CPU each).
"""

import atexit
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib

import numpy as np

from ldemloop import ensemble

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
CASE = os.path.join(ROOT, "cases", "zhang_paulino", "case1_homogeneous.toml")
SETS = ["lattice.spacing=1e-4", "lattice.modules=[30,30,1]", "solver.end_time=10e-6"]
failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


def read(path):
    with open(path, "rb") as f:
        return f.read()


def main() -> int:
    ldem = os.path.abspath(sys.argv[1])
    work = tempfile.mkdtemp(prefix="ldem_ensemble_")
    atexit.register(shutil.rmtree, work, ignore_errors=True)  # (its runs are not needed once checked)
    common = [CASE, "--n", "3", "--perturb", "jitter=0.05"] + [a for s in SETS for a in ("--set", s)]
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "loop"))
    local = subprocess.run([ldem, "ensemble"] + common + ["--out", os.path.join(work, "local"), "--jobs", "2"],
                           capture_output=True, text=True, env=env)
    check("ldem ensemble (local processes) exits 0", local.returncode == 0, local.stderr[-800:])
    dask = subprocess.run([sys.executable, "-m", "ldemloop.ensemble"] + common +
                          ["--ldem", ldem, "--out", os.path.join(work, "dask"), "--dask", "--jobs", "2", "--no-plots"],
                          capture_output=True, text=True, env=env)
    check("python3 -m ldemloop.ensemble --dask exits 0", dask.returncode == 0, dask.stderr[-800:])
    check("the Dask run said where it ran", "Dask at" in dask.stdout, dask.stdout[:300])
    if local.returncode or dask.returncode:
        return 1
    for f in ("ensemble.csv", "members.csv", "ensemble.json"):
        check(f"{f}: the same bytes from local processes and from Dask",
              read(os.path.join(work, "local", f)) == read(os.path.join(work, "dask", f)))
    rep = json.load(open(os.path.join(work, "local", "ensemble.json")))
    seeds = []
    for i in range(3):
        with open(os.path.join(work, "local", f"member_{i:03d}", "case.toml"), "rb") as f:
            seeds.append(tomllib.load(f)["material"].get("jitter_seed"))
    check("each member's folder holds the case with its own seed (1, 2, 3)", seeds == [1, 2, 3], seeds)
    bars = rep["outputs"]["broken_bars"]["values"]
    check("the members are different realisations (broken bar counts differ)", len(set(bars)) == 3, bars)
    o = rep["outputs"]["fracture_energy"]
    v = np.array(o["values"])
    check("fracture energy: median and 5-95 % of the members' values",
          o["median"] == float(np.median(v)) and o["p05"] == float(np.percentile(v, 5)) and
          o["p95"] == float(np.percentile(v, 95)) and o["members"] == 3, o)
    check("the crack-speed history band covers the 3 members",
          (rep["crack_speed_history"] or {}).get("members") == 3, rep["crack_speed_history"])
    # member 1 (seed 2) is `ldem run` of the case with the jitter seeded 2: the same fracture history, bit for bit
    direct = os.path.join(work, "direct")
    p = subprocess.run([ldem, "run", CASE, "--out", direct, "--quiet", "--no-plots", "--threads", "1"] +
                       [a for s in SETS + ["material.position_jitter=0.05", "material.jitter_seed=2"]
                        for a in ("--set", s)], capture_output=True, text=True)
    check("member 1 = ldem run with jitter_seed = 2 (fracture.csv, broken_bars.csv)", p.returncode == 0 and all(
        read(os.path.join(direct, f)) == read(os.path.join(work, "local", "member_001", f))
        for f in ("fracture.csv", "broken_bars.csv")), p.stderr[-400:])
    check("ensemble.png written", os.path.getsize(os.path.join(work, "local", "ensemble.png")) > 10000)

    # a Weibull field of a constant property: the member's seed in a field with the case's mean
    case = tomllib.load(open(CASE, "rb"))
    sets = ensemble.perturbation_sets("weibull=fracture_energy", case, CASE, [], cv=0.1, correlation_length=1e-4)(7)
    check("weibull=fracture_energy: a Weibull field of mean 352.3, seed 7",
          sets == ['material.fracture_energy={ kind = "weibull", mean = 352.3, cv = 0.1, '
                   'correlation_length = 0.0001, seed = 7 }'], sets)
    sets = ensemble.perturbation_sets("weibull=fracture_energy", case, CASE,
                                      ['material.fracture_energy={ kind = "weibull", mean = 300.0, cv = 0.2, '
                                       'correlation_length = 2e-4 }'])(4)
    check("weibull= on a Weibull field given by --set: only its seed changes",
          sets == ["material.fracture_energy.seed=4"], sets)

    # bad command lines: exit 2, the message names the option (in this process: no run starts)
    graded = os.path.join(ROOT, "cases", "zhang_paulino", "case2b_graded_toughness.toml")
    particles = os.path.join(ROOT, "cases", "07_brazilian_particles", "case.toml")
    for args, says in (([CASE, "--n", "0", "--perturb", "jitter=0.05"], "--n 0"),
                       ([CASE, "--n", "2"], "--perturb"),
                       ([CASE, "--n", "2", "--perturb", "jitter=0.5"], "jitter=0.5"),
                       ([CASE, "--n", "2", "--perturb", "shuffle"], "unknown perturbation 'shuffle'"),
                       ([CASE, "--n", "2", "--perturb", "weibull=fracture_energy"], "--cv"),
                       ([CASE, "--n", "2", "--perturb", "weibull=toughness", "--cv", "0.1",
                         "--correlation-length", "1e-4"], "material.toughness"),
                       ([graded, "--n", "2", "--perturb", "weibull=fracture_energy", "--cv", "0.1",
                         "--correlation-length", "1e-4"], "'linear' field"),
                       ([particles, "--n", "2", "--perturb", "jitter=0.05"], "--perturb packing"),
                       ([os.path.join(work, "missing.toml"), "--n", "2", "--perturb", "jitter=0.05"], "missing.toml"),
                       ([CASE, "--n", "2", "--perturb", "jitter=0.05", "--jobs", "0"], "--jobs 0")):
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            code = ensemble.main(args + ["--ldem", ldem, "--out", os.path.join(work, "bad")])
        check(f"exit 2 naming it: {os.path.basename(args[0])} {' '.join(args[1:])}",
              code == 2 and says in err.getvalue(), (code, err.getvalue()[-300:]))
    print("all passed" if not failed else f"{failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
