"""ldem loop: measured dataset -> simulated test -> fit -> residual -> candidate effects -> report.

    ldem loop DATASET_DIR [--out OUT_DIR] ...                    (the ldem binary runs this with itself)
    /usr/bin/python3 -m ldemloop DATASET_DIR --ldem PATH_TO_LDEM --out OUT_DIR [--jobs 2]
                                 [--resolution auto|test|coarse|normal] [--budget MINUTES]
                                 [--cache DIR] [--effects a,b] [--event-steps] [--no-lattice-error]
                                 [--scheduler ADDRESS] [--forward] [--bootstrap DRAWS]
                                 [--candidate-curves auto|exact|anchored] [--anchor-scan]

Exit status: 0 success; 2 a bad dataset or one the loop cannot simulate (the message names the file, key,
value, or the kind and what is supported); 1 a failed simulation (with the tail of ldem's stderr).
Writes OUT_DIR/report.json, report.md, curves.png and OUT_DIR/runs/ (the cached simulations).
"""

import argparse
import sys

from . import executor
from .budget import DEFAULT_BUDGET_MIN
from .errors import DatasetError, UnsupportedError
from .run import run_loop
from .simulate import SimulationError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="ldem loop", description=__doc__.splitlines()[1])
    ap.add_argument("dataset")
    ap.add_argument("--ldem", required=True, help="path of the ldem binary")
    ap.add_argument("--out", required=True)
    ap.add_argument("--jobs", type=int, default=2, help="simulations at once (at most 2)")
    ap.add_argument("--resolution", choices=("auto", "test", "coarse", "normal"), default="auto",
                    help="lattice: auto (default: the finest whose estimated loop time fits --budget, from a timed "
                         "probe run on the test lattice), test (self-tests), coarse, normal")
    ap.add_argument("--budget", type=float, default=None, metavar="MINUTES",
                    help=f"modelled run time the loop may spend (default {DEFAULT_BUDGET_MIN:g} min with --resolution "
                         "auto, none with an explicit resolution): no run is started that it cannot hold, and the "
                         "report lists what was not finished")
    ap.add_argument("--no-lattice-error", dest="lattice_error", action="store_false",
                    help="do not estimate the lattice error (the base model on the next finer or coarser lattice) "
                         "and select without it: for synthetic data made by ldem on the lattice fitted")
    ap.add_argument("--cache", default=None, help="directory of the run cache (default OUT_DIR)")
    ap.add_argument("--effects", default=None, help="comma-separated subset of the candidate effects")
    ap.add_argument("--event-steps", action="store_true",
                    help="quasi-static runs in event steps (event_bars = 1, tolerance 1e-6): curves that do not "
                         "depend on the increment, at 10-30x the run time")
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="run the simulations on the Dask distributed cluster at ADDRESS (tcp://host:8786; its "
                         "workers import ldemloop and share OUT_DIR's file system: ldemloop/executor.py)")
    ap.add_argument("--forward", action="store_true",
                    help="forward selection: further effects after the first, each cross-validated and penalised, and "
                         "pairs where none passes alone (forward.py; up to three refits of combined models per step)")
    ap.add_argument("--bootstrap", type=int, default=0, metavar="DRAWS",
                    help="block-bootstrap draws of the calibration points: how often each effect is selected, the "
                         "parameters' intervals, a selection chosen in fewer than 80 %% of the draws is tentative "
                         "(uncertainty.py; default 0: none)")
    ap.add_argument("--anchor-scan", action="store_true",
                    help="on the anchored path, after the walk over l_ch nodes, a refit at every second node within "
                         "half a decade of the walk's (run._scan_anchors): finds the truth's node where the walk stops "
                         "on a plateau, at about twice the candidates' runs")
    ap.add_argument("--candidate-curves", choices=("auto", "exact", "anchored"), default="auto",
                    help="how the candidates' curves are made: exact (runs on the product grid of l_ch and the "
                         "effect's parameters), anchored (the effect as an increment at l_ch nodes, searched over "
                         "them: run._anchored_search), auto (default: exact where the base fit's runs took under "
                         "run.EXACT_RUN_S s of CPU each, else anchored)")
    a = ap.parse_args(argv)
    try:
        if a.budget is not None and not a.budget > 0:
            ap.error(f"--budget: = {a.budget:g} min must be positive")
        if a.bootstrap < 0:
            ap.error(f"--bootstrap: = {a.bootstrap} draws must be 0 or more")
        if a.scheduler:
            try:
                executor.set_default(executor.create(scheduler=a.scheduler))
            except OSError as e:
                print(f"error: {e}", file=sys.stderr)
                return 2
        run_loop(a.dataset, a.ldem, a.out, a.jobs, a.resolution, a.cache,
                 only_effects=a.effects.split(",") if a.effects else None, budget_min=a.budget,
                 event_steps=a.event_steps, lattice_error=a.lattice_error, bootstrap_draws=a.bootstrap,
                 forward_selection=a.forward, candidate_curves=a.candidate_curves, anchor_scan=a.anchor_scan)
    except (DatasetError, UnsupportedError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0

