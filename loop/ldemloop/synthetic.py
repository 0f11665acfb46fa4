"""Synthetic datasets made with ldem itself, in the documented format (validation/measured/FORMAT.md), from a
kind's `example` (kind.Kind.example, in ldemloop/kinds/<kind>.py): the self-test of every kind
(tests/loop/test_kinds.py) and the blind trials (validation/loop_blind/run_trials.py) write their data here.

make_dataset(folder, kind, ldem, cache[, example]): one quasi-static run of the kind's builder at the example's lattice
(`example`: a variant of the kind's, e.g. its "quick" one merged into it; quick_example) with
E known, f_t = F_T_TRUE and G_f such that l_ch = E·G_f/f_t² sits on a node of the cache's l_ch grid
(simulate.LOG_LCH_STEP; between nodes the model is interpolated and cannot reproduce the truth exactly), sampled at
POINTS abscissae, with NOISE white noise (seeded) on the ordinate; the loop's base fit then starts at 0.8·f_t within
[0.7, 1.4]·f_t. Why these numbers: tests/loop/test_kinds.py.
"""

import os

import numpy as np

from . import metrics
from .kinds import KINDS as _REGISTRY
from .kinds import get as kind_of
from .simulate import LOG_LCH_STEP, Runner, SpecimenModel

E_TRUE = 30e9
F_T_TRUE = 3.0e6
LCH_TRUE = 10 ** (-10 * LOG_LCH_STEP)          # 0.1 m: on a grid node
G_F_TRUE = LCH_TRUE * F_T_TRUE ** 2 / E_TRUE   # 30 J/m²
F_T_TOL = 0.02
UCS_TOL = 0.04
NOISE = 0.01
STEPS = 150        # of the synthetic run: as many as the loop's runs (run.STEPS), so both resolve the peak alike
POINTS = 120

# the examples of the kinds that have one (kind name -> kind.Kind.example)
KINDS = {name: k.example for name, k in _REGISTRY.items() if k.example is not None}


def resolution_of(kind: str) -> str:
    """The lattice a kind's synthetic data are made on, and the loop is run on: its example's "resolution", else test."""
    return KINDS[kind].get("resolution", "test")


EXPERIMENT = """[dataset]
format = 1
name = "{name}"
kind = "{kind}"
title = "synthetic {kind} made with ldem (tests/loop/test_kinds.py)"

[specimens.block]
{specimen}

[materials.concrete]
young_modulus = {{ value = {E}, status = "known" }}
tensile_strength = {{ value = {ft0}, status = "fit", bounds = [{lo}, {hi}] }}
fracture_energy = {{ value = {gf}, status = "known" }}
density = {{ value = 2400, status = "known" }}

[loading]
{loading}

[data.curve]
type = "curve"
file = "curve.csv"
x = "{xq}"
y = "{yq}"

[split]
{split}
"""
SPLIT = 'calibration = [{ data = "curve", part = "pre_peak" }]\nheld_out = [{ data = "curve", part = "post_peak" }]'


def quick_example(kind: str) -> dict | None:
    """The kind's example with its "quick" variant (a cheaper specimen or lattice) merged in, or None without one."""
    k = KINDS[kind]
    return {**k, **k["quick"]} if "quick" in k else None


def make_dataset(folder, kind, ldem, cache, example=None):
    """Returns the synthetic run's peak ordinate, its peak increment, its last increment and its crack path
    (SimCurve.path, None if the kind reads none)."""
    k = example or KINDS[kind]
    b = kind_of(kind)
    g = b.geometry(k["spec"], k["load"], k.get("resolution", "test"))
    model = SpecimenModel("synthetic", b, g, Runner(ldem, cache, 2), k["final"], STEPS, 2400.0)
    c = model.direct(E_TRUE, F_T_TRUE, G_F_TRUE, {})
    xq, yq = k["x"][0], k["y"][0]
    x = c.channels[xq]
    y = c.load * b.ordinate_factor(yq, g)
    ip = int(np.argmax(y))
    if k.get("record") == "first_drop":
        # the first increment after which the load falls by more than 2 %; the record ends just after it
        ip = next(i for i in range(1, len(y) - 1) if y[i + 1] < 0.98 * y[i])
        xs = np.linspace(x[ip] * 1.1 / POINTS, 1.1 * x[ip], POINTS)
    else:
        # the record: up to the peak and as far again (or the run's end), on the model's monotonic branch
        xs = np.linspace(x[ip] * 2 / POINTS, min(2 * x[ip], x.max()), POINTS)
    ys = metrics.model_at(xs, x, y)
    ys = ys + np.random.default_rng(7).normal(0.0, NOISE * float(np.max(y)), POINTS)
    write_dataset(folder, kind, xs, ys, "tests/loop/test_kinds.py", (0.7, 1.4), k.get("split", SPLIT), k)
    return float(np.max(y)), int(ip), len(y) - 1, c.path


def write_dataset(folder, kind, xs, ys, writer, ft_bounds, split, example=None):
    """A dataset folder in the documented format (FORMAT.md) for the curve (xs, ys) in SI units: curve.csv in the
    kind's file units, experiment.toml (the specimen and loading of `example`, default the kind's) with E and G_f
    known and f_t fitted from 0.8·F_T_TRUE within ft_bounds·F_T_TRUE, the split, and PROVENANCE.md naming the
    writer."""
    k = example or KINDS[kind]
    xq, xu, xf = k["x"]
    yq, yu, yf = k["y"]
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "curve.csv"), "w") as f:
        f.write(f"# synthetic ({kind}, {writer})\n{xq} [{xu}],{yq} [{yu}]\n")
        for a, v in zip(xs, ys):
            f.write(f"{a * xf:.9g},{v * yf:.9g}\n")
    with open(os.path.join(folder, "experiment.toml"), "w") as f:
        f.write(EXPERIMENT.format(name=os.path.basename(folder), kind=kind, specimen=k["specimen"],
                                  loading=k["loading"], E=E_TRUE, ft0=0.8 * F_T_TRUE, lo=ft_bounds[0] * F_T_TRUE,
                                  hi=ft_bounds[1] * F_T_TRUE, gf=G_F_TRUE, xq=xq, yq=yq, split=split))
    with open(os.path.join(folder, "PROVENANCE.md"), "w") as f:
        f.write(f"Synthetic data written by {writer} (one ldem quasi-static run plus 1 % white "
                "noise). Not a measurement.\n")
