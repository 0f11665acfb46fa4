"""Kind `nooru_mohamed`: the double-edge-notched plate under combined tension and shear (Nooru-Mohamed 1992), in
its proportional load path (a fixed ratio of the shear to the normal displacement); tensile load against the
normal displacement; crack paths."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import DatasetError, UnsupportedError
from ..kind import (CurveKind, SimCurve, boundaries, broken_bar_midpoints, quasi_static_section, read_reactions,
                    toml_float, toml_point, unconverged_steps, z_supports)

# Modules across the height: the 25 mm notches of the 200 mm plate are 2 modules deep at `test`.
DEN_MODULES = {"test": 16, "coarse": 32, "normal": 60}


@dataclass
class DenPlateGeometry:
    """The lattice of a double-edge-notched plate: origin at its lower-left corner, x across, y up; the notches cut
    along y = notch_y from both vertical edges."""
    spacing: float
    modules: tuple
    width: float               # as built (whole modules)
    height: float
    thickness: float           # of the real specimen: forces are scaled by thickness / Lc
    notch_depth: float         # as built: the last cut bars' node column, from each edge
    notch_y: float             # the cut line (Lc/4 above a node row)
    shear_ratio: float         # δ_s / δ_n of the upper frame
    gauge: tuple | None        # y of the node rows of the δ_n gauge, or None (the platens' displacement)
    notes: list = field(default_factory=list)

    @property
    def depth(self) -> float:
        return self.height

    @property
    def span(self) -> float:
        return self.height

    def describe(self) -> dict:
        return {"Lc": self.spacing, "modules": list(self.modules), "width_built": self.width,
                "notch_depth_built": self.notch_depth, "notch_y": self.notch_y, "shear_ratio": self.shear_ratio,
                "gauge_rows": list(self.gauge) if self.gauge else None, "force_scale": self.thickness / self.spacing,
                "notes": self.notes, "run_control": getattr(self, "run_control", None)}


class NooruMohamed(CurveKind):
    """A `width` × `height` plate of `thickness` with two edge notches `notch_depth` deep at mid-height on its
    vertical edges, held by two rigid L-shaped steel frames (Nooru-Mohamed 1992, PhD thesis TU Delft;
    Nooru-Mohamed, Schlangen & van Mier 1993, Adv. Cem. Based Mater. 1:22): the lower frame is glued to the bottom
    edge and bears on the right edge below the notch, the upper frame is glued to the top edge and bears on the
    left edge above the notch. The lower frame is fixed; the upper one moves by (δ_s, δ_n).

    - Load path: the quasi-static solver (docs/case_reference.md, [quasi_static]) scales ONE loading pattern by a
      load factor: it cannot hold a force while a displacement is ramped. Nooru-Mohamed's load path 4 (a shear
      force P_s of 5 or 10 kN applied first and held, then a tensile displacement; `shear_force`) is therefore
      refused at build time (exit 2). What is built is the proportional path (his load path 1): the upper frame
      moves with δ_s = `shear_ratio`·δ_n throughout (0: pure tension).
    - Plane model one module thick, forces scaled by thickness/Lc; Lc = height/n with n near
      DEN_MODULES[resolution], chosen so that the width and the notch depth fall on node columns.
    - Notches: zero-width `[[lattice.notch]]` cuts along y = notch_y (Lc/4 above the node row nearest mid-height)
      from half a module outside each vertical edge to Lc/8 short of the node column at `notch_depth`: the bars
      cross that line at multiples of Lc/4 (corner verticals, diagonals, centre verticals), so the cut ends between
      two crossings; the corner columns 0 … notch_depth − Lc from each edge (and the bars between them) are cut,
      the column at notch_depth is not. The notch width (`notch_width`, 5 mm in the test) is below a module at every resolution here and is
      not modelled (noted).
    - Frames: the top and bottom edges glued (both components held, z at three corner nodes); the side legs bear
      horizontally only (u_x held, u_y free): the left edge's nodes above the notch row (upper frame), the right
      edge's below it (lower frame). Control: the upper frame's δ_n (the top edge's u_y).
    - `displacement` = δ_n between the node rows at notch_y ± gauge_length/2 (mean of the two vertical edges'
      nodes) when `gauge_length` is given, else the platens' δ_n; `platen_displacement` / `stroke` = the platens'
      δ_n; `load` = P_n, the tensile force on the top edge (positive pulling).
    - Crack paths: midpoints of the bars broken at the end of the run (as `pmma_crack_path`), compared with a
      measured path from a notch tip (`notches` of the parsed specimen: the left notch first).
    - Ligament = width − 2·notch_depth.
    """
    kind = "nooru_mohamed"
    reads_paths = True
    x_quantities = frozenset({"displacement", "platen_displacement", "stroke", "crack_opening", "time"})
    y_quantities = frozenset({"load"})
    specimen_keys = frozenset({"width", "height", "thickness", "notch_depth", "notch_width", "shear_ratio",
                               "shear_force", "gauge_length"})
    abscissae = ("displacement", "platen_displacement", "stroke")
    control_quantity = "platen_displacement"

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py): the 200 × 200 × 50 mm
    # plate with 25 mm notches, pure tension plus a shear displacement of 0.5·δ_n (proportional path).
    example = {
        "specimen": ('width = 0.2\nheight = 0.2\nthickness = 0.05\nnotch_depth = 0.025\nnotch_width = 0.005\n'
                     'shear_ratio = 0.5'),
        "spec": {"width": 0.2, "height": 0.2, "thickness": 0.05, "notch_depth": 0.025, "notch_width": 0.005,
                 "shear_ratio": 0.5},
        "loading": 'control = "displacement"', "load": {},
        "x": ("platen_displacement", "mm", 1e3), "y": ("load", "kN", 1e-3), "final": 1e-4,
        "bad": ("notch_depth = 0.025", "notch_depth = 0.1", "specimens.block.notch_depth"),
        "unsupported_x": "time",
    }

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("width", "height", "thickness", "notch_depth"):
            s[k] = t.positive(raw, k, p)
        W, H, a = s["width"], s["height"], s["notch_depth"]
        if 2 * a >= W:
            raise t.error(f"{p}.notch_depth", f"= {a:g} m: the two notches ({2 * a:g} m together) cut through the "
                          f"width {W:g} m", value=a)
        w = t.positive(raw, "notch_width", p, required=False)
        if w is not None:
            if w >= H / 2:
                raise t.error(f"{p}.notch_width", f"= {w:g} m is not smaller than half the height {H / 2:g} m",
                              value=w)
            s["notch_width"] = w
        if "shear_ratio" in raw and "shear_force" in raw:
            raise t.error(f"{p}.shear_force", "and shear_ratio are two load paths (a held shear force, load path 4; "
                          "a proportional shear displacement, load path 1): give one", value=raw["shear_force"])
        if "shear_ratio" in raw:
            s["shear_ratio"] = t.quantity(raw["shear_ratio"], f"{p}.shear_ratio", "dimensionless")
        if "shear_force" in raw:
            s["shear_force"] = t.quantity(raw["shear_force"], f"{p}.shear_force", "force")
        g = t.positive(raw, "gauge_length", p, required=False)
        if g is not None:
            if g >= H:
                raise t.error(f"{p}.gauge_length", f"= {g:g} m is not smaller than the height {H:g} m", value=g)
            s["gauge_length"] = g
        y = H / 2
        s["notches"] = ({"from": (0.0, y), "to": (a, y)}, {"from": (W, y), "to": (W - a, y)})
        return s

    def check_path(self, rel, px, py, specimen, sname, row_lines):
        W, H = specimen["width"], specimen["height"]
        tol = 1e-6 * max(W, H)
        bad = np.where((px < -tol) | (px > W + tol) | (py < -tol) | (py > H + tol))[0]
        if bad.size:
            i = bad[0]
            raise DatasetError(rel, "column x", f"point ({px[i]:g}, {py[i]:g}) m lies outside the {W:g} × {H:g} m "
                               f"plate of specimen {sname} (origin at its lower-left corner)", value=(px[i], py[i]),
                               line=row_lines[i])

    def control_per_abscissa(self, x_quantity, g):
        # the gauge spans part of the height: elastic, it takes about its share gauge/H of the platens' δ_n (2.06
        # times less on the example with a 75 mm gauge, H/gauge = 2.67); once the crack opens inside it, nearly
        # all of it. H/gauge covers the record.
        if x_quantity == "displacement" and g.gauge:
            return g.height / (g.gauge[1] - g.gauge[0])
        return 1.0

    def ligament(self, g):
        return g.width - 2 * g.notch_depth

    def characteristic_size(self, g):
        return g.width - 2 * g.notch_depth

    def geometry(self, spec, loading, resolution):
        if "shear_force" in spec:
            raise UnsupportedError(
                f"nooru_mohamed: shear_force = {spec['shear_force']:g} N (a shear force held while the normal "
                "displacement is ramped, Nooru-Mohamed's load path 4) cannot be simulated: ldem's quasi-static "
                "solver scales one loading pattern by a single load factor (docs/case_reference.md, [quasi_static]); "
                "give shear_ratio (the proportional path) instead")
        W, H, T, a = spec["width"], spec["height"], spec["thickness"], spec["notch_depth"]
        target = DEN_MODULES[resolution]
        best = None
        for n in range(max(8, int(0.75 * target)), int(1.3 * target) + 1):
            lc = H / n
            miss = abs(W / lc - round(W / lc)) + abs(a / lc - round(a / lc))
            key = (round(miss, 6), abs(n - target))
            if best is None or key < best[0]:
                best = (key, n)
        n = best[1]
        lc = H / n
        nx = int(round(W / lc))
        ka = int(round(a / lc))
        notes = []
        if abs(nx * lc - W) > 1e-9 * W:
            notes.append(f"width built {nx * lc:.6g} m instead of {W:.6g} m (whole modules)")
        if ka < 1 or 2 * ka >= nx:
            raise UnsupportedError(f"nooru_mohamed: notch_depth = {a:g} m is {a / lc:.2f} modules (Lc = {lc:.4g} m) "
                                   "at this resolution: no notch, or no ligament, on the node columns")
        if abs(ka * lc - a) > 1e-9 * W:
            notes.append(f"notch depth built {ka * lc:.6g} m instead of {a:.6g} m (node columns)")
        if ka < 2:
            notes.append(f"notch depth {ka * lc:.4g} m spans fewer than 2 modules")
        if "notch_width" in spec and spec["notch_width"] < lc:
            notes.append(f"notch width {spec['notch_width']:.4g} m below a module ({lc:.4g} m): a zero-width cut")
        j = int(round(H / 2 / lc - 0.25))
        if not 1 <= j <= n - 2:
            raise UnsupportedError("nooru_mohamed: the plate is too few modules high for a notch row")
        gauge = None
        if "gauge_length" in spec:
            lo, hi = int(round((H / 2 - spec["gauge_length"] / 2) / lc)), int(round((H / 2 + spec["gauge_length"] / 2) / lc))
            lo, hi = max(0, min(lo, j)), min(n, max(hi, j + 1))
            gauge = (lo * lc, hi * lc)
            if abs((hi - lo) * lc - spec["gauge_length"]) > 1e-9 * H:
                notes.append(f"gauge length built {(hi - lo) * lc:.6g} m instead of {spec['gauge_length']:.6g} m "
                             "(node rows)")
        return DenPlateGeometry(lc, (nx, n, 1), nx * lc, H, T, ka * lc, (j + 0.25) * lc, spec.get("shear_ratio", 0.0),
                                gauge, notes)

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps, W, H = g.spacing, 1e-3 * g.spacing, g.width, g.height
        yn = g.notch_y
        box = lambda x0, y0, x1, y1: (f"{{ min = {toml_point([x0 - eps, y0 - eps, -eps])}, "
                                      f"max = {toml_point([x1 + eps, y1 + eps, lc + eps])} }}")
        tip = g.notch_depth - 0.125 * lc
        above, below = yn + 0.75 * lc, yn - 0.25 * lc          # the node rows either side of the cut
        out = [f'[case]\nname = "{name}"\ndescription = "Nooru-Mohamed double-edge-notched plate, proportional '
               'tension-shear path, built by loop/ldemloop/kinds/nooru_mohamed.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", "",
               "[[lattice.notch]]", f"from = {toml_point([-0.5 * lc, yn])}", f"to = {toml_point([tip, yn])}", "",
               "[[lattice.notch]]", f"from = {toml_point([W + 0.5 * lc, yn])}", f"to = {toml_point([W - tip, yn])}",
               "", material_toml, "",
               "[node_sets.platen_top]", f"box = {box(0.0, H, W, H)}", "",
               "[node_sets.platen_bottom]", f"box = {box(0.0, 0.0, W, 0.0)}", "",
               "[node_sets.frame_upper_side]", f"box = {box(0.0, above, 0.0, H - lc)}", "",
               "[node_sets.frame_lower_side]", f"box = {box(W, lc, W, below)}", ""]
        probes = ["platen_top"]
        if g.gauge:
            for side, x in (("left", 0.0), ("right", W)):
                for tag, y in (("top", g.gauge[1]), ("bottom", g.gauge[0])):
                    out += [f"[node_sets.gauge_{side}_{tag}]", f"box = {box(x, y, x, y)}", ""]
                    probes.append(f"gauge_{side}_{tag}")
        zs, zb = z_supports([(0.0, 0.0), (W, 0.0), (0.0, H)], lc)
        out += zs + quasi_static_section(steps, "platen_top", None, "y", final_control)
        u = 1e-4
        out += boundaries([("platen_bottom", "x", 0.0), ("platen_bottom", "y", 0.0), ("frame_lower_side", "x", 0.0),
                           ("platen_top", "x", g.shear_ratio * u), ("platen_top", "y", u),
                           ("frame_upper_side", "x", g.shear_ratio * u)] + zb)
        out += ["[output]", "plots = false", "probes = [" + ", ".join(f'"{p}"' for p in probes) + "]", ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = r["platen_top_y_force"] * g.thickness / g.spacing
        platen = r["platen_top_uy"]                # the lower frame does not move
        if g.gauge:
            gauge = 0.5 * (r["gauge_left_top_uy"] - r["gauge_left_bottom_uy"]
                           + r["gauge_right_top_uy"] - r["gauge_right_bottom_uy"])
        else:
            gauge = platen
        h5 = os.path.join(run_dir, "results.h5")
        path = broken_bar_midpoints(h5) if os.path.exists(h5) else None
        return SimCurve(load, {"displacement": gauge, "platen_displacement": platen, "stroke": platen},
                        r.get("iterations", np.zeros_like(load)), unconverged_steps(run_dir), path=path)


KIND = NooruMohamed()
