"""Kind `three_point_bending`: notched and unnotched beams in three-point bending (load against CMOD,
deflection or stroke)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import DatasetError, UnsupportedError
from ..kind import (RESOLUTION_MODULES, CurveKind, SimCurve, broken_bar_midpoints, clear_notch_shift, read_reactions,
                    toml_float, toml_point, unconverged_steps)


@dataclass
class BeamGeometry:
    """The lattice of a beam in three-point bending and the physical meaning of its node sets."""
    spacing: float            # Lc
    modules: tuple            # (nx, ny, 1)
    origin: tuple
    span: float               # as built: distance between the support nodes
    depth: float
    thickness: float          # of the real specimen: forces are scaled by thickness / Lc
    notch_depth: float        # as built (the notch segment's length from the bottom)
    gauge_length: float       # CMOD gauge: distance between the two mouth node columns
    notched: bool
    notes: list = field(default_factory=list)
    notch_x: float = None     # x of the notch mouth (lattice coordinates, midspan x = 0); None: Lc/4
    notch_angle: float = 0.0  # from the vertical, positive when the tip leans towards +x [rad]
    x_shift: float = 0.0      # dataset x (from the beam's left end) = lattice x + x_shift
    read_path: bool = False   # read the crack path (an eccentric or inclined notch: mixed mode)
    # the notch_width effect (effects.NotchWidth): a slot of this many whole modules cut below the notch (0: none)
    notch_slot_modules: float = 0

    def describe(self) -> dict:
        d = {"Lc": self.spacing, "modules": list(self.modules), "span_built": self.span,
             "depth_built": self.modules[1] * self.spacing, "notch_depth_built": self.notch_depth,
             "cmod_gauge_length": self.gauge_length, "force_scale": self.thickness / self.spacing,
             "notes": self.notes, "run_control": getattr(self, "run_control", None)}
        if self.notch_x is not None:    # eccentric or inclined: where the mouth was built, from the left end
            d.update({"notch_mouth_x": self.notch_x + self.x_shift, "notch_angle_deg": math.degrees(self.notch_angle)})
        return d


class ThreePointBending(CurveKind):
    """Notched and unnotched beams in three-point bending, one module thick (a plate of thickness Lc with free
    z faces, close to plane stress), loaded at midspan, CMOD-controlled (stable through the softening).

    - Midspan is the corner-node plane x = 0. The notch is the segment x = Lc/4 from the bottom to
      notch_depth: it cuts, per module row, one edge bar, one centre bar and four diagonals — one full crack
      plane (docs/theory.md §2), and no node lies on it. The notch width is not modelled (a zero-width cut),
      except under the loop's notch_width effect (`notch_slot_modules` = w: the w module columns around the notch's
      are removed up to its last whole row, the CMOD gauge spans the slot's faces).
    - Unnotched beams get a seed flaw: the two bottom edge bars (both z layers) crossing x = Lc/4 start
      broken, so that the crack forms in that plane and not in its mirror image x = -Lc/4 (the two are
      loaded identically and a symmetric solution would soften both).
    - Supports: the bottom corner nodes at ±span/2 (both z layers) fix y; the left one also fixes x; z is
      fixed at one node of each support and of the load column (the rigid modes out of the plane).
    - Load: the top corner nodes at midspan are displaced in -y; their reaction is the machine load.
    - CMOD: mean x displacement of the bottom nodes right of the notch (x = Lc) minus those left of it
      (x = 0), gauge length Lc. Unnotched: the same over a gauge of the even multiple of Lc nearest to
      depth/5 (not less than 2·Lc), centred on x = Lc/4: the gauge length of an unnotched beam's CMOD is
      rarely reported, this choice is stated in the report.
    - An eccentric or inclined notch (`notch_offset` from midspan, `notch_angle` from the vertical; mixed mode,
      e.g. Jenq & Shah 1988, J. Eng. Mech. 114:2050): the segment from half a module below the bottom face along
      the notch's direction, `notch_depth` long; its mouth at the position Lc/4 beyond a node column nearest midspan +
      offset (an inclined one shifted by up to ±0.2 Lc more, so that no node lies on its line: kind.
      clear_notch_shift); CMOD across its mouth (gauge Lc); the load stays at midspan. The crack path is read
      (broken bars, dataset coordinates: x from the beam's left end) and compared with a measured `path`.
    - Deflection: mean y displacement of the bottom midspan nodes relative to the nodes at mid-depth above
      the supports (a yoke on the beam, free of the local crushing at the load and support nodes).
    """
    kind = "three_point_bending"
    reads_paths = True       # (with an eccentric or inclined notch: read_path)
    x_quantities = frozenset({"deflection", "cmod", "crack_opening", "ctod", "stroke", "time"})
    y_quantities = frozenset({"load"})
    specimen_keys = frozenset({"span", "depth", "thickness", "length", "notch_depth", "notch_width", "notch_offset",
                               "notch_angle"})
    abscissae = ("cmod", "deflection", "stroke", "displacement")
    control_quantity = "cmod"

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("span", "depth", "thickness"):
            s[k] = t.positive(raw, k, p)
        s["length"] = t.positive(raw, "length", p, required=False)
        if s["length"] is None:
            s["length"] = s["span"]
        elif s["length"] < s["span"]:
            raise t.error(f"{p}.length", f"= {s['length']:g} m is shorter than the span {s['span']:g} m: "
                          "the beam cannot rest on its supports", value=s["length"])
        s["notch_depth"] = t.positive(raw, "notch_depth", p, required=False, allow_zero=True) or 0.0
        if s["notch_depth"] >= s["depth"]:
            raise t.error(f"{p}.notch_depth", f"= {s['notch_depth']:g} m is not smaller than the depth "
                          f"{s['depth']:g} m: the notch would cut through the beam", value=s["notch_depth"])
        w = t.positive(raw, "notch_width", p, required=False)
        if w is not None:
            if s["notch_depth"] == 0:
                raise t.error(f"{p}.notch_width", "is given but notch_depth is 0 (an unnotched beam)", value=w)
            if w >= s["span"]:
                raise t.error(f"{p}.notch_width", f"= {w:g} m is not smaller than the span {s['span']:g} m",
                              value=w)
            s["notch_width"] = w
        for k, dim in (("notch_offset", "length"), ("notch_angle", "angle")):
            if k in raw:
                v = t.quantity(raw[k], f"{p}.{k}", dim)
                if s["notch_depth"] == 0:
                    raise t.error(f"{p}.{k}", "is given but notch_depth is 0 (an unnotched beam)", value=v)
                s[k] = v
        e, beta, a = s.get("notch_offset", 0.0), s.get("notch_angle", 0.0), s["notch_depth"]
        if abs(e) >= s["span"] / 2:
            raise t.error(f"{p}.notch_offset", f"= {e:g} m: the notch lies outside the span (|offset| < span/2 = "
                          f"{s['span'] / 2:g} m)", value=e)
        if not abs(beta) < 0.5 * math.pi:
            raise t.error(f"{p}.notch_angle", f"= {beta:g} rad: the notch must point into the beam (|angle| < 90° "
                          "from the vertical)", value=beta)
        if a > 0:
            mouth = (s["length"] / 2 + e, 0.0)
            tip = (mouth[0] + a * math.sin(beta), a * math.cos(beta))
            if not 0.0 < tip[0] < s["length"]:
                raise t.error(f"{p}.notch_angle", f"= {beta:g} rad: the notch tip x = {tip[0]:g} m lies beyond the "
                              f"beam's ends (length {s['length']:g} m)", value=beta)
            # the notch in the dataset's coordinates (x from the left end): run._path_results takes its tip
            s["notches"] = ({"from": mouth, "to": tip},)
        return s

    def check_path(self, rel, px, py, specimen, sname, row_lines):
        L, D = specimen["length"], specimen["depth"]
        tol = 1e-6 * L
        bad = np.where((px < -tol) | (px > L + tol) | (py < -tol) | (py > D + tol))[0]
        if bad.size:
            i = bad[0]
            raise DatasetError(rel, "column x", f"point ({px[i]:g}, {py[i]:g}) m lies outside the {L:g} × {D:g} m "
                               f"beam of specimen {sname} (x from its left end)", value=(px[i], py[i]),
                               line=row_lines[i])

    def control_per_abscissa(self, x_quantity, g):
        # a beam rotating about a hinge near the top: CMOD ≈ 4·D·δ/S (at least δ)
        return 1.0 if x_quantity == "cmod" else max(1.0, 4 * g.depth / g.span)

    def ligament(self, g):
        return g.modules[1] * g.spacing - g.notch_depth if g.notched else None

    def geometry(self, spec: dict, loading: dict, resolution: str) -> BeamGeometry:
        span, depth, thick = spec["span"], spec["depth"], spec["thickness"]
        length = spec.get("length") or span
        notch = spec.get("notch_depth") or 0.0
        target = RESOLUTION_MODULES[resolution]
        # Choose ny near the target so that span/2 falls on a corner node (support exactly at ±span/2) and
        # the notch tip near a module boundary; among equals the one nearest the target.
        best = None
        for ny in range(max(4, int(0.75 * target)), int(1.3 * target) + 1):
            lc = depth / ny
            miss = abs(span / 2 / lc - round(span / 2 / lc)) + 0.5 * abs(notch / lc - round(notch / lc))
            key = (round(miss, 6), abs(ny - target))
            if best is None or key < best[0]:
                best = (key, ny)
        ny = best[1]
        lc = depth / ny
        half_span_m = int(round(span / 2 / lc))
        half_len_m = max(int(round(length / 2 / lc)), half_span_m + 1)   # at least one module of overhang
        nx = 2 * half_len_m
        notes = []
        if abs(half_span_m * lc * 2 - span) > 1e-9 * span:
            notes.append(f"span built {2 * half_span_m * lc:.6g} m instead of {span:.6g} m (nearest node)")
        if abs(nx * lc - length) > 0.5 * lc:
            notes.append(f"length built {nx * lc:.6g} m (at least one module of overhang)")
        if spec.get("notch_width"):
            notes.append("notch width not modelled (zero-width cut)")
        notched = notch > 0
        if notched:
            gauge = lc
        else:
            gauge = max(2, 2 * int(round(depth / 5 / (2 * lc)))) * lc
        g = BeamGeometry(lc, (nx, ny, 1), (-half_len_m * lc, 0.0, 0.0), 2 * half_span_m * lc, ny * lc,
                         thick, notch, gauge, notched, notes)
        e, beta = spec.get("notch_offset", 0.0), spec.get("notch_angle", 0.0)
        if notched and (e != 0.0 or beta != 0.0):
            mouth = lc * round(e / lc - 0.25) + 0.25 * lc
            if beta != 0.0:
                mouth += clear_notch_shift(mouth, beta, notch, lc, nx, ny, x0=-half_len_m * lc)
            if abs(mouth - e) > 1e-9 * span:
                notes.append(f"notch mouth built {mouth:.6g} m from midspan instead of {e:.6g} m (off the node columns)")
            if abs(mouth) + lc >= g.span / 2:
                raise UnsupportedError(f"notch_offset = {e:g} m: the notch's gauge reaches a support at this "
                                       f"resolution (Lc = {lc:.4g} m, supports at ±{g.span / 2:g} m)")
            g.notch_x, g.notch_angle, g.x_shift, g.read_path = mouth, beta, length / 2, True
        return g

    def case_toml(self, g: BeamGeometry, name: str, material_toml: str, final_control: float,
                  steps: int) -> str:
        lc = g.spacing
        eps = 1e-3 * lc            # box half-width: selects one node column, tolerant of round-off
        xs = g.span / 2
        top = g.modules[1] * lc
        xn = 0.25 * lc if g.notch_x is None else g.notch_x    # the notch's mouth (no node on its line)
        slot = int(round(g.notch_slot_modules)) if g.notched and g.notch_angle == 0.0 else 0
        slot_rows = int(math.floor(g.notch_depth / lc + 1e-9)) if slot else 0
        if g.notched:
            xl = lc * math.floor(xn / lc)
            xr = xl + lc
            if slot_rows:
                # the slot's module columns around the notch's; the CMOD gauge across its faces
                xl -= lc * (slot // 2)
                xr = xl + slot * lc
        else:
            xl, xr = xn - g.gauge_length / 2, xn + g.gauge_length / 2
            # the gauge ends must be corner-node columns
            xl, xr = lc * round(xl / lc), lc * round(xr / lc)

        # the deflection's bottom nodes: midspan's (the notch's gauge when it is there)
        ml, mr = (xl, xr) if g.notch_x is None else (0.0, lc)

        def column_box(x, y):
            return f"{{ min = {toml_point([x - eps, y - eps, -eps])}, max = {toml_point([x + eps, y + eps, lc + eps])} }}"

        out = [f'[case]\nname = "{name}"\ndescription = "three-point bending, built by loop/ldemloop/kinds/three_point_bending.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]",
               f"origin = {toml_point(g.origin)}", ""]
        if g.notched and g.notch_angle != 0.0:
            ux, uy = math.sin(g.notch_angle), math.cos(g.notch_angle)
            a, b = [xn - 0.5 * lc * ux / uy, -0.5 * lc], [xn + g.notch_depth * ux, g.notch_depth * uy]
            out += ["[[lattice.notch]]", f"from = {toml_point(a)}", f"to = {toml_point(b)}", ""]
        elif g.notched:
            out += ["[[lattice.notch]]", f"from = {toml_point([xn, -0.5 * lc])}", f"to = {toml_point([xn, g.notch_depth])}", ""]
            if slot_rows:
                # a slot of removed modules (their centres inside the box) up to the last whole row below the notch
                # depth; the zero-width cut above finishes the notch's fraction of a module (effects.NotchWidth)
                out += ["[[lattice.cutout]]", 'shape = "box"', f"min = {toml_point([xl + 0.25 * lc, -0.5 * lc, -0.5 * lc])}",
                        f"max = {toml_point([xr - 0.25 * lc, slot_rows * lc - 0.25 * lc, 1.5 * lc])}", ""]
        else:
            # seed flaw: cuts the bottom edge bars (y = 0) between x = 0 and Lc only
            out += ["[[lattice.notch]]", f"from = {toml_point([xn, -0.1 * lc])}", f"to = {toml_point([xn, 0.1 * lc])}", ""]
        out += [material_toml, ""]
        out += ["[node_sets.support_left]", f"box = {column_box(-xs, 0.0)}", "",
                "[node_sets.support_right]", f"box = {column_box(xs, 0.0)}", "",
                "[node_sets.load]", f"box = {column_box(0.0, top)}", "",
                "[node_sets.zfix_left]", f"point = {toml_point([-xs, 0.0, 0.0])}", "",
                "[node_sets.zfix_right]", f"point = {toml_point([xs, 0.0, 0.0])}", "",
                "[node_sets.zfix_load]", f"point = {toml_point([0.0, top, 0.0])}", "",
                "[node_sets.mouth_left]", f"box = {column_box(xl, 0.0)}", "",
                "[node_sets.mouth_right]", f"box = {column_box(xr, 0.0)}", "",
                "[node_sets.mid_bottom]", f"box = {{ min = {toml_point([ml - eps, -eps, -eps])}, max = {toml_point([mr + eps, eps, lc + eps])} }}", "",
                "[node_sets.yoke_left]", f"point = {toml_point([-xs, g.modules[1] * lc / 2, 0.0])}", "",
                "[node_sets.yoke_right]", f"point = {toml_point([xs, g.modules[1] * lc / 2, 0.0])}", ""]
        out += ['[solver]', 'method = "quasi_static"', "",
                "[quasi_static]", f"steps = {steps}", 'control_nodes = "mouth_right"',
                'control_reference = "mouth_left"', 'control_component = "x"',
                f"final_control = {toml_float(final_control)}", "max_iterations = 200",
                # relative out-of-balance 1e-3: the load factor then agrees with a 1e-6 solve to 3e-4
                # (measured on a half-notched beam, 100 steps), far below the 1 % noise of the self-test,
                # at a fifth of the secant iterations
                "tolerance = 1e-3", ""]
        bcs = [("support_left", "y", 0.0), ("support_right", "y", 0.0), ("support_left", "x", 0.0),
               ("zfix_left", "z", 0.0), ("zfix_right", "z", 0.0), ("zfix_load", "z", 0.0),
               ("load", "y", -1e-4)]   # the loading pattern: scaled by the solver's load factor
        for nodes, comp, disp in bcs:
            out += ["[[boundary]]", f'nodes = "{nodes}"', f'component = "{comp}"', f"displacement = {toml_float(disp)}", ""]
        out += ["[output]", "plots = false",
                'probes = ["mouth_left", "mouth_right", "mid_bottom", "yoke_left", "yoke_right", "load"]', ""]
        return "\n".join(out)

    def read(self, run_dir: str, g: BeamGeometry) -> SimCurve:
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        scale = g.thickness / (g.modules[2] * g.spacing)
        load = -r["load_y_force"] * scale
        cmod = r["mouth_right_ux"] - r["mouth_left_ux"]
        yoke = 0.5 * (r["yoke_left_uy"] + r["yoke_right_uy"])
        deflection = -(r["mid_bottom_uy"] - yoke)
        stroke = -r["load_uy"]          # the load point relative to the (fixed) support nodes
        it = r.get("iterations", np.zeros_like(load))
        unconv = unconverged_steps(run_dir)
        path = None
        if g.read_path and os.path.exists(os.path.join(run_dir, "results.h5")):
            path = broken_bar_midpoints(os.path.join(run_dir, "results.h5")) + np.array([g.x_shift, 0.0])
        return SimCurve(load, {"cmod": cmod, "deflection": deflection, "stroke": stroke, "displacement": stroke},
                        it, unconv, path)

    def characteristic_size(self, g: BeamGeometry) -> float:
        return g.depth


KIND = ThreePointBending()
