"""Kind `l_shaped_panel`: the L-shaped panel of Winkler, Hofstetter & Niederwieser (load against
displacement, crack path)."""

from __future__ import annotations

import os

import numpy as np

from ..errors import UnsupportedError
from ..kind import (CurveKind, SectionGeometry, SimCurve, boundaries, broken_bar_midpoints, quasi_static_section,
                    read_reactions, toml_float, toml_point, unconverged_steps, z_supports)

# Modules along an L-panel's side: at 6 (Lc = size/6) the first bars to break were those at the clamped edge's
# corner, not at the re-entrant corner (measured on the 500 mm Winkler panel); at 16 the crack ran from the
# re-entrant corner to the free edge.
PANEL_MODULES = {"test": 12, "coarse": 24, "normal": 40}


class LShapedPanel(CurveKind):
    """The L-shaped panel (the arrangement of Winkler, Hofstetter & Niederwieser 2001): a square of side `size`
    without its lower-right square of side `cutout_size`; the bottom edge of the remaining leg is clamped, and
    the underside of the arm is pushed upwards on a strip at `load_offset` from its free end (default Lc).

    - Plane model one module thick, forces scaled by thickness/Lc; Lc = size/n with n near twice a beam's
      count, chosen so that the cut-out and the load line fall on nodes. The cut-out is a box
      `[[lattice.cutout]]`; the crack starts at the re-entrant corner (no notch, no seed).
    - Load: the arm's underside nodes within ±Lc/2 of the load line (a strip, not a point) are displaced in +y;
      `displacement` / `stroke` = their mean u_y (the leg's clamped edge does not move); load = their reaction.
      Load-point control: where the softening snaps back, the solver accepts unconverged increments.
    - Crack paths: the broken bars at the end of the run (as for plates), compared from the measured path's
      first point (usually the re-entrant corner).
    - `loading.contact` is refused: this builder knows only the arrangement above.
    """
    kind = "l_shaped_panel"
    reads_paths = True
    x_quantities = frozenset({"displacement", "cmod", "crack_opening", "stroke", "time"})
    y_quantities = frozenset({"load"})
    specimen_keys = frozenset({"size", "cutout_size", "thickness", "load_offset"})
    abscissae = ("displacement", "stroke")
    control_quantity = "displacement"
    PATH_EXTENSION = 1.0

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py): specimen keys (SI),
    # loading keys, the measured curve (x, y quantity, file units), the final control of the synthetic run
    # (normalised: reference material, simulate.E_REF / EPS_REF), and a malformed variant (text replacement in
    # experiment.toml) with the key its error must name
    example = {
        "specimen": 'size = 0.5\ncutout_size = 0.25\nthickness = 0.1\nload_offset = 0.03',
        "spec": {"size": 0.5, "cutout_size": 0.25, "thickness": 0.1, "load_offset": 0.03},
        "loading": 'control = "displacement"', "load": {},
        "x": ("displacement", "mm", 1e3), "y": ("load", "kN", 1e-3), "final": 4e-4,
        "bad": ("cutout_size = 0.25", "cutout_size = 0.6", "specimens.block.cutout_size"),
        # at the test lattice (14 modules) bars at the clamped edge's corner break too; at 18 the crack
        # runs from the re-entrant corner (PANEL_MODULES)
        "resolution": "coarse",
        # an abscissa the builder cannot simulate (the self-test expects exit 2 naming it)
        "unsupported_x": "cmod",
    }

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("size", "cutout_size", "thickness"):
            s[k] = t.positive(raw, k, p)
        if s["cutout_size"] >= s["size"]:
            raise t.error(f"{p}.cutout_size", f"= {s['cutout_size']:g} m is not smaller than the panel size "
                          f"{s['size']:g} m: nothing of the panel would be left", value=s["cutout_size"])
        v = t.positive(raw, "load_offset", p, required=False, allow_zero=True)
        if v is not None:
            if v >= s["cutout_size"]:
                raise t.error(f"{p}.load_offset", f"= {v:g} m is not smaller than the free length of the "
                              f"loaded arm (cutout_size = {s['cutout_size']:g} m)", value=v)
            s["load_offset"] = v
        return s

    def contact_edge_length(self, specimen, edge):
        return specimen["size"]

    def control_per_abscissa(self, x_quantity, g):
        return 1.0

    def geometry(self, spec, loading, resolution):
        if loading.get("contact"):
            raise UnsupportedError("loading.contact: the l_shaped_panel builder uses its fixed arrangement (leg "
                                   "clamped at the bottom, arm pushed up at load_offset from its end) and reads "
                                   "no contact zones; remove them or describe the test as pmma_crack_path (a plate)")
        S, C, T = spec["size"], spec["cutout_size"], spec["thickness"]
        off = spec.get("load_offset")
        target = PANEL_MODULES[resolution]
        best = None
        for n in range(max(6, int(0.75 * target)), int(1.3 * target) + 1):
            lc = S / n
            miss = abs(C / lc - round(C / lc)) + (0.1 * abs(off / lc - round(off / lc)) if off else 0.0)
            key = (round(miss, 6), abs(n - target))
            if best is None or key < best[0]:
                best = (key, n)
        n = best[1]
        lc = S / n
        notes = []
        cut = lc * round(C / lc)
        if abs(cut - C) > 1e-9 * S:
            notes.append(f"cut-out built {cut:.6g} m instead of {C:.6g} m (whole modules)")
        if off is None:
            off = lc
            notes.append("no load_offset: the load strip is centred Lc from the arm's end")
        off = max(lc, lc * round(off / lc))     # the strip stays on the arm
        g = SectionGeometry(lc, (n, n, 1), S, S, S * T, T / lc, S, 0.0, notes)
        g.cutout, g.load_x = cut, S - off
        return g

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps, S = g.spacing, 1e-3 * g.spacing, g.width
        leg = S - g.cutout                         # the leg's width; the arm's underside is at y = cutout
        out = [f'[case]\nname = "{name}"\ndescription = "L-shaped panel, built by loop/ldemloop/kinds/l_shaped_panel.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", "",
               "[[lattice.cutout]]", 'shape = "box"', f"min = {toml_point([leg, -lc, -lc])}",
               f"max = {toml_point([S + lc, g.cutout, 2 * lc])}", "", material_toml, "",
               "[node_sets.clamp]", f"box = {{ min = {toml_point([-eps, -eps, -eps])}, max = {toml_point([leg + eps, eps, lc + eps])} }}", "",
               "[node_sets.load]", f"box = {{ min = {toml_point([g.load_x - 0.5 * lc - eps, g.cutout - eps, -eps])}, "
               f"max = {toml_point([g.load_x + 0.5 * lc + eps, g.cutout + eps, lc + eps])} }}", ""]
        zs, zb = z_supports([(0.0, 0.0), (0.0, S), (S, S)], lc)
        out += zs + quasi_static_section(steps, "load", None, "y", final_control)
        out += boundaries([("clamp", "x", 0.0), ("clamp", "y", 0.0), ("load", "y", 1e-4)] + zb)
        out += ["[output]", "plots = false", 'probes = ["load"]', ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = r["load_y_force"] * g.force_scale
        d = r["load_uy"]
        return SimCurve(load, {"displacement": d, "stroke": d}, r.get("iterations", np.zeros_like(load)),
                        unconverged_steps(run_dir), path=broken_bar_midpoints(os.path.join(run_dir, "results.h5")))

    def characteristic_size(self, g):
        return g.width


KIND = LShapedPanel()
