"""Kind `double_cantilever_beam`: the double cantilever beam DCB (load against the opening at the load line or at
the cracked end)."""

from __future__ import annotations

import os

import numpy as np

from ..kind import (RESOLUTION_MODULES, CurveKind, SectionGeometry, SimCurve, boundaries, quasi_static_section,
                    read_reactions, toml_float, toml_point, unconverged_steps, z_supports)


class DoubleCantileverBeam(CurveKind):
    """A beam of `length` and `height` (both arms together) with a starter crack along its mid-plane from the
    cracked end to `crack_length` beyond the load line; the two arms are pulled apart at the load line, at
    `load_offset` from the cracked end (default 0: at the end; e.g. the end blocks or hinges of ASTM D5528).

    - Plane model one module thick, forces scaled by thickness/Lc; Lc = height/n with n near twice a beam's
      count through the depth (RESOLUTION_MODULES; n even), the length in whole modules. The crack plane is
      y = Lc·(n/2) + Lc/4 (no node row on it: the arms are n/2 + 1/4 and n/2 − 1/4 modules high); the starter
      crack is the segment of that plane from the end face to the tip (zero width).
    - Load: the node columns of the top and bottom faces on the load line. The bottom one fixes x and y, the top
      one is displaced in +y; the bottom node column of the far end fixes y. These supports are statically
      determinate (the three rigid modes), and the two load points lying on one vertical line, the far support
      carries no load (moment equilibrium about the bottom load point), as in the free test.
    - Load = the top load point's reaction in y. `load_line_displacement` = Δu_y of the two load points, the
      control (the crack grows stably under opening control: at fixed opening the energy release rate falls as
      the crack grows); `cmod` = Δu_y of the end-face nodes either side of the crack (gauge Lc).
    - Ligament = the uncracked length ahead of the tip (`ligament`).
    """
    kind = "double_cantilever_beam"
    x_quantities = frozenset({"load_line_displacement", "cmod", "crack_opening", "displacement", "stroke", "time"})
    y_quantities = frozenset({"load"})
    specimen_keys = frozenset({"length", "height", "thickness", "crack_length", "load_offset"})
    abscissae = ("load_line_displacement", "cmod", "displacement", "stroke")
    control_quantity = "load_line_displacement"

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py); keys as in
    # kinds/wedge_splitting.py. L = 300 mm, 2h = 60 mm, B = 30 mm, a0 = 100 mm, loaded at the end.
    example = {
        "specimen": 'length = 0.3\nheight = 0.06\nthickness = 0.03\ncrack_length = 0.1',
        "spec": {"length": 0.3, "height": 0.06, "thickness": 0.03, "crack_length": 0.1},
        "loading": 'control = "displacement"', "load": {},
        "x": ("load_line_displacement", "mm", 1e3), "y": ("load", "kN", 1e-3), "final": 6e-4,
        "bad": ("crack_length = 0.1", "crack_length = 0.35", "specimens.block.crack_length"),
        "unsupported_x": "crack_opening",
    }

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("length", "height", "thickness", "crack_length"):
            s[k] = t.positive(raw, k, p)
        off = t.positive(raw, "load_offset", p, required=False, allow_zero=True)
        if off is not None:
            s["load_offset"] = off
        if s["height"] >= s["length"]:
            raise t.error(f"{p}.height", f"= {s['height']:g} m is not smaller than the length {s['length']:g} m: "
                          "not a beam", value=s["height"])
        if (off or 0.0) + s["crack_length"] >= s["length"]:
            raise t.error(f"{p}.crack_length", f"= {s['crack_length']:g} m: the crack tip (load_offset + "
                          f"crack_length = {(off or 0.0) + s['crack_length']:g} m from the cracked end) lies "
                          f"beyond the length {s['length']:g} m", value=s["crack_length"])
        return s

    def control_per_abscissa(self, x_quantity, g):
        # the arms rotating about the crack tip: opening at the load line / at the end = a / (offset + a)
        if x_quantity == "cmod":
            return g.notches / (g.load_x + g.notches)
        return 1.0

    def ligament(self, g):
        return g.width - g.load_x - g.notches

    def geometry(self, spec, loading, resolution):
        L, H, T = spec["length"], spec["height"], spec["thickness"]
        a, off = spec["crack_length"], spec.get("load_offset") or 0.0
        target = 2 * RESOLUTION_MODULES[resolution]
        best = None
        for n in range(max(4, int(0.75 * target)) // 2 * 2, int(1.3 * target) + 1, 2):   # even
            lc = H / n
            miss = (abs(L / lc - round(L / lc)) + abs((off + a) / lc - round((off + a) / lc))
                    + abs(off / lc - round(off / lc)))
            key = (round(miss, 6), abs(n - target))
            if best is None or key < best[0]:
                best = (key, n)
        ny = best[1]
        lc = H / ny
        nx = int(round(L / lc))
        notes = []
        if abs(nx * lc - L) > 1e-9 * L:
            notes.append(f"length built {nx * lc:.6g} m instead of {L:.6g} m (whole modules)")
        x_load = lc * round(off / lc)
        if abs(x_load - off) > 1e-9 * L:
            notes.append(f"load line built at {x_load:.6g} m from the end instead of {off:.6g} m (a node column)")
        g = SectionGeometry(lc, (nx, ny, 1), nx * lc, H, T * H, T / lc, lc, a, notes)
        g.load_x = x_load
        g.crack_row = ny // 2
        return g

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps, H = g.spacing, 1e-3 * g.spacing, g.height
        yc = g.crack_row * lc + 0.25 * lc                          # the crack plane (no node row on it)
        col = lambda x, y: f"{{ min = {toml_point([x - eps, y - eps, -eps])}, max = {toml_point([x + eps, y + eps, lc + eps])} }}"
        out = [f'[case]\nname = "{name}"\ndescription = "double cantilever beam, built by loop/ldemloop/kinds/double_cantilever_beam.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", "",
               "[[lattice.notch]]", f"from = {toml_point([-0.5 * lc, yc])}", f"to = {toml_point([g.load_x + g.notches, yc])}", "",
               material_toml, "",
               "[node_sets.load_bottom]", f"box = {col(g.load_x, 0.0)}", "",
               "[node_sets.load_top]", f"box = {col(g.load_x, H)}", "",
               "[node_sets.mouth_lower]", f"box = {col(0.0, g.crack_row * lc)}", "",
               "[node_sets.mouth_upper]", f"box = {col(0.0, (g.crack_row + 1) * lc)}", "",
               "[node_sets.far_end]", f"box = {col(g.width, 0.0)}", ""]
        zs, zb = z_supports([(g.load_x, 0.0), (g.width, 0.0), (g.width, H)], lc)
        out += zs + quasi_static_section(steps, "load_top", "load_bottom", "y", final_control)
        out += boundaries([("load_bottom", "x", 0.0), ("load_bottom", "y", 0.0), ("far_end", "y", 0.0),
                           ("load_top", "y", 1e-4)] + zb)
        out += ["[output]", "plots = false", 'probes = ["load_bottom", "load_top", "mouth_lower", "mouth_upper"]', ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = r["load_top_y_force"] * g.force_scale
        lld = r["load_top_uy"] - r["load_bottom_uy"]
        cmod = r["mouth_upper_uy"] - r["mouth_lower_uy"]
        return SimCurve(load, {"load_line_displacement": lld, "cmod": cmod, "displacement": lld, "stroke": lld},
                        r.get("iterations", np.zeros_like(load)), unconverged_steps(run_dir))

    def characteristic_size(self, g):
        return g.height


KIND = DoubleCantileverBeam()
