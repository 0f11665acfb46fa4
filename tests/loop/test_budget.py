#!/usr/bin/python3
"""`--resolution auto` (loop/ldemloop/budget.py): the estimate against hand-computed values, the choice of the
finest resolution within the budget (and of the coarsest when none fits), and the command line's refusal of a
non-positive budget. No simulation (< 2 s).

    /usr/bin/python3 tests/loop/test_budget.py
"""

import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
from ldemloop import budget

failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


# Two specimens probed at 2 s and 1 s on 56-module lattices; 224 modules at coarse (4x), 1400 at normal (25x).
probes = {"a": (2.0, 56), "b": (1.0, 56)}
modules = {"test": {"a": 56, "b": 56}, "coarse": {"a": 224, "b": 224}, "normal": {"a": 1400, "b": 1400}}
est = budget.estimate(probes, modules, runs_per_specimen=10)
q = budget.COST_EXPONENT
# by hand: 10 runs x (2 + 1) s x (modules ratio)^q
for r, ratio in (("test", 1.0), ("coarse", 4.0), ("normal", 25.0)):
    want = 10 * 3.0 * ratio ** q * budget.WALL_PER_RUN_WALL
    check(f"estimate {r} = {want:.4g} s", abs(est[r] - want) < 1e-9 * want, est[r])

# the finest that fits; a budget between the coarse and normal estimates gives coarse
mid = 0.5 * (est["coarse"] + est["normal"])
check("choose: coarse between the coarse and normal estimates", budget.choose(est, mid) == ("coarse", True),
      budget.choose(est, mid))
check("choose: normal above its estimate", budget.choose(est, 1.01 * est["normal"]) == ("normal", True))
check("choose: the coarsest, flagged, when nothing fits", budget.choose(est, 0.5 * est["test"]) == ("test", False))

# pick(): the probe is called once per specimen on the coarsest lattice, the record says what was chosen
calls = []


def probe(spec):
    calls.append(spec)
    return {"a": 2.0, "b": 1.0}[spec]


# a budget of 1 min: the test estimate (30 s) fits, coarse (30·4^q s > 60 s) does not
res, rec = budget.pick(probe, lambda s, r: modules[r][s], ["a", "b"], budget_min=1.0, log=lambda *a: None,
                       runs_per_specimen=10)
want = "test"
check("pick: one probe per specimen", calls == ["a", "b"], calls)
check(f"pick: chooses {want}", res == want and rec["chosen"] == want and rec["fits_budget"], rec)
check("pick: the record holds every estimate", set(rec["estimated_loop_min"]) == set(budget.RESOLUTIONS),
      rec["estimated_loop_min"])
check("describe names the choice and the budget", "test" in budget.describe(rec) and "budget" in budget.describe(rec))

# the command line: --budget must be positive (argparse error, exit 2, before the dataset is read)
p = subprocess.run([sys.executable, os.path.join(ROOT, "loop", "ldem_loop.py"), "nowhere", "--ldem", "ldem",
                    "--out", "/tmp/ldem_budget_never_written", "--budget", "0"], capture_output=True, text=True)
check("--budget 0: exit 2 naming --budget", p.returncode == 2 and "--budget" in p.stderr, (p.returncode, p.stderr))

print(f"{failed} failed")
sys.exit(1 if failed else 0)
