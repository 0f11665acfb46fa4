"""Kind `compact_tension`: the compact tension specimen C(T) of ASTM E399 / E1820 (load against CMOD or
load-line displacement)."""

from __future__ import annotations

import os

import numpy as np

from ..kind import (RESOLUTION_MODULES, CurveKind, SectionGeometry, SimCurve, boundaries, quasi_static_section,
                    read_reactions, toml_float, toml_point, unconverged_steps, z_supports)

# ASTM E399 proportions, in units of the width W (load line to back face): the front face 0.25 W ahead of the
# load line, the height 1.2 W, the pin-hole centres 0.275 W either side of the crack plane.
FRONT = 0.25
HEIGHT = 1.2
PIN_OFFSET = 0.275


class CompactTension(CurveKind):
    """A compact tension specimen: a plate of width W (from the load line to the back face) with a front of
    0.25·W ahead of the load line, height 1.2·W (or `height`), a starter notch from the front face to the crack
    length a = `notch_depth` measured from the load line (ASTM E399: a/W ≈ 0.45–0.55), pulled apart by two pins
    on the load line at ±`pin_offset` (default 0.275·W) from the crack plane.

    - Plane model one module thick, forces scaled by thickness/Lc; Lc = W/n with n near twice a beam's count
      (RESOLUTION_MODULES), chosen so that the front, the crack tip and the pins fall near node columns/rows.
      The crack plane is y = Lc·(ny//2) + Lc/4 (no node row on it); the notch is the segment of that plane from
      the front face to the tip (zero width; the chevron or the fatigue precrack is not modelled).
    - Pins: the holes are not cut; each pin is the node column on the load line in the node row nearest
      ±pin_offset from the crack plane, the two rows symmetric about it (a rigid pin of zero diameter). The lower pin fixes x and y, the upper one is displaced in +y; a node column on the back
      face in the row below the crack plane fixes y. These supports are statically determinate (the three rigid
      modes) and, the two pins lying on one vertical line, the back support carries no load (moment equilibrium
      about the lower pin), so the specimen is loaded by the pin force pair alone, as in the test.
    - Load = the upper pin's reaction in y. CMOD = Δu_y of the front-face nodes either side of the notch (gauge
      Lc), the control (stable through the softening); load-line displacement = Δu_y of the two pins.
    - Ligament = W − a (`ligament`, selection.resolution_flags).
    """
    kind = "compact_tension"
    x_quantities = frozenset({"cmod", "load_line_displacement", "crack_opening", "ctod", "stroke", "time"})
    y_quantities = frozenset({"load"})
    specimen_keys = frozenset({"width", "thickness", "notch_depth", "height", "pin_offset"})
    abscissae = ("cmod", "load_line_displacement")
    control_quantity = "cmod"

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py); keys as in
    # kinds/wedge_splitting.py. W = 100 mm, B = 50 mm, a/W = 0.5, the E399 proportions otherwise.
    example = {
        "specimen": 'width = 0.1\nthickness = 0.05\nnotch_depth = 0.05',
        "spec": {"width": 0.1, "thickness": 0.05, "notch_depth": 0.05},
        "loading": 'control = "cmod"', "load": {},
        "x": ("cmod", "mm", 1e3), "y": ("load", "kN", 1e-3), "final": 1.5e-4,
        "bad": ("notch_depth = 0.05", "notch_depth = 0.12", "specimens.block.notch_depth"),
        "unsupported_x": "ctod",
    }

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("width", "thickness", "notch_depth"):
            s[k] = t.positive(raw, k, p)
        W = s["width"]
        if s["notch_depth"] >= W:
            raise t.error(f"{p}.notch_depth", f"= {s['notch_depth']:g} m is not smaller than the width {W:g} m "
                          "(from the load line to the back face): the notch would cut through the specimen",
                          value=s["notch_depth"])
        for k in ("height", "pin_offset"):
            v = t.positive(raw, k, p, required=False)
            if v is not None:
                s[k] = v
        H, off = s.get("height", HEIGHT * W), s.get("pin_offset", PIN_OFFSET * W)
        if 2 * off >= H:
            raise t.error(f"{p}.{'pin_offset' if 'pin_offset' in s else 'height'}", f"= {s.get('pin_offset', H):g} m: "
                          f"the pins (±{off:g} m from the crack plane) do not lie inside the height {H:g} m",
                          value=s.get("pin_offset", H))
        return s

    def control_per_abscissa(self, x_quantity, g):
        # the arms rotating about the crack tip: CMOD / load-line opening = (front + a) / a
        return 1.0 if x_quantity == "cmod" else (g.front + g.notches) / g.notches

    def ligament(self, g):
        return g.width - g.front - g.notches

    def geometry(self, spec, loading, resolution):
        W, T, a = spec["width"], spec["thickness"], spec["notch_depth"]
        H, off = spec.get("height") or HEIGHT * W, spec.get("pin_offset") or PIN_OFFSET * W
        target = 2 * RESOLUTION_MODULES[resolution]    # modules across W, as the wedge-splitting block's height
        best = None
        for n in range(max(4, int(0.75 * target)), int(1.3 * target) + 1):
            lc = W / n
            miss = (abs(FRONT * W / lc - round(FRONT * W / lc)) + abs(a / lc - round(a / lc))
                    + abs(off / lc - 0.5 - round(off / lc - 0.5)) + 0.5 * abs(H / lc - round(H / lc)))
            key = (round(miss, 6), abs(n - target))
            if best is None or key < best[0]:
                best = (key, n)
        n = best[1]
        lc = W / n
        nf = max(1, int(round(FRONT * W / lc)))
        ny = max(4, 2 * int(round(H / lc / 2)))                     # even: the crack plane at mid-height
        notes = []
        if abs(nf * lc - FRONT * W) > 1e-9 * W:
            notes.append(f"front built {nf * lc:.6g} m ahead of the load line instead of {FRONT * W:.6g} m")
        if abs(ny * lc - H) > 1e-9 * H:
            notes.append(f"height built {ny * lc:.6g} m instead of {H:.6g} m")
        if not 0.45 <= a / W <= 0.55:
            notes.append(f"a/W = {a / W:.3g} outside ASTM E399's 0.45–0.55")
        notes.append("pin holes not cut: each pin is a node column on the load line")
        g = SectionGeometry(lc, (nf + n, ny, 1), (nf + n) * lc, ny * lc, T * W, T / lc, lc, a, notes)
        g.front = nf * lc
        g.crack_row = ny // 2                                        # node row just below the crack plane
        # the pins symmetric about the middle of the two node rows either side of the crack plane
        m = min(max(0, int(round(off / lc - 0.5))), g.crack_row - 1)
        g.pin_rows = (g.crack_row - m, g.crack_row + 1 + m)
        if abs((m + 0.5) * lc - off) > 1e-9 * W:
            notes.append(f"pins built at ±{(m + 0.5) * lc:.6g} m from the crack plane's node rows' middle instead of ±{off:.6g} m "
                         "(node rows)")
        return g

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps = g.spacing, 1e-3 * g.spacing
        yc = g.crack_row * lc + 0.25 * lc                          # the crack plane (no node row on it)
        ylo, yhi = g.crack_row * lc, (g.crack_row + 1) * lc          # node rows either side of it
        xl = g.front                                                 # the load line
        col = lambda x, y: f"{{ min = {toml_point([x - eps, y - eps, -eps])}, max = {toml_point([x + eps, y + eps, lc + eps])} }}"
        out = [f'[case]\nname = "{name}"\ndescription = "compact tension, built by loop/ldemloop/kinds/compact_tension.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", "",
               "[[lattice.notch]]", f"from = {toml_point([-0.5 * lc, yc])}", f"to = {toml_point([xl + g.notches, yc])}", "",
               material_toml, "",
               "[node_sets.pin_lower]", f"box = {col(xl, g.pin_rows[0] * lc)}", "",
               "[node_sets.pin_upper]", f"box = {col(xl, g.pin_rows[1] * lc)}", "",
               "[node_sets.mouth_lower]", f"box = {col(0.0, ylo)}", "",
               "[node_sets.mouth_upper]", f"box = {col(0.0, yhi)}", "",
               "[node_sets.back]", f"box = {col(g.width, ylo)}", ""]
        zs, zb = z_supports([(xl, g.pin_rows[0] * lc), (0.0, g.height), (g.width, g.height)], lc)
        out += zs + quasi_static_section(steps, "mouth_upper", "mouth_lower", "y", final_control)
        out += boundaries([("pin_lower", "x", 0.0), ("pin_lower", "y", 0.0), ("back", "y", 0.0),
                           ("pin_upper", "y", 1e-4)] + zb)
        out += ["[output]", "plots = false", 'probes = ["mouth_lower", "mouth_upper", "pin_lower", "pin_upper"]', ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = r["pin_upper_y_force"] * g.force_scale
        cmod = r["mouth_upper_uy"] - r["mouth_lower_uy"]
        lld = r["pin_upper_uy"] - r["pin_lower_uy"]
        return SimCurve(load, {"cmod": cmod, "load_line_displacement": lld},
                        r.get("iterations", np.zeros_like(load)), unconverged_steps(run_dir))

    def characteristic_size(self, g):
        return g.width


KIND = CompactTension()
