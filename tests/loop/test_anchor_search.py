#!/usr/bin/python3
"""The anchored refit's search over its anchor node (run._anchored_search: the first anchors, run._walk_anchors,
run._scan_anchors) on a constructed problem, no simulation (< 1 s):

    /usr/bin/python3 tests/loop/test_anchor_search.py      -> "N passed, 0 failed", exit 0

The problem: a refit anchored at an l_ch node ends at that node (a refit is drawn to its anchor) with a scripted
objective per node, the profile of the mixed_mode pair measured on the `test` lattice (tests/loop/
test_anchored_refit.py --case mixed_mode): a plateau from the base fit's node 0.32 m to 0.25 m (1.26e-3, 1.28e-3),
lower towards the truth's node 0.20 m (8.3e-4 at 0.16 m, 1.1e-4 at 0.20 m). Checked, each failing before the scan:
  - the walk alone stops on the plateau (the local minimum the scan is for);
  - the search (walk, then scan every second node, then a walk from the scan's best) ends at the truth's node;
  - where the walk already reached the best node, the search returns the walk's refit itself (a candidate is unchanged
    by the scan, which only adds refits);
  - a scan the budget stops keeps the walk's refit and says so (search["finished"], "stopped");
  - an effect that does not change the simulated case (compliance, size_effect, ...: the same curves at every
    anchor) is not scanned (run._enters_by_increment);
  - a refit held in its node's cell (run._refit_in_cell) evaluates only points whose l_ch lies in the cell;
  - the scan's order over a wide range: coarse to fine, every second node of the bounds and no other;
  - the scan's share of the budget (run._spending_at_most): a run beyond ANCHOR_SCAN_SHARE of what the ledger had
    left is refused inside, and outside the ledger is as before (allowance, not refused).
"""

import math
import sys
from types import SimpleNamespace

from ldemloop import budget, effects, run
from ldemloop.simulate import LOG_LCH_STEP

from checks import check, summary  # noqa: E402 (the shared pass/fail count)


def node(k):
    """The l_ch grid node k steps from 1 m."""
    return run.node_of(10 ** (k * LOG_LCH_STEP))


def index(lch):
    return round(math.log10(lch) / LOG_LCH_STEP)


class NodeProblem:
    """A refit anchored at node k ends at node k with objective profile[k]; the starts (the effect switched off, at
    the base fit's node) cost `off` there; the bounds' l_ch nodes are those of the profile. fit() raises
    BudgetExhausted from the refit number budget_fits + 1 on (None: never)."""

    def __init__(self, profile, off, budget_fits=None):
        self.profile, self.off, self.budget_fits, self.fitted = dict(profile), off, budget_fits, []
        ks = sorted(profile)
        self.material = SimpleNamespace(free=[SimpleNamespace(name="lch", lo=node(ks[0]), hi=node(ks[-1]),
                                                              start=node(ks[-1]))])

    def fit(self, e, starts=None, anchor=None):
        if self.budget_fits is not None and len(self.fitted) >= self.budget_fits:
            raise budget.BudgetExhausted("fake", 1.0, 1.0, 1.0)
        self.fitted.append(index(anchor))
        return {"objective": self.profile[index(anchor)], "theta": {"lch": node(index(anchor))}, "evaluations": 1,
                "converged": True}

    def objective(self, theta, e, anchor=None, part="calibration"):
        return self.off if theta.get("off") else self.profile[index(anchor)]

    def l_ch(self, theta):
        return theta["lch"]


# the measured profile: nodes 0.10 .. 0.40 m (k = -10 .. -4); base fit and starting values at 0.32 m (k = -5)
MEASURED = {-10: 1.26e-3, -9: 1.27e-3, -8: 8.3e-4, -7: 1.1e-4, -6: 1.28e-3, -5: 1.26e-3, -4: 1.27e-3}
OFF = 2.1e-3          # the base model (effect switched off) at its node


def search(profile, budget_fits=None, scan=True):
    p = NodeProblem(profile, OFF, budget_fits)
    start = {"lch": node(-5), "off": True}
    return p, run._anchored_search(p, None, None, [(node(-5), [start]), (node(-5), [start])], [start], scan=scan)


p = NodeProblem(MEASURED, OFF)
start = {"lch": node(-5), "off": True}
tried = []
first = run._refit_anchored(p, None, None, node(-5), [start], tried)
walked = run._walk_anchors(p, None, None, first, [start], tried)
check("the walk alone stops on the plateau at the base fit's node 0.32 m (the local minimum)",
      index(walked[1]) == -5 and sorted(p.fitted) == [-6, -5, -4], (walked[1], p.fitted))

p, (f, anchor, rec) = search(MEASURED)
check("the search ends at the truth's node 0.20 m, objective 1.1e-4", index(anchor) == -7 and f["objective"] == 1.1e-4,
      (anchor, f, rec))
check("the scan fitted at every second node from the walk's (0.13 and 0.20 m), coarse first, then the walk from "
      "0.20 m tried 0.16 m", [index(n) for n in rec["scanned"]] == [-9, -7] and p.fitted == [-5, -6, -4, -9, -7, -8]
      and rec["improved_by_scan"] and rec["finished"], (rec, p.fitted))

best_at_walk = {**MEASURED, -7: 1.3e-3, -8: 1.3e-3}
p, (f, anchor, rec) = search(best_at_walk)
tried = []
p2 = NodeProblem(best_at_walk, OFF)
walk_only = run._walk_anchors(p2, None, None, run._refit_anchored(p2, None, None, node(-5), [start], tried), [start],
                              tried)
check("where the walk reached the best node the search returns the walk's refit (unchanged), the scan's refits only "
      "added", index(anchor) == -5 and f == walk_only[0] and not rec["improved_by_scan"] and len(rec["scanned"]) == 2,
      (anchor, f, rec))

