"""Kind `wedge_splitting`: the wedge-splitting test (splitting force against CMOD or load-line opening)."""

from __future__ import annotations

import math
import os

import numpy as np

from ..errors import UnsupportedError
from ..kind import (RESOLUTION_MODULES, CurveKind, SectionGeometry, SimCurve, boundaries, quasi_static_section,
                    read_reactions, toml_float, toml_point, unconverged_steps, z_supports)


class WedgeSplitting(CurveKind):
    """The wedge-splitting test (Linsbauer & Tschegg; Brühwiler & Wittmann 1990): a block with a starter notch
    from the top, split by a wedge that pushes two loading devices apart on the notch faces at the load line.

    - Plane model one module thick, forces scaled by thickness/Lc; Lc = height/n with n near the target so
      that the notch tip and the load line fall near node rows. The notch is the segment x = W/2 + Lc/4 from
      the top down to notch_depth (zero width; the groove is not modelled: the load acts on the notch faces).
    - Load: the lip nodes at the load line (the node row nearest load_line_depth below the top, default the
      top) on either side of the notch (x = W/2 and W/2 + Lc) are displaced apart in x. The splitting force
      is the reaction of the right lip in x. Support: the bottom nodes under the notch column x = W/2 fix y
      (the line support of the test) and x (ldem counts only zero displacements as supports; the x reaction
      is zero but for the notch's Lc/4 offset from the centre); the vertical wedge force is not applied (it adds a small bending
      moment: Brühwiler & Wittmann state the splitting force is what the test measures).
    - CMOD: Δu_x of the top lip nodes (gauge Lc); load-line displacement: Δu_x of the load-line lip nodes;
      the control is the CMOD (stable through the softening). `vertical_force` = 2·tan(α)·F_sp (a frictionless
      wedge of half-angle α = wedge_angle): needs `wedge_angle`.
    """
    kind = "wedge_splitting"
    x_quantities = frozenset({"cmod", "load_line_displacement", "crack_opening", "ctod", "stroke", "time"})
    y_quantities = frozenset({"splitting_force", "vertical_force", "load"})
    specimen_keys = frozenset({"width", "height", "thickness", "notch_depth", "load_line_depth", "groove_depth",
                               "wedge_angle"})
    abscissae = ("cmod", "load_line_displacement")
    control_quantity = "cmod"

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py): specimen keys (SI),
    # loading keys, the measured curve (x, y quantity, file units), the final control of the synthetic run
    # (normalised: reference material, simulate.E_REF / EPS_REF), and a malformed variant (text replacement in
    # experiment.toml) with the key its error must name
    example = {
        "specimen": 'width = 0.1\nheight = 0.1\nthickness = 0.1\nnotch_depth = 0.05\nload_line_depth = 0.0125',
        "spec": {"width": 0.1, "height": 0.1, "thickness": 0.1, "notch_depth": 0.05, "load_line_depth": 0.0125},
        "loading": 'control = "cmod"', "load": {},
        "x": ("cmod", "mm", 1e3), "y": ("splitting_force", "kN", 1e-3), "final": 1.5e-4,
        "bad": ("notch_depth = 0.05", "notch_depth = 0.12", "specimens.block.notch_depth"),
        # an abscissa the builder cannot simulate (the self-test expects exit 2 naming it)
        "unsupported_x": "ctod",
    }

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("width", "height", "thickness", "notch_depth"):
            s[k] = t.positive(raw, k, p)
        if s["notch_depth"] >= s["height"]:
            raise t.error(f"{p}.notch_depth", f"= {s['notch_depth']:g} m is not smaller than the height "
                          f"{s['height']:g} m", value=s["notch_depth"])
        for k in ("load_line_depth", "groove_depth"):
            v = t.positive(raw, k, p, required=False, allow_zero=True)
            if v is not None:
                if v >= s["notch_depth"]:
                    raise t.error(f"{p}.{k}", f"= {v:g} m must be smaller than notch_depth "
                                  f"{s['notch_depth']:g} m", value=v)
                s[k] = v
        a = t.positive(raw, "wedge_angle", p, dimension="angle", required=False)
        if a is not None:
            if a >= math.pi / 2:
                raise t.error(f"{p}.wedge_angle", f"= {a:g} rad must be below 90°", value=a)
            s["wedge_angle"] = a
        return s

    def ligament(self, g):
        return g.height - g.notches

    def control_per_abscissa(self, x_quantity, g):
        return 1.0      # the CMOD and the load-line opening are of the same size (load line near the top)

    def ordinate_factor(self, y_quantity, g):
        if y_quantity == "vertical_force":
            if g.wedge_angle is None:
                raise UnsupportedError("vertical_force = 2·tan(wedge_angle)·splitting force: the specimen needs "
                                       "wedge_angle")
            return 2.0 * math.tan(g.wedge_angle)
        return 1.0

    def geometry(self, spec, loading, resolution):
        W, H, T, a = spec["width"], spec["height"], spec["thickness"], spec["notch_depth"]
        ll = spec.get("load_line_depth") or 0.0
        target = 2 * RESOLUTION_MODULES[resolution]    # a block, not a slender beam: twice a beam's depth count
        best = None
        for ny in range(max(4, int(0.75 * target)), int(1.3 * target) + 1):
            lc = H / ny
            miss = abs(a / lc - round(a / lc)) + abs(ll / lc - round(ll / lc)) + abs(W / 2 / lc - round(W / 2 / lc))
            key = (round(miss, 6), abs(ny - target))
            if best is None or key < best[0]:
                best = (key, ny)
        ny = best[1]
        lc = H / ny
        half = max(2, int(round(W / 2 / lc)))
        notes = []
        if abs(2 * half * lc - W) > 1e-9 * W:
            notes.append(f"width built {2 * half * lc:.6g} m instead of {W:.6g} m")
        if spec.get("groove_depth"):
            notes.append("groove not modelled (the load acts on the notch faces)")
        g = SectionGeometry(lc, (2 * half, ny, 1), 2 * half * lc, H, T * H, T / lc, lc, a, notes)
        g.load_row = H - lc * round(ll / lc)
        g.wedge_angle = spec.get("wedge_angle")
        return g

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps, W, H = g.spacing, 1e-3 * g.spacing, g.width, g.height
        xl, xr, xn = W / 2, W / 2 + lc, W / 2 + 0.25 * lc
        col = lambda x, y: f"{{ min = {toml_point([x - eps, y - eps, -eps])}, max = {toml_point([x + eps, y + eps, lc + eps])} }}"
        out = [f'[case]\nname = "{name}"\ndescription = "wedge splitting, built by loop/ldemloop/kinds/wedge_splitting.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", "",
               "[[lattice.notch]]", f"from = {toml_point([xn, H - g.notches])}", f"to = {toml_point([xn, H + 0.5 * lc])}", "",
               material_toml, "",
               "[node_sets.lip_left]", f"box = {col(xl, g.load_row)}", "",
               "[node_sets.lip_right]", f"box = {col(xr, g.load_row)}", "",
               "[node_sets.mouth_left]", f"box = {col(xl, H)}", "",
               "[node_sets.mouth_right]", f"box = {col(xr, H)}", "",
               "[node_sets.support]", f"box = {col(xl, 0.0)}", ""]
        zs, zb = z_supports([(xl, 0.0), (0.0, H), (W, H)], lc)
        out += zs + quasi_static_section(steps, "mouth_right", "mouth_left", "x", final_control)
        # the support pins x too: ldem's check of rigid modes counts only zero displacements as supports
        out += boundaries([("support", "y", 0.0), ("support", "x", 0.0), ("lip_left", "x", -0.5e-4),
                            ("lip_right", "x", 0.5e-4)] + zb)
        out += ["[output]", "plots = false", 'probes = ["mouth_left", "mouth_right", "lip_left", "lip_right"]', ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = r["lip_right_x_force"] * g.force_scale
        cmod = r["mouth_right_ux"] - r["mouth_left_ux"]
        lld = r["lip_right_ux"] - r["lip_left_ux"]
        return SimCurve(load, {"cmod": cmod, "load_line_displacement": lld},
                        r.get("iterations", np.zeros_like(load)), unconverged_steps(run_dir))

    def characteristic_size(self, g):
        return g.height


KIND = WedgeSplitting()
