#!/usr/bin/python3
"""Equal steps against event steps (quasi_static.event_bars) on an L-panel whose post-peak branch equal steps
pick by their size.

    /usr/bin/python3 validation/quasi_static/event_steps/run.py LDEM [--out DIR] [--check]

Runs case.toml (150 steps) to two final controls 2 % apart, 5.65e-4 and 5.75e-4 m, three ways: equal steps at
the loop's tolerance 1e-3, equal steps at 1e-6, and event steps (event_bars = 1) at 1e-6; prints the peak load
of each, the spread of each pair and the wall time. A quasi-static curve should not depend on where the control
stops: the pair's peaks should agree.

--check (the ctest validation/quasi_static_event_steps) fails unless the event pair's peaks agree within 2 %:
measured 0.01 % for this pair and 1.3 % over eight variants (five final controls 5.65–5.75e-4 m, and 150, 300
and 600 steps to 4e-4 m; README.md), against 2.9 % (1e-6) and 9.1 % (1e-3) for equal steps on this pair. The
check reads the event pair only, so with --check the four equal-step runs (the comparison) are left out; run
without --check to print all three ways.
"""

import argparse
import os
import sys
import tempfile
import time

from ldemloop import ldemrun

HERE = os.path.dirname(os.path.abspath(__file__))
FINALS = (5.65e-4, 5.75e-4)
WAYS = (("equal steps, tolerance 1e-3", {"quasi_static.tolerance": "1e-3"}),
        ("equal steps, tolerance 1e-6", {"quasi_static.tolerance": "1e-6"}),
        ("event steps, tolerance 1e-6", {"quasi_static.tolerance": "1e-6", "quasi_static.event_bars": "1"}))
TOLERANCE = 0.02  # see the docstring: twice the largest spread measured over eight variants


def run(ldem, out, final, settings):
    sets = [f"quasi_static.final_control={final!r}"] + [f"{k}={v}" for k, v in settings.items()]
    t0 = time.time()
    p = ldemrun.run(ldem, os.path.join(HERE, "case.toml"), out, sets, threads=1, quiet=False, plots=True, check=False)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(p.args)} failed ({p.returncode}): {p.stderr.strip()[-400:]}")
    s = ldemrun.read_summary(out)
    return s["quasi_static"]["peak_reaction"], s["broken_bars"], time.time() - t0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("ldem")
    ap.add_argument("--out", default=None)
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    work = a.out or tempfile.mkdtemp(prefix="ldem_event_steps_")
    spreads = {}
    for label, settings in (WAYS[2:] if a.check else WAYS):
        peaks = []
        for final in FINALS:
            name = f"{label.split(',')[0].replace(' ', '_')}_{settings['quasi_static.tolerance']}_{final:g}"
            peak, broken, wall = run(a.ldem, os.path.join(work, name), final, settings)
            peaks.append(peak)
            print(f"{label:28s} final control {final:.3e} m: peak {peak:8.2f} N, {broken} broken bars, {wall:5.1f} s")
        spreads[label] = abs(peaks[0] - peaks[1]) / max(peaks)
        print(f"{label:28s} spread of the peaks {100 * spreads[label]:.2f} %")
    if not a.check:
        return 0
    ev = spreads[WAYS[2][0]]
    ok = ev <= TOLERANCE
    print("check:", "passed" if ok else f"FAILED: event steps' peaks {100 * ev:.2f} % apart (> {100 * TOLERANCE:.0f} %)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
