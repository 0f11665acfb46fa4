#!/usr/bin/python3
"""The plate builder of kind pmma_crack_path (loop/ldemloop/kinds/pmma_crack_path.py): its crack path from
a real run against a path known from symmetry, the case it writes, and its errors.

    /usr/bin/python3 tests/loop/test_plate.py LDEM

1. A 60 × 30 mm plate (test lattice, Lc = 30/14 mm) pulled along x between its two short edges (fixed x_min
   zone, x_max zone displaced in +x), with an edge notch from the bottom edge at mid-width. The notch opens in
   mode I and the crack must run straight up along the notch line to the top edge: the main crack read from
   the broken bars (broken_bar_midpoints → metrics.crack_polyline) must lie within Lc of that line on average
   and within 2·Lc at worst (the broken bars of a lattice crack band lie within ~Lc of its plane; the
   polyline is smoothed), reach within 2·Lc of the top edge, and leave the notch at a kink angle under 20°
   (a straight continuation is 0°; the chord is 4.5 mm = 2.1 Lc long, so half a module sideways, the width
   of the band of broken bars, is 13°; a crack kinked onto a lattice diagonal would be 45°).
2. The case of the Réthoré geometry: the hole becomes a named cylinder cut-out, the notch that starts on the
   hole's rim is extended Lc into the hole, the fixed zone fixes x (y only at its middle node), the driven zone
   only its controlled component; `ldem info` accepts it and reports notch bars.
3. Errors (the CLI, exit 2, naming the key): no contact zones; two displaced zones; a loaded zone; a driven
   direction that is not along x or y.
"""

import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))

from ldemloop.dataset import load_dataset
from ldemloop import metrics
from ldemloop.simulate import Runner, SpecimenModel, material_toml
from ldemloop.kinds import get as builder_for

failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