p, (f, anchor, rec) = search(MEASURED, budget_fits=3)
check("a scan the budget stops keeps the walk's refit and says so", index(anchor) == -5 and f["objective"] == 1.26e-3
      and not rec["finished"] and rec["stopped"].startswith("scan at") and rec["scanned"] == [], (anchor, f, rec))

p, (f, anchor, rec) = search(MEASURED, scan=False)
check("no scan for an effect that does not change the simulated case (the walk's refit, no scanned node)",
      index(anchor) == -5 and rec["scanned"] == [] and "none" in rec.get("scan", "")
      and run._enters_by_increment(effects.SofteningShape(), None)
      and not run._enters_by_increment(effects.Effect(), None), (anchor, rec))

class CellProblem:
    """E, f_t and G_f fitted: objective() records the l_ch of every point a fit evaluates; fit() evaluates its starts
    and the corners of the unit cube of its parameters (as the differential evolution may) and returns the lowest."""

    def __init__(self):
        self.material = SimpleNamespace(free=[effects.Param("young_modulus", "Pa", 1e10, 5e10, log=True, start=3e10),
                                              effects.Param("tensile_strength", "Pa", 1e6, 5e6, log=True, start=3e6),
                                              effects.Param("fracture_energy", "J/m2", 30, 300, log=True, start=100)])
        self.seen = []

    def l_ch(self, th):
        return th["young_modulus"] * th["fracture_energy"] / th["tensile_strength"] ** 2

    def parameters(self, effect):
        return list(self.material.free)

    def objective(self, theta, effect, anchor=None, part="calibration"):
        self.seen.append((self.l_ch(theta), anchor, dict(theta)))
        return abs(math.log(theta["tensile_strength"] / 2.5e6))

    def fit(self, effect, starts=None, anchor=None):
        params = self.parameters(effect)
        points = list(starts) + [{p.name: p.from_unit(c >> i & 1) for i, p in enumerate(params)}
                                 for c in range(2 ** len(params))]
        best = min(points, key=lambda th: self.objective(th, effect, anchor))
        return {"theta": best, "objective": self.objective(best, effect, anchor), "evaluations": len(points)}


cp = CellProblem()
cell_node = node(-6)          # 0.25 m; the starting values' l_ch is 0.33 m, outside its cell
refit, at = run._refit_in_cell(cp, None, cell_node, [{"young_modulus": 3e10, "tensile_strength": 3e6,
                                                       "fracture_energy": 100}], [])
inside = all(abs(math.log10(lch / cell_node)) <= 0.05 and a == cell_node for lch, a, _ in cp.seen)
start_point = next(th for _, _, th in cp.seen if th["young_modulus"] == 3e10)
check("a refit held in its node's cell: every point it evaluates has its l_ch within half a grid step of the node "
      "(where G_f's bounds stop it, E and f_t take the rest), anchored there; the result in the problem's parameters",
      inside and at == cell_node and set(refit["theta"]) == {"young_modulus", "tensile_strength", "fracture_energy"}
      and abs(math.log10(cp.l_ch(refit["theta"]) / cell_node)) <= 0.05
      and start_point["tensile_strength"] == 3e6 and start_point["fracture_energy"] != 100, (cp.seen, refit))

lo, hi, centre = node(-20), node(20), node(0)
order = [index(n) for n in run._scan_nodes(centre, lo, hi)]
check("the scan over two decades either side: every second node, coarse to fine",
      sorted(order) == [k for k in range(-20, 21) if k and k % 2 == 0]
      and order[:12] == [-16, 16, -8, 8, -4, 4, -12, 12, -20, 20, -2, 2], order)
check("the scan stays within the bounds' nodes", [index(n) for n in run._scan_nodes(node(-5), node(-10), node(-4))]
      == [-9, -7], run._scan_nodes(node(-5), node(-10), node(-4)))

# bounds of four decades, the objective flat but for a lower node 0.4 decade from the base fit's and a still lower
# one 0.8 decade away: the scan looks within run.ANCHOR_SCAN_RADIUS (0.5 decade) of the walk's node only
wide = {k: 1.26e-3 for k in range(-25, 16)}
wide.update({-9: 5e-4, -13: 1e-4})
p, (f, anchor, rec) = search(wide)
check("the scan keeps within half a decade of the walk's node (-9 found, -13 not looked at)",
      run.ANCHOR_SCAN_RADIUS == 0.5 and sorted(index(n) for n in rec["scanned"]) == [-9, -7, -3, -1]
      and index(anchor) == -9 and -13 not in p.fitted, (rec, p.fitted))

meter = budget.Meter(100.0, 1.0)
led = meter.ledger("candidate", 10.0)
with meter.charging(led):
    meter.admit([("a", 4.0)])
    refused_inside = None
    with run._spending_at_most(meter, run.ANCHOR_SCAN_SHARE):       # 0.5 of the 6 s left: up to 7 s spent
        meter.admit([("b", 2.0)])
        try:
            meter.admit([("c", 2.0)])
        except budget.BudgetExhausted as x:
            refused_inside = x
    after = (led.allowance_s, led.refused, led.spent_s)
    meter.admit([("c", 2.0)])
check("the scan's share: a run beyond half of what the ledger had left is refused inside",
      run.ANCHOR_SCAN_SHARE == 0.5 and refused_inside is not None and "7 s" in str(refused_inside), str(refused_inside))
check("outside the scan the ledger is as before: its allowance, not refused, the run then admitted",
      after == (10.0, None, 6.0) and led.spent_s == 8.0 and led.record()["finished"], (after, led.record()))

sys.exit(summary())
