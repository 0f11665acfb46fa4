"""Kind `splitting_cube`: cubes (or prisms) split between two bearing strips across the middle of two opposite faces
(load or splitting stress against platen displacement)."""

from __future__ import annotations

import math
import os

import numpy as np

from ..kind import (CurveKind, SectionGeometry, SimCurve, boundaries, quasi_static_section, read_reactions,
                    toml_float, toml_point, unconverged_steps, z_supports)

# Modules across the side: as the Brazilian disc's diameter (kinds/brazilian_disc.py).
CUBE_MODULES = {"test": 12, "coarse": 24, "normal": 40}


class SplittingCube(CurveKind):
    """A cube of `side` a (or a prism of that square section and `thickness` t along the strips) compressed
    between two flat bearing strips along the middle of two opposite faces: the splitting tensile test on cubes
    (EN 12390-6 Annex A; Nilsson 1961; Bažant et al. 1991, ACI Mater. J. 88:325).

    - The section a × a, one module thick, forces scaled by thickness/Lc (thickness default: the side).
    - Bearing strips: `loading.bearing_width` (default 2·Lc: a line load), the top and bottom nodes within half
      of it from the vertical middle line. The bottom strip fixes y (and x at its middle node), the top strip is
      displaced in −y (frictionless platens). Control and `platen_displacement` / `displacement` / `stroke`: the
      top strip's mean −u_y relative to the bottom's.
    - `stress` = 2P/(π·a·t), the splitting tensile stress of EN 12390-6 (the disc's formula with the side for
      the diameter: the elastic horizontal stress on the loaded plane of a square under line loads is within a
      few per cent of it).
    - A seed flaw: the two bars crossing the vertical middle line (x = a/2 + Lc/4) at mid-height start broken, so
      the splitting crack forms in that plane and not in its mirror image.
    """
    kind = "splitting_cube"
    x_quantities = frozenset({"platen_displacement", "displacement", "stroke", "time"})
    y_quantities = frozenset({"load", "stress"})
    specimen_keys = frozenset({"side", "thickness"})
    abscissae = ("platen_displacement", "displacement", "stroke")
    control_quantity = "platen_displacement"
    PHYSICAL_UP_TO_FIRST_DROP = True     # (kind.CurveKind; observe.up_to_first_drop)

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py); keys as in
    # kinds/brazilian_disc.py, whose record it shares: up to the first drop (after the splitting drop the two
    # halves, pressed by the strips, carry a rising load: no compressive failure of bars).
    example = {
        "specimen": 'side = 0.1', "spec": {"side": 0.1},
        "loading": 'control = "displacement"\nbearing_width = 0.02', "load": {"bearing_width": 0.02},
        "x": ("platen_displacement", "mm", 1e3), "y": ("stress", "MPa", 1e-6), "final": 1.5e-4,
        "bad": ("bearing_width = 0.02", "bearing_width = 0.2", "loading.bearing_width"),
        "record": "first_drop",
        "split": 'calibration = [{ data = "curve" }]\nheld_out = []',
        "unsupported_x": "time",
    }

    def parse_specimen(self, t, raw, p):
        s = {"side": t.positive(raw, "side", p)}
        th = t.positive(raw, "thickness", p, required=False)
        s["thickness"] = s["side"] if th is None else th
        return s

    def check_loading(self, t, loading, specimen, p, sname):
        if "bearing_width" in loading and loading["bearing_width"] >= specimen["side"]:
            raise t.error(f"{p}.bearing_width", f"= {loading['bearing_width']:g} m is not smaller than the "
                          f"side {specimen['side']:g} m of specimen {sname}", value=loading["bearing_width"])

    def control_per_abscissa(self, x_quantity, g):
        return 1.0

    def ordinate_factor(self, y_quantity, g):
        return 2.0 / (math.pi * g.area) if y_quantity == "stress" else 1.0    # area = a·t

    def geometry(self, spec, loading, resolution):
        a, T = spec["side"], spec.get("thickness") or spec["side"]
        n = 2 * int(round(CUBE_MODULES[resolution] / 2))   # even: the middle line on a node column
        lc = a / n
        bw = loading.get("bearing_width")
        notes = []
        if bw is None:
            notes.append("no bearing_width: a strip of 2 Lc")
            bw = 2 * lc
        elif bw < 2 * lc:
            notes.append(f"bearing_width {bw:.4g} m below 2 Lc: widened to 2 Lc")
            bw = 2 * lc
        g = SectionGeometry(lc, (n, n, 1), a, a, a * T, T / lc, a, 0.0, notes)
        g.bearing_width = bw
        return g

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps, a = g.spacing, 1e-3 * g.spacing, g.width
        c = a / 2
        xs = c + 0.25 * lc
        out = [f'[case]\nname = "{name}"\ndescription = "splitting cube, built by loop/ldemloop/kinds/splitting_cube.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", "",
               "[[lattice.notch]]", f"from = {toml_point([xs, c - 0.1 * lc])}", f"to = {toml_point([xs, c + 0.1 * lc])}", "",
               material_toml, ""]
        h = 0.5 * g.bearing_width
        strip = lambda y: f"{{ min = {toml_point([c - h - eps, y - eps, -eps])}, max = {toml_point([c + h + eps, y + eps, lc + eps])} }}"
        out += ["[node_sets.bottom]", f"box = {strip(0.0)}", "", "[node_sets.top]", f"box = {strip(a)}", "",
                "[node_sets.bottom_mid]", f"point = {toml_point([c, 0.0, 0.0])}", ""]
        zs, zb = z_supports([(c, 0.0), (c, a), (0.0, c)], lc)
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


KIND = SplittingCube()
