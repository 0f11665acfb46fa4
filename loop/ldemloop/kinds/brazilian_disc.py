"""Kind `brazilian_disc`: discs split between two bearing strips (load or splitting stress against platen
displacement)."""

from __future__ import annotations

import math
import os

import numpy as np

from ..kind import (CurveKind, SectionGeometry, SimCurve, boundaries, quasi_static_section, read_reactions,
                    toml_float, toml_point, unconverged_steps, z_supports)

# Modules across a disc's diameter: the circle's outline and the splitting crack need more than a beam's depth.
DISC_MODULES = {"test": 12, "coarse": 24, "normal": 40}


class BrazilianDisc(CurveKind):
    """A disc compressed across a diameter between two flat bearing strips (splitting tension test).

    - The disc: a D × D box of modules with the four corners outside the circle removed (`[[lattice.cutout]]`
      polygons between each corner and the arc); one module thick, forces scaled by thickness/Lc.
    - Bearing strips: `loading.bearing_width` (default 2·Lc: a line load on the lattice), the top and bottom
      nodes within half of it from the vertical diameter. The bottom strip fixes y (and x at its middle
      node), the top strip is displaced in −y (frictionless platens). Control and `platen_displacement` /
      `displacement` / `stroke`: the top strip's mean −u_y relative to the bottom's.
    - `stress` = 2P/(πDt), the splitting tensile stress of the elastic solution (Hondros; ASTM C496).
    - A seed flaw: the two bars crossing the vertical diameter (x = D/2 + Lc/4) at mid-height start broken, so
      the splitting crack forms in that plane and not in its mirror image.
    """
    kind = "brazilian_disc"
    x_quantities = frozenset({"platen_displacement", "displacement", "stroke", "time"})
    y_quantities = frozenset({"load", "stress"})
    specimen_keys = frozenset({"diameter", "thickness"})
    abscissae = ("platen_displacement", "displacement", "stroke")
    control_quantity = "platen_displacement"
    PHYSICAL_UP_TO_FIRST_DROP = True     # (kind.CurveKind; observe.up_to_first_drop)
    ARC_POINTS = 16

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py): specimen keys (SI),
    # loading keys, the measured curve (x, y quantity, file units), the final control of the synthetic run
    # (normalised: reference material, simulate.E_REF / EPS_REF), and a malformed variant (text replacement in
    # experiment.toml) with the key its error must name
    example = {
        "specimen": 'diameter = 0.1\nthickness = 0.05', "spec": {"diameter": 0.1, "thickness": 0.05},
        "loading": 'control = "displacement"\nbearing_width = 0.02', "load": {"bearing_width": 0.02},
        "x": ("platen_displacement", "mm", 1e3), "y": ("stress", "MPa", 1e-6), "final": 1.5e-4,
        "bad": ("bearing_width = 0.02", "bearing_width = 0.2", "loading.bearing_width"),
        # the lattice disc has no peak: after the splitting drop the two halves, pressed by the strips,
        # carry a rising load (no compressive failure of bars): the record stops at the first drop, all of
        # it calibrates
        "record": "first_drop",
        "split": 'calibration = [{ data = "curve" }]\nheld_out = []',
        # an abscissa the builder cannot simulate (the self-test expects exit 2 naming it)
        "unsupported_x": "time",
    }

    def parse_specimen(self, t, raw, p):
        return {k: t.positive(raw, k, p) for k in ("diameter", "thickness")}

    def check_loading(self, t, loading, specimen, p, sname):
        if "bearing_width" in loading and loading["bearing_width"] >= specimen["diameter"]:
            raise t.error(f"{p}.bearing_width", f"= {loading['bearing_width']:g} m is not smaller than the "
                          f"diameter {specimen['diameter']:g} m of specimen {sname}", value=loading["bearing_width"])

    def control_per_abscissa(self, x_quantity, g):
        return 1.0

    def ordinate_factor(self, y_quantity, g):
        return 2.0 / (math.pi * g.area) if y_quantity == "stress" else 1.0    # area = D·t

    def geometry(self, spec, loading, resolution):
        D, T = spec["diameter"], spec["thickness"]
        n = 2 * int(round(DISC_MODULES[resolution] / 2))   # even: the centre on a node
        lc = D / n
        bw = loading.get("bearing_width")
        notes = []
        if bw is None:
            notes.append("no bearing_width: a strip of 2 Lc")
            bw = 2 * lc
        elif bw < 2 * lc:
            notes.append(f"bearing_width {bw:.4g} m below 2 Lc: widened to 2 Lc")
            bw = 2 * lc
        g = SectionGeometry(lc, (n, n, 1), D, D, D * T, T / lc, D, 0.0, notes)
        g.bearing_width = bw
        return g

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps, D = g.spacing, 1e-3 * g.spacing, g.width
        R, c = D / 2, D / 2
        out = [f'[case]\nname = "{name}"\ndescription = "Brazilian disc, built by loop/ldemloop/kinds/brazilian_disc.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", ""]
        for cx, cy in ((0, 0), (D, 0), (D, D), (0, D)):
            a0 = math.atan2(cy - c, cx - c)
            # the arc between the two axis directions either side of the corner, outside point included
            th = np.linspace(a0 - math.pi / 4, a0 + math.pi / 4, self.ARC_POINTS)
            arc = [[c + R * math.cos(t), c + R * math.sin(t)] for t in th]
            verts = arc + [[cx, cy]]
            out += ["[[lattice.cutout]]", 'shape = "polygon"',
                    "vertices = [" + ", ".join(toml_point(v) for v in verts) + "]", ""]
        xs = c + 0.25 * lc
        out += ["[[lattice.notch]]", f"from = {toml_point([xs, c - 0.1 * lc])}", f"to = {toml_point([xs, c + 0.1 * lc])}", ""]
        out += [material_toml, ""]
        h = 0.5 * g.bearing_width
        strip = lambda y: f"{{ min = {toml_point([c - h - eps, y - eps, -eps])}, max = {toml_point([c + h + eps, y + eps, lc + eps])} }}"
        out += ["[node_sets.bottom]", f"box = {strip(0.0)}", "", "[node_sets.top]", f"box = {strip(D)}", "",
                "[node_sets.bottom_mid]", f"point = {toml_point([c, 0.0, 0.0])}", ""]
        zs, zb = z_supports([(c, 0.0), (c, D), (0.0, c)], lc)
        out += zs + quasi_static_section(steps, "top", "bottom", "y", -final_control)
        out += boundaries([("bottom", "y", 0.0), ("bottom_mid", "x", 0.0), ("top", "y", -1e-4)] + zb)
        out += ["[output]", "plots = false", 'probes = ["top", "bottom"]', ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = -r["top_y_force"] * g.force_scale
        d = -(r["top_uy"] - r["bottom_uy"])
        return SimCurve(load, {"platen_displacement": d, "displacement": d, "stroke": d},
                        r.get("iterations", np.zeros_like(load)), unconverged_steps(run_dir))

    def characteristic_size(self, g):
        return g.width


KIND = BrazilianDisc()
