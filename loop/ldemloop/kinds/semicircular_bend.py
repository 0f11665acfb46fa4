"""Kind `semicircular_bend`: the semicircular bend specimen SCB with an edge notch, straight or inclined (load
against CMOD or load-point displacement; crack paths)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import DatasetError, UnsupportedError
from ..kind import (CurveKind, clear_notch_shift, SimCurve, boundaries, broken_bar_midpoints, quasi_static_section,
                    read_reactions, toml_float, toml_point, unconverged_steps, z_supports)

# Modules across the radius R (the specimen's height): the arc and a notch of a/R = 0.2 need more than a beam's
# depth count; 8 at `test` gives a 0.2·R notch 1.6 modules long.
SCB_MODULES = {"test": 8, "coarse": 16, "normal": 30}


@dataclass
class SemicircleGeometry:
    """The lattice of an SCB specimen: a 2R × R box of modules, the modules whose centre lies outside the
    semicircle removed. Coordinates of the dataset: origin at the lower-left corner of that box (the flat face
    is y = 0, the centre of the circle (R, 0))."""
    spacing: float
    modules: tuple
    radius: float             # as built (a whole number of modules)
    thickness: float          # of the real specimen: forces are scaled by thickness / Lc
    half_span: float          # as built: supports at x = R ± half_span
    mouth: float              # x of the notch mouth on the flat face, as built
    notch_depth: float        # the notch's length along its direction
    notch_angle: float        # from the vertical (the load line), positive towards +x [rad]
    gauge: tuple              # x of the two node columns of the CMOD gauge on the flat face
    notes: list = field(default_factory=list)

    @property
    def depth(self) -> float:
        return self.radius

    @property
    def span(self) -> float:
        return 2 * self.half_span

    def tip(self) -> tuple:
        return (self.mouth + self.notch_depth * math.sin(self.notch_angle),
                self.notch_depth * math.cos(self.notch_angle))

    def describe(self) -> dict:
        return {"Lc": self.spacing, "modules": list(self.modules), "radius_built": self.radius,
                "span_built": self.span, "notch_mouth_x": self.mouth, "notch_depth": self.notch_depth,
                "notch_angle_deg": math.degrees(self.notch_angle), "cmod_gauge_length": self.gauge[1] - self.gauge[0],
                "force_scale": self.thickness / self.spacing, "notes": self.notes,
                "run_control": getattr(self, "run_control", None)}


class SemicircularBend(CurveKind):
    """A half disc of `radius` R and `thickness` resting with its flat face on two supports at `span` (2s) apart,
    loaded at the top of its arc; an edge notch from the flat face, `notch_depth` a long, at `notch_offset` from
    the centre, inclined by `notch_angle` β from the load line (mixed mode; Chong & Kuruppu 1984, Int. J. Fract.
    26 R59; the ISRM suggested method, Kuruppu et al. 2014, Rock Mech. Rock Eng. 47:267; inclined cracks: Lim et
    al. 1993, Int. J. Rock Mech. 30:185; Ayatollahi & Aliha 2007, Comput. Mater. Sci. 38:660).

    - Plane model one module thick (free faces, near plane stress), forces scaled by thickness/Lc; Lc = R/n with n
      near SCB_MODULES[resolution], chosen so that the supports fall on node columns. The semicircle: a 2R × R
      box of modules with a `[[lattice.outline]]` of the flat face and the arc: a module is kept when its centre
      lies inside the semicircle (a staircase outline, within a module).
    - Notch: a `[[lattice.notch]]` segment of the notch's direction from half a module below the flat face to the
      tip (a zero-width cut); its mouth is moved to Lc/4 beyond a node column, and by up to ±0.2 Lc more if a node
      would lie within MIN_CLEARANCE of the inclined line (noted), so that every bar it meets is cut.
    - Supports: the flat face's node columns at x = R ± s; the left one fixes x and y, the right one y (rollers).
      Load: the node column at the top of the arc (x = R, y = R), displaced in −y; its reaction is the load.
    - `cmod` = Δu_x of the flat face's node columns either side of the mouth (gauge Lc), the control (stable
      through the softening); `displacement` / `stroke` / `deflection` = −u_y of the load point relative to the
      supports (which do not move), the load-point displacement (LPD).
    - Crack path: midpoints of the bars broken at the end of the run (as `pmma_crack_path`); the measured path
      is compared with the crack grown from the notch tip (`notches` of the parsed specimen).
    - Ligament = the distance from the notch tip to the load point (`ligament`).
    """
    kind = "semicircular_bend"
    reads_paths = True
    x_quantities = frozenset({"cmod", "displacement", "deflection", "stroke", "crack_opening", "time"})
    y_quantities = frozenset({"load"})
    specimen_keys = frozenset({"radius", "thickness", "span", "notch_depth", "notch_offset", "notch_angle"})
    abscissae = ("cmod", "displacement", "deflection", "stroke")
    control_quantity = "cmod"

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py); keys as in
    # kinds/wedge_splitting.py. R = 50 mm, B = 25 mm, s/R = 0.8, a/R = 0.4, straight notch at the centre.
    example = {
        "specimen": 'radius = 0.05\nthickness = 0.025\nspan = 0.08\nnotch_depth = 0.02',
        "spec": {"radius": 0.05, "thickness": 0.025, "span": 0.08, "notch_depth": 0.02},
        "loading": 'control = "cmod"', "load": {},
        "x": ("cmod", "mm", 1e3), "y": ("load", "kN", 1e-3), "final": 1.5e-4,
        "bad": ("span = 0.08", "span = 0.12", "specimens.block.span"),
        "unsupported_x": "time",
    }

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("radius", "thickness", "span", "notch_depth"):
            s[k] = t.positive(raw, k, p)
        R = s["radius"]
        off = t.quantity(raw["notch_offset"], f"{p}.notch_offset", "length") if "notch_offset" in raw else 0.0
        beta = t.quantity(raw["notch_angle"], f"{p}.notch_angle", "angle") if "notch_angle" in raw else 0.0
        if s["span"] >= 2 * R:
            raise t.error(f"{p}.span", f"= {s['span']:g} m is not smaller than the diameter {2 * R:g} m: the "
                          "supports would lie off the flat face", value=s["span"])
        if abs(off) >= R:
            raise t.error(f"{p}.notch_offset", f"= {off:g} m: the notch mouth lies off the flat face (|offset| < "
                          f"R = {R:g} m)", value=off)
        if not abs(beta) < 0.5 * math.pi:
            raise t.error(f"{p}.notch_angle", f"= {beta:g} rad: the notch must point into the specimen "
                          "(|angle| < 90° from the vertical)", value=beta)
        a = s["notch_depth"]
        tip = (R + off + a * math.sin(beta), a * math.cos(beta))
        if math.hypot(tip[0] - R, tip[1]) >= R:
            raise t.error(f"{p}.notch_depth", f"= {a:g} m: the notch tip ({tip[0]:g}, {tip[1]:g}) m lies outside the "
                          f"semicircle of radius {R:g} m (centre ({R:g}, 0) m): it would cut the specimen through",
                          value=a)
        if "notch_offset" in raw:
            s["notch_offset"] = off
        if "notch_angle" in raw:
            s["notch_angle"] = beta
        # the notch as a segment in the dataset's coordinates (run._path_results takes the tip from it)
        s["notches"] = ({"from": (R + off, 0.0), "to": tip},)
        return s

    def check_path(self, rel, px, py, specimen, sname, row_lines):
        R = specimen["radius"]
        tol = 1e-6 * R
        bad = np.where((py < -tol) | (np.hypot(px - R, py) > R + tol))[0]
        if bad.size:
            i = bad[0]
            raise DatasetError(rel, "column x", f"point ({px[i]:g}, {py[i]:g}) m lies outside the semicircle of "
                               f"radius {R:g} m (centre ({R:g}, 0) m, flat face y = 0) of specimen {sname}",
                               value=(px[i], py[i]), line=row_lines[i])

    def control_per_abscissa(self, x_quantity, g):
        # a beam of depth R on a span 2s rotating about a hinge near the load: CMOD ≈ 2·R·δ/s (at least δ)
        return 1.0 if x_quantity == "cmod" else max(1.0, 2 * g.radius / g.half_span)

    def ligament(self, g):
        tx, ty = g.tip()
        return math.hypot(g.radius - tx, g.radius - ty)

    def geometry(self, spec, loading, resolution):
        R, T, a = spec["radius"], spec["thickness"], spec["notch_depth"]
        s = spec["span"] / 2
        off, beta = spec.get("notch_offset", 0.0), spec.get("notch_angle", 0.0)
        target = SCB_MODULES[resolution]
        best = None
        for n in range(max(6, int(0.75 * target)), int(1.3 * target) + 1):
            lc = R / n
            key = (round(abs(s / lc - round(s / lc)), 6), abs(n - target))
            if best is None or key < best[0]:
                best = (key, n)
        n = best[1]
        lc = R / n
        ms = int(round(s / lc))
        notes = []
        if abs(ms * lc - s) > 1e-9 * R:
            notes.append(f"span built {2 * ms * lc:.6g} m instead of {2 * s:.6g} m (node columns)")
        if ms > n - 1:
            raise UnsupportedError(f"span = {2 * s:g} m: the supports fall within a module ({lc:.4g} m) of the arc's "
                                   "ends at this resolution; no node column of the flat face carries them")
        # the mouth at the position a quarter module beyond a node column nearest the requested one (no node on the cut)
        x0 = lc * round((R + off) / lc - 0.25)
        mouth = x0 + 0.25 * lc
        shift = 0.0
        if abs(beta) > 1e-12:
            mouth += clear_notch_shift(mouth, beta, a, lc, 2 * n, n)
        if abs(mouth - (R + off)) > 1e-9 * R:
            notes.append(f"notch mouth at x = {mouth:.6g} m instead of {R + off:.6g} m (off the node columns)")
        if a < 2 * lc:
            notes.append(f"notch depth {a:.4g} m spans fewer than 2 modules")
        g = SemicircleGeometry(lc, (2 * n, n, 1), n * lc, T, ms * lc, mouth, a, beta, (x0, x0 + lc), notes)
        return g

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps, R = g.spacing, 1e-3 * g.spacing, g.radius
        ux, uy = math.sin(g.notch_angle), math.cos(g.notch_angle)
        start = [g.mouth - 0.5 * lc * ux / uy, -0.5 * lc]
        tip = list(g.tip())
        col = lambda x, y: f"{{ min = {toml_point([x - eps, y - eps, -eps])}, max = {toml_point([x + eps, y + eps, lc + eps])} }}"
        xl, xr = R - g.half_span, R + g.half_span
        out = [f'[case]\nname = "{name}"\ndescription = "semicircular bend, built by loop/ldemloop/kinds/semicircular_bend.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", "",
               "[[lattice.outline]]", f"vertices = [{toml_point([0.0, 0.0])}, {toml_point([2 * R, 0.0])}]",
               f'arcs = [{{ edge = 1, center = {toml_point([R, 0.0])}, direction = "ccw" }}]', "",
               "[[lattice.notch]]", f"from = {toml_point(start)}", f"to = {toml_point(tip)}", "",
               material_toml, "",
               "[node_sets.support_left]", f"box = {col(xl, 0.0)}", "",
               "[node_sets.support_right]", f"box = {col(xr, 0.0)}", "",
               "[node_sets.load]", f"box = {col(R, R)}", "",
               "[node_sets.mouth_left]", f"box = {col(g.gauge[0], 0.0)}", "",
               "[node_sets.mouth_right]", f"box = {col(g.gauge[1], 0.0)}", ""]
        zs, zb = z_supports([(xl, 0.0), (xr, 0.0), (R, R)], lc)
        out += zs + quasi_static_section(steps, "mouth_right", "mouth_left", "x", final_control)
        out += boundaries([("support_left", "x", 0.0), ("support_left", "y", 0.0), ("support_right", "y", 0.0),
                           ("load", "y", -1e-4)] + zb)
        out += ["[output]", "plots = false", 'probes = ["mouth_left", "mouth_right", "load"]', ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = -r["load_y_force"] * g.thickness / g.spacing
        cmod = r["mouth_right_ux"] - r["mouth_left_ux"]
        lpd = -r["load_uy"]                  # the supports do not move
        h5 = os.path.join(run_dir, "results.h5")
        path = broken_bar_midpoints(h5) if os.path.exists(h5) else None
        return SimCurve(load, {"cmod": cmod, "displacement": lpd, "deflection": lpd, "stroke": lpd},
                        r.get("iterations", np.zeros_like(load)), unconverged_steps(run_dir), path=path)

    def characteristic_size(self, g):
        return g.radius


KIND = SemicircularBend()
