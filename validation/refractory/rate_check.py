#!/usr/bin/python3
"""Rate check of a refractory run: rerun it with the platens (or the nose) at half speed.

    /usr/bin/python3 validation/refractory/rate_check.py RUN_DIR [RUN_DIR ...] [--ldem build/app/ldem]

RUN_DIR is a run folder of run_study.py (e.g. /tmp/ldem_refractory_3d/brazilian_hillerborg_3d).
The rerun has the same case and overrides (summary.json "overrides"), every [[wall]] velocity
and the nose velocity halved, and the end time and energy interval doubled (same closure at the
end, same number of rows); it goes to RUN_DIR_half.  Prints the failure load and strength of
both (run_study.analyse: the first peak for the 3D disc) and their ratio: a quasi-static test
gives the same strength at half the speed.
"""
import argparse
import json
import os
import subprocess
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
import run_study  # noqa: E402  (next to this script, first on the module path)


def halved(summary, case):
    spec = tomllib.load(open(case, "rb"))
    sets = list(summary["overrides"])
    for i, w in enumerate(spec.get("wall", [])):
        v = [0.5 * c for c in w.get("velocity", [0.0, 0.0, 0.0])]
        sets.append(f"wall[{i}].velocity=[{v[0]:.9g}, {v[1]:.9g}, {v[2]:.9g}]")
    for i, b in enumerate(spec.get("boundary", [])):
        if "velocity" in b:
            sets.append(f"boundary[{i}].velocity={0.5 * b['velocity']:.9g}")
    end = spec["solver"]["end_time"]
    for s in summary["overrides"]:  # an override of the end time wins over the case's
        if s.startswith("solver.end_time="):
            end = float(s.split("=", 1)[1])
    sets += [f"solver.end_time={2 * end:.9g}",
             f"output.energy_interval={2 * spec['output']['energy_interval']:.9g}"]
    return sets


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--ldem", default=os.path.join(run_study.ROOT, "build", "app", "ldem"))
    args = ap.parse_args()
    print("| run | strength [MPa] | at half speed [MPa] | ratio | balance (half) | run [s] |")
    print("|---|---|---|---|---|---|")
    for d in args.runs:
        d = d.rstrip("/")
        s = json.load(open(os.path.join(d, "summary.json")))
        name = os.path.basename(d)
        test = name.split("_")[0]
        dim = 3 if "_3d" in name else 2
        case = os.path.join(HERE, test + ("_3d" if dim == 3 else "") + ".toml")
        out = d + "_half"
        cmd = [args.ldem, "run", case, "--out", out, "--quiet", "--no-plots", "--threads", "1"]
        for x in halved(s, case):
            cmd += ["--set", x]
        t0 = time.time()
        subprocess.run(cmd, check=True, capture_output=True, text=True,
                       env=dict(os.environ, OMP_WAIT_POLICY="passive"))
        wall = time.time() - t0
        a, b = run_study.analyse(test, d, dim), run_study.analyse(test, out, dim)
        print(f"| {name} | {a['strength'] / 1e6:.3f} | {b['strength'] / 1e6:.3f} | "
              f"{b['strength'] / a['strength']:.3f} | {b['balance']:.2%} | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main()
