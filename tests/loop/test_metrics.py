#!/usr/bin/python3
"""Unit tests of loop/ldemloop/metrics.py against values computed by hand (each check can fail).

    /usr/bin/python3 tests/loop/test_metrics.py      -> "N passed, 0 failed", exit 0
"""

import math
import os
import sys

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "loop"))
sys.path.insert(0, os.path.join(ROOT, "validation", "measured"))

from ldemloop import metrics, selection  # noqa: E402
from ldemloop.observe import Observation  # noqa: E402

passed, failed = 0, 0


def check(name, ok, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print(f"ok    {name}")
    else:
        failed += 1
        print(f"FAIL  {name}: {detail}")


def close(a, b, tol=1e-12):
    return abs(a - b) <= tol * max(1.0, abs(b))


# curve RMS: residual (3, -4) -> sqrt((9 + 16)/2) = sqrt(12.5) = 3.5355..., peak 10 -> 0.35355
v = metrics.curve_rms(np.array([3.0, -4.0]), 10.0)
check("curve_rms of (3, -4) over peak 10 is sqrt(12.5)/10", close(v, math.sqrt(12.5) / 10), v)

# peak error: model max 11, measured max 10 -> +0.1
v = metrics.peak_error(np.array([1.0, 11.0, 3.0]), np.array([2.0, 10.0, 9.0]))
check("peak_error (11 vs 10) = +0.1", close(v, 0.1), v)

# area of a triangle 0..2 peak 1 at x = 1: 1.0; a model 1.5 times as high: error +0.5
x = np.array([0.0, 1.0, 2.0])
check("area of a triangle (base 2, height 1) = 1", close(metrics.area(x, np.array([0.0, 1.0, 0.0])), 1.0))
v = metrics.energy_error(x, np.array([0.0, 1.5, 0.0]), np.array([0.0, 1.0, 0.0]))
check("energy_error of a 1.5x curve = +0.5", close(v, 0.5), v)

# band fraction: values 1, 2, 3, 4 in band [1.5, 3.5] -> 2 of 4 (bounds inclusive: 3.5 counts)
v = metrics.band_fraction(np.array([1.0, 2.0, 3.0, 3.5]), np.full(4, 1.5), np.full(4, 3.5))
check("band_fraction: 3 of 4 inside [1.5, 3.5] (inclusive)", close(v, 0.75), v)

# runs test: + + - - + -  -> n+ = 3, n- = 3, runs = 4; mu = 2*3*3/6 + 1 = 4; z = 0
runs, mu, z = metrics.runs_test(np.array([1, 2, -1, -2, 3, -3], float))
check("runs of ++--+- = 4, expected 4, z = 0", runs == 4 and close(mu, 4.0) and close(z, 0.0), (runs, mu, z))
# +++--- : runs 2, mu 4, var = 2*9*(18-6)/(36*5) = 1.2 -> z = -2/sqrt(1.2) = -1.8257
runs, mu, z = metrics.runs_test(np.array([1, 1, 1, -1, -1, -1], float))
check("runs of +++--- = 2, z = -2/sqrt(1.2)", runs == 2 and close(z, -2 / math.sqrt(1.2)), (runs, mu, z))
# alternating +-+-+-+- : runs 8, n = 8, mu = 5, var = 2*16*(32-8)/(64*7) = 1.7142857 -> z = 3/1.309 = 2.2913
runs, mu, z = metrics.runs_test(np.array([1, -1] * 4, float))
check("alternating signs: z = 3/sqrt(12/7)", runs == 8 and close(z, 3 / math.sqrt(12 / 7)), (runs, mu, z))

# lag-1 autocorrelation of (1, -1, 1, -1): mean 0, sum of products = -3, sum of squares = 4 -> -0.75
v = metrics.lag1_autocorrelation(np.array([1.0, -1.0, 1.0, -1.0]))
check("lag-1 autocorrelation of 1,-1,1,-1 = -0.75", close(v, -0.75), v)
# (1, 2, 3): d = (-1, 0, 1): products 0 + 0 = 0 -> 0
v = metrics.lag1_autocorrelation(np.array([1.0, 2.0, 3.0]))
check("lag-1 autocorrelation of 1,2,3 = 0", close(v, 0.0), v)

# correlation with x: e = 2x + 1 -> +1; e = -x -> -1
xx = np.arange(5.0)
check("correlation of a rising line = +1", close(metrics.correlation(xx, 2 * xx + 1), 1.0))
check("correlation of a falling line = -1", close(metrics.correlation(xx, -xx), -1.0))

# model_at: the model from the origin, a snap-back point dropped, constant beyond the end
xm = np.array([1.0, 2.0, 1.5, 3.0])
ym = np.array([10.0, 20.0, 99.0, 30.0])
v = metrics.model_at(np.array([0.5, 1.5, 2.5, 4.0]), xm, ym)
check("model_at: origin start, snap-back dropped, last value beyond end",
      np.allclose(v, [5.0, 15.0, 25.0, 30.0]), v)

# regions: y = (0, 5, 9.5, 10, 9.2, 4, 1) -> peak band >= 9: indices 2, 3, 4; pre 0, 1; post 5, 6
xr = np.arange(7.0)
yr = np.array([0, 5, 9.5, 10, 9.2, 4, 1.0])
rg = metrics.regions(xr, yr)
check("regions: pre-peak 0,1; peak 2,3,4; post-peak 5,6",
      list(np.where(rg["pre_peak"])[0]) == [0, 1] and list(np.where(rg["peak"])[0]) == [2, 3, 4]
      and list(np.where(rg["post_peak"])[0]) == [5, 6], rg)

# structure: white noise is not structured, a smooth bump of the same size is
rng = np.random.default_rng(1)
noise = rng.normal(0, 1, 1000)
xs = np.linspace(0, 1, 1000)
s = metrics.structure(xs, noise, np.sin(np.pi * xs), 1.0)
check("white noise (n = 1000) is not structured", not s["structured"], (s["runs_z"], s["lag1_autocorrelation"]))
bump = np.sin(2 * np.pi * xs) + 0.3 * noise
s = metrics.structure(xs, bump, np.sin(np.pi * xs), 1.0)
check("a smooth residual with 30 % noise is structured", s["structured"], (s["runs_z"], s["lag1_autocorrelation"]))

# curve_metrics on an observation with a band and a mask
o = Observation("t", "s", "m", "cmod", "load", np.array([0.0, 1.0, 2.0]), np.array([0.0, 10.0, 4.0]),
                np.array([0.0, 9.0, 3.0]), np.array([0.0, 11.0, 5.0]), np.array([True, True, False]),
                np.array([False, False, True]))
cm = metrics.curve_metrics(o, np.array([0.0, 12.0, 4.5]))
check("curve_metrics: rms = sqrt((0 + 4 + 0.25)/3)/10", close(cm["rms"], math.sqrt(4.25 / 3) / 10), cm)
check("curve_metrics: band fraction 2/3 (12 is outside [9, 11])", close(cm["band_fraction"], 2 / 3), cm)
cm = metrics.curve_metrics(o, np.array([0.0, 12.0, 4.5]), o.held_out)
check("curve_metrics on the held-out point: rms = 0.5/10 (normalised by the whole curve's peak)",
      close(cm["rms"], 0.05), cm)

# selection: score and margin
check("score = rms * (1 + 0.1 k)", close(selection.score(0.1, 2), 0.12))
cands = [{"name": "a", "score": 0.85}, {"name": "b", "score": 0.5}, {"name": "c", "score": None}]
check("choose: the best candidate beating the margin", selection.choose(1.0, cands) == "b")
check("choose: none when no candidate beats (1 - margin)", selection.choose(1.0, [{"name": "a", "score": 0.85}]) is None)
check("verdict: none + structured -> unexplained structured residual",
      selection.verdict(None, True) == "unexplained structured residual")

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