def main():
    ldem = sys.argv[1]
    tmp = tempfile.mkdtemp(prefix="ldem_plate_")
    b = builder_for("pmma_crack_path")
    try:
        # 1. straight mode-I crack from an edge notch
        W, H = 0.06, 0.03
        loading = {"contact": [{"edge": "x_min", "from": 0.0, "to": H, "motion": "fixed"},
                               {"edge": "x_max", "from": 0.0, "to": H, "motion": "displaced", "direction": (1.0, 0.0)}]}
        g0 = b.geometry({"width": W, "height": H, "thickness": 0.01}, loading, "test")
        xn = W / 2 + 0.25 * g0.spacing          # off the node columns: the notch cuts every bar across it
        spec = {"width": W, "height": H, "thickness": 0.01, "holes": [],
                "notches": [{"from": (xn, 0.0), "to": (xn, 0.25 * H)}]}
        g = b.geometry(spec, loading, "test")
        lc = g.spacing
        model = SpecimenModel("plate", b, g, Runner(ldem, os.path.join(tmp, "runs"), 2), 2e-5, 60, 1190.0)
        c = model.direct(3e9, 3e6, 3 * lc * 3e6 ** 2 / 3e9, {})    # G_f so that l_ch = E·G_f/f_t² = 3 Lc
        tip = np.array([xn, 0.25 * H])
        poly = metrics.crack_polyline(c.path, tip, link=lc)
        line = np.column_stack([np.full(50, xn), np.linspace(0.25 * H, H, 50)])
        dev = metrics.path_deviation(line, poly)
        print(f"      {len(c.path)} broken bars; main crack {metrics.arc_length(poly)[-1] * 1e3:.1f} mm, "
              f"deviation from the notch line mean {dev['mean'] / lc:.3f} Lc, max {dev['max'] / lc:.3f} Lc")
        check("edge-notched plate in tension: the crack follows the notch line (mean < Lc, max < 2 Lc)",
              dev["mean"] < lc and dev["max"] < 2 * lc, dev)
        check("the main crack reaches within 2 Lc of the top edge", poly[:, 1].max() > H - 2 * lc, poly[-1])
        kink = metrics.initial_direction_angle(poly, (0.0, 1.0), 0.2 * 0.75 * H)
        check(f"the crack leaves the notch straight (kink {kink:.1f} deg, |kink| < 20)", abs(kink) < 20.0, kink)
        check("the load peaks and falls (the crack grew through the ligament)",
              c.load[-1] < 0.5 * c.load.max(), (c.load.max(), c.load[-1]))

        # 2. the Réthoré case as written
        ds = load_dataset(os.path.join(ROOT, "validation", "measured", "rethore2018_pmma"))
        gr = b.geometry(ds.specimens["plate"], ds.loading_for("plate"), "test")
        text = b.case_toml(gr, "pmma", material_toml(0.02, {}, gr, 1190.0), 1e-5, 30)
        check("the hole is a named cylinder cut-out", 'shape = "cylinder"\nname = "hole0"' in text)
        a = np.array(ds.specimens["plate"]["notches"][0]["from"])
        bnd = np.array(ds.specimens["plate"]["notches"][0]["to"])
        u = (bnd - a) / np.linalg.norm(bnd - a)
        ext = a - gr.spacing * u
        check("the notch on the hole's rim is extended Lc into the hole",
              f"from = [{ext[0]!r}, {ext[1]!r}]" in text, text[text.find("[[lattice.notch]]"):][:120])
        check("fixed zone: x on the zone, y at its middle node; driven zone: only x",
              'nodes = "contact0"\ncomponent = "x"' in text and 'nodes = "contact0_mid"\ncomponent = "y"' in text
              and 'nodes = "contact1"\ncomponent = "y"' not in text, "")
        case = os.path.join(tmp, "pmma.toml")
        open(case, "w").write(text)
        p = subprocess.run([ldem, "info", case], capture_output=True, text=True)
        broken = [l for l in p.stdout.splitlines() if l.startswith("bars")]
        check("ldem info accepts the Réthoré case and the notch cuts bars",
              p.returncode == 0 and broken and "start broken" in broken[0] and not broken[0].split("(")[1].startswith("0 "),
              (p.returncode, p.stderr, broken))

        # 3. errors through the CLI
        src = os.path.join(ROOT, "validation", "measured", "rethore2018_pmma")
        fixed = '{ edge = "x_min", from = { value = 15, unit = "mm" }, to = { value = 55, unit = "mm" }, motion = "fixed" }'
        driven = ('{ edge = "x_max", from = { value = 15, unit = "mm" }, to = { value = 55, unit = "mm" }, motion = '
                  '"displaced", direction = [-1, 0] }')
        cases = [
            ("no contact zones", [(f"contact = [\n  {fixed},\n  {driven},\n]", "contact = []")], "loading.contact"),
            ("two displaced zones", [(fixed, fixed.replace('motion = "fixed"', 'motion = "displaced", direction = [1, 0]'))],
             "exactly one zone must be displaced"),
            ("a loaded zone", [(fixed, fixed.replace('motion = "fixed"', 'motion = "loaded", direction = [1, 0]'))],
             'motion = "loaded"'),
            ("an oblique driven direction", [("direction = [-1, 0]", "direction = [-1, 0.5]")], "along x or y"),
        ]
        for label, edits, needle in cases:
            d = os.path.join(tmp, "bad_" + label.replace(" ", "_"), "rethore2018_pmma")
            shutil.copytree(src, d)
            t = open(os.path.join(d, "experiment.toml")).read()
            for old, new in edits:
                assert old in t, old
                t = t.replace(old, new)
            open(os.path.join(d, "experiment.toml"), "w").write(t)
            p = subprocess.run([sys.executable, os.path.join(ROOT, "loop", "ldem_loop.py"), d, "--ldem", ldem,
                                "--out", os.path.join(tmp, "out"), "--resolution", "test"], capture_output=True, text=True)
            check(f"error: {label} -> exit 2 with '{needle}'", p.returncode == 2 and needle in p.stderr,
                  (p.returncode, p.stderr[-300:]))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("passed" if not failed else f"{failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
