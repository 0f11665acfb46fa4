"""Kind `four_point_shear`: an edge-notched beam in antisymmetric four-point bending (four-point shear; Arrea &
Ingraffea 1982), load against the crack mouth sliding or opening displacement, or a load point's displacement;
crack paths."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import DatasetError, UnsupportedError
from ..kind import (RESOLUTION_MODULES, CurveKind, SimCurve, broken_bar_midpoints, read_reactions, toml_float,
                    toml_point, unconverged_steps)


def _pair(t, raw, key, p, dimension, required=True):
    """[a, b] in SI, or { value = [a, b], unit = "mm" }."""
    full = f"{p}.{key}"
    if key not in raw:
        if required:
            raise t.error(full, "is required but missing")
        return None
    v = raw[key]
    unit = None
    if isinstance(v, dict):
        t.check_keys(v, full, {"value", "unit"}, required=("value", "unit"))
        unit, v = v["unit"], v["value"]
    if not isinstance(v, list) or len(v) != 2:
        raise t.error(full, f"= {v!r} must be a pair [a, b]", value=v)
    return tuple(t.quantity(x if unit is None else {"value": x, "unit": unit}, f"{full}[{i}]", dimension)
                 for i, x in enumerate(v))


def statics(supports, load_points, shares, x):
    """Support reactions (upward, per unit machine load) and the shear force at x (the net upward force on the part
    left of x, per unit load) of a beam on two supports under downward loads share_i at load_points."""
    xa, xb = supports
    rb = sum(s * (xl - xa) for s, xl in zip(shares, load_points)) / (xb - xa)
    ra = 1.0 - rb
    v = sum(r for r, xs in ((ra, xa), (rb, xb)) if xs < x) - sum(s for s, xl in zip(shares, load_points) if xl < x)
    return (ra, rb), v


@dataclass
class ShearBeamGeometry:
    spacing: float
    modules: tuple
    length: float
    depth: float
    thickness: float
    notch_x: float            # the notch plane (Lc/4 beyond a node column)
    notch_depth: float
    supports: tuple           # x of the bottom support node columns, as built
    load_points: tuple        # x of the top load node columns, as built
    shares: tuple
    shear_sign: float         # sign of the shear force at the notch: the sense of the loading's sliding
    bearing: float            # width of the steel plates at the supports and load points, as built
    notes: list = field(default_factory=list)

    @property
    def span(self) -> float:
        return abs(self.supports[1] - self.supports[0])

    def describe(self) -> dict:
        return {"Lc": self.spacing, "modules": list(self.modules), "notch_x": self.notch_x,
                "notch_depth": self.notch_depth, "supports_built": list(self.supports),
                "load_points_built": list(self.load_points), "load_shares": list(self.shares),
                "bearing_width_built": self.bearing,
                "force_scale": self.thickness / self.spacing, "notes": self.notes,
                "run_control": getattr(self, "run_control", None)}


class FourPointShear(CurveKind):
    """An edge-notched beam on two bottom supports, loaded on its top face at two points by a spreader that gives
    each a fixed share of the machine load (antisymmetric four-point bending: the notched section carries a large
    shear force and a small moment; Arrea & Ingraffea 1982, Mixed-mode crack propagation in mortar and concrete,
    Cornell Rep. 81-13; Schlangen 1993).

    - Plane model one module thick, forces scaled by thickness/Lc; Lc = depth/n with n near twice a beam's count
      through the depth (RESOLUTION_MODULES), chosen so that the supports and load points fall near node columns;
      the length in whole modules. Notch: the segment x = notch plane from half a module below the bottom face
      to `notch_depth` (a zero-width cut), its plane at the position Lc/4 beyond a node column nearest `notch_position`.
    - Supports and loads act through steel plates of `loading.bearing_width` (default depth/4, at least 2·Lc: the
      node columns within half of it from each point). A single node column tears: on the `test` lattice the
      bars under a load point and over a support broke before the notch (the shear beam's failure load is
      several times a bending beam's) and the beam fell apart at the peak. Plates of depth/8 on the example
      (coarse) let the notch crack compete with splitting under the inner load plate, and the curve depended
      on the control increment (peak 39.9–46.5 kN over three ramps); with depth/4 the crack grows from the notch
      tip and the peak is 55.35–55.44 kN over the same ramps. Supports: the bottom plates at
      `supports`; the first fixes x and y, the second y. Loads: `[[force]]` on the top plates at `load_points`,
      downward, `load_shares` of the load (a share may be negative: a lever), shared equally by a plate's nodes;
      the quasi-static solver scales the pattern. Load = the sum of the supports' reactions (the machine load).
      A support plate held in y at all its nodes does not rotate with the beam (a roller under a plate would):
      its reaction moves off its centre (on the example, reactions 0.4 % of P off the point-support statics with
      plates of 2 Lc, 1.1 % with depth/4; tests/loop/test_kind_elastic.py).
    - `cmsd` = the mouth lips' relative sliding Δu_y (the node columns either side of the notch at the bottom,
      gauge Lc), positive in the sense of the shear force at the notch (statics), the control (as in the test:
      stable through the softening); `cmod` = their Δu_x; `displacement` / `stroke` = the downward displacement
      of the load point with the larger share relative to the supports.
    - Crack path: broken bars (x from the left end), compared with a measured `path` from the notch tip.
    - Ligament = depth − notch_depth.
    """
    kind = "four_point_shear"
    reads_paths = True
    x_quantities = frozenset({"cmsd", "cmod", "displacement", "stroke", "crack_opening", "time"})
    y_quantities = frozenset({"load"})
    specimen_keys = frozenset({"length", "depth", "thickness", "notch_depth", "notch_position", "supports",
                               "load_points", "load_shares"})
    abscissae = ("cmsd", "cmod", "displacement", "stroke")
    control_quantity = "cmsd"

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py): a 0.6 × 0.2 m beam,
    # notch 0.06 m at midspan, antisymmetric four-point shear (Bažant & Pfeiffer 1986, ACI J. 83:456): inner
    # support and load c = 0.05 m either side of the notch, outer ones d = 0.2 m, shares d/(c + d) = 0.8 (inner
    # load) and c/(c + d) = 0.2 (outer): the notched section carries no moment and a shear force of 0.6·P
    # (statics), the inner sections c·0.6·P. On the `coarse` lattice (20 modules deep): on `test` (8) the plates,
    # at least 2 Lc wide, reach the notch's CMSD gauge (its quick variant below moves the inner support out).
    example = {
        "specimen": ('length = 0.6\ndepth = 0.2\nthickness = 0.1\nnotch_depth = 0.06\nsupports = [0.1, 0.35]\n'
                     'load_points = [0.25, 0.5]\nload_shares = [0.8, 0.2]'),
        "spec": {"length": 0.6, "depth": 0.2, "thickness": 0.1, "notch_depth": 0.06, "supports": (0.1, 0.35),
                 "load_points": (0.25, 0.5), "load_shares": (0.8, 0.2)},
        "loading": 'control = "cmsd"\nbearing_width = 0.05', "load": {"bearing_width": 0.05},
        "x": ("cmsd", "mm", 1e3), "y": ("load", "kN", 1e-3), "final": 2e-5,
        "bad": ("load_shares = [0.8, 0.2]", "load_shares = [0.8, 0.3]", "specimens.block.load_shares"),
        "unsupported_x": "time",
        "resolution": "coarse",
        # The quick variant (tests/loop/test_kinds.py --quick, ctest loop/kind_four_point_shear): the same beam on
        # the `test` lattice (Lc = 0.025 m, 24 × 8 modules, a run ~0.3 s against ~8 s at `coarse`). There the
        # plates are 2 Lc wide, and the inner support at 0.35 m would reach the notch's CMSD gauge, so it stands one
        # column further out, at 0.375 m: the notched section then carries 0.53·P of shear and a small moment
        # (0.011·P·m, statics of the built points), the inner load's section 0.041·P·m. The crack grows from the
        # notch tip (the test checks where the broken bars lie); apart from it only the face bars at the plates'
        # edges break, as at `coarse`. With shares 0.7/0.3 instead the inner support's section (0.038·P·m, top in
        # tension) cracks in bending at the peak.
        "quick": {
            "specimen": ('length = 0.6\ndepth = 0.2\nthickness = 0.1\nnotch_depth = 0.06\nsupports = [0.1, 0.375]\n'
                         'load_points = [0.25, 0.5]\nload_shares = [0.8, 0.2]'),
            "spec": {"length": 0.6, "depth": 0.2, "thickness": 0.1, "notch_depth": 0.06, "supports": (0.1, 0.375),
                     "load_points": (0.25, 0.5), "load_shares": (0.8, 0.2)},
            "final": 3e-5,
            "resolution": "test",
        },
    }

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("length", "depth", "thickness", "notch_depth"):
            s[k] = t.positive(raw, k, p)
        L, D = s["length"], s["depth"]
        if s["notch_depth"] >= D:
            raise t.error(f"{p}.notch_depth", f"= {s['notch_depth']:g} m is not smaller than the depth {D:g} m: "
                          "the notch would cut through the beam", value=s["notch_depth"])
        xn = t.positive(raw, "notch_position", p, required=False)
        xn = L / 2 if xn is None else xn
        if not 0 < xn < L:
            raise t.error(f"{p}.notch_position", f"= {xn:g} m lies off the beam (0 < x < length = {L:g} m)", value=xn)
        s["notch_position"] = xn
        for k in ("supports", "load_points"):
            v = _pair(t, raw, k, p, "length")
            for i, x in enumerate(v):
                if not 0 <= x <= L:
                    raise t.error(f"{p}.{k}[{i}]", f"= {x:g} m lies off the beam (0 ≤ x ≤ length = {L:g} m)", value=x)
            if abs(v[1] - v[0]) <= 1e-9 * L:
                raise t.error(f"{p}.{k}", f"= {list(v)}: the two points coincide", value=v)
            if any(abs(x - xn) < 1e-9 * L for x in v):
                raise t.error(f"{p}.{k}", f"= {list(v)}: a point lies on the notch (x = {xn:g} m)", value=v)
            s[k] = tuple(sorted(v)) if k == "supports" else v
        sh = _pair(t, raw, "load_shares", p, "dimensionless")
        if abs(sh[0] + sh[1] - 1.0) > 1e-6:
            raise t.error(f"{p}.load_shares", f"= {list(sh)}: the shares of the machine load must add up to 1 "
                          f"(sum {sh[0] + sh[1]:g})", value=sh)
        s["load_shares"] = sh
        _, v = statics(s["supports"], s["load_points"], sh, xn)
        if abs(v) < 1e-6:
            raise t.error(f"{p}.load_points", f"= {list(s['load_points'])}: with these supports and shares the notched "
                          "section carries no shear force (not a shear test; use three_point_bending)",
                          value=s["load_points"])
        s["notches"] = ({"from": (xn, 0.0), "to": (xn, s["notch_depth"])},)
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
        # sliding and opening are of the same order at the mouth; the load point moves about D/(a) times more
        return 1.0 if x_quantity in ("cmsd", "cmod") else max(1.0, g.notch_depth / g.depth)

    def ligament(self, g):
        return g.depth - g.notch_depth

    def characteristic_size(self, g):
        return g.depth

    def geometry(self, spec, loading, resolution):
        L, D, T, a = spec["length"], spec["depth"], spec["thickness"], spec["notch_depth"]
        xs = list(spec["supports"]) + list(spec["load_points"])
        target = 2 * RESOLUTION_MODULES[resolution]
        best = None
        for n in range(max(6, int(0.75 * target)), int(1.3 * target) + 1):
            lc = D / n
            miss = sum(abs(x / lc - round(x / lc)) for x in xs) + abs(L / lc - round(L / lc))
            key = (round(miss, 6), abs(n - target))
            if best is None or key < best[0]:
                best = (key, n)
        n = best[1]
        lc = D / n
        nx = int(round(L / lc))
        notes = []
        if abs(nx * lc - L) > 1e-9 * L:
            notes.append(f"length built {nx * lc:.6g} m instead of {L:.6g} m (whole modules)")
        snap = lambda x: lc * min(nx, max(0, int(round(x / lc))))
        sup = tuple(snap(x) for x in spec["supports"])
        lp = tuple(snap(x) for x in spec["load_points"])
        for name, a_, b_ in (("supports", sup, spec["supports"]), ("load points", lp, spec["load_points"])):
            if any(abs(u - v) > 1e-9 * L for u, v in zip(a_, b_)):
                notes.append(f"{name} built at {[round(u, 9) for u in a_]} m instead of {list(b_)} m (node columns)")
        xn0 = spec.get("notch_position", L / 2)
        xn = lc * round(xn0 / lc - 0.25) + 0.25 * lc
        if abs(xn - xn0) > 1e-9 * L:
            notes.append(f"notch built at x = {xn:.6g} m instead of {xn0:.6g} m (off the node columns)")
        bw = loading.get("bearing_width")
        if bw is None:
            bw = D / 4
        if bw < 2 * lc:
            notes.append(f"bearing plates {bw:.4g} m wide widened to 2 Lc = {2 * lc:.4g} m")
            bw = 2 * lc
        gauge = (xn - 0.25 * lc, xn + 0.75 * lc)
        if any(x + bw / 2 >= gauge[0] - 1e-9 and x - bw / 2 <= gauge[1] + 1e-9 for x in sup + lp):
            raise UnsupportedError(f"four_point_shear: a support or load plate ({bw:.4g} m wide) reaches the notch's "
                                   f"gauge at this resolution (Lc = {lc:.4g} m): move it further from the notch")
        _, v = statics(sup, lp, spec["load_shares"], xn)
        if abs(v) < 1e-6:
            raise UnsupportedError("four_point_shear: as built on the node columns the notched section carries no shear")
        return ShearBeamGeometry(lc, (nx, n, 1), nx * lc, D, T, xn, a, sup, lp, tuple(spec["load_shares"]),
                                 1.0 if v > 0 else -1.0, bw, notes)

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps, D = g.spacing, 1e-3 * g.spacing, g.depth
        col = lambda x, y: f"{{ min = {toml_point([x - eps, y - eps, -eps])}, max = {toml_point([x + eps, y + eps, lc + eps])} }}"
        h = 0.5 * g.bearing
        plate = lambda x, y: f"{{ min = {toml_point([x - h - eps, y - eps, -eps])}, max = {toml_point([x + h + eps, y + eps, lc + eps])} }}"
        xl, xr = g.notch_x - 0.25 * lc, g.notch_x + 0.75 * lc
        big = 0 if abs(g.shares[0]) >= abs(g.shares[1]) else 1
        out = [f'[case]\nname = "{name}"\ndescription = "four-point shear, built by loop/ldemloop/kinds/four_point_shear.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", "",
               "[[lattice.notch]]", f"from = {toml_point([g.notch_x, -0.5 * lc])}", f"to = {toml_point([g.notch_x, g.notch_depth])}", "",
               material_toml, "",
               "[node_sets.support_a]", f"box = {plate(g.supports[0], 0.0)}", "",
               "[node_sets.support_b]", f"box = {plate(g.supports[1], 0.0)}", "",
               "[node_sets.load_1]", f"box = {plate(g.load_points[0], D)}", "",
               "[node_sets.load_2]", f"box = {plate(g.load_points[1], D)}", "",
               "[node_sets.mouth_left]", f"box = {col(xl, 0.0)}", "",
               "[node_sets.mouth_right]", f"box = {col(xr, 0.0)}", "",
               "[node_sets.zfix_a]", f"point = {toml_point([g.supports[0], 0.0, 0.0])}", "",
               "[node_sets.zfix_b]", f"point = {toml_point([g.supports[1], 0.0, 0.0])}", "",
               "[node_sets.zfix_load]", f"point = {toml_point([g.load_points[big], D, 0.0])}", "",
               '[solver]', 'method = "quasi_static"', "",
               "[quasi_static]", f"steps = {steps}", 'control_nodes = "mouth_left"', 'control_reference = "mouth_right"',
               'control_component = "y"', f"final_control = {toml_float(g.shear_sign * final_control)}",
               "max_iterations = 200", "tolerance = 1e-3", ""]
        for nodes, comp in (("support_a", "x"), ("support_a", "y"), ("support_b", "y"), ("zfix_a", "z"),
                            ("zfix_b", "z"), ("zfix_load", "z")):
            out += ["[[boundary]]", f'nodes = "{nodes}"', f'component = "{comp}"', "displacement = 0.0", ""]
        for i, s in enumerate(g.shares):
            out += ["[[force]]", f'nodes = "load_{i + 1}"', 'component = "y"', f"total = {toml_float(-s)}", ""]
        out += ["[output]", "plots = false", f'probes = ["mouth_left", "mouth_right", "load_{big + 1}"]', ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = (r["support_a_y_force"] + r["support_b_y_force"]) * g.thickness / g.spacing
        cmsd = g.shear_sign * (r["mouth_left_uy"] - r["mouth_right_uy"])
        cmod = r["mouth_right_ux"] - r["mouth_left_ux"]
        big = 0 if abs(g.shares[0]) >= abs(g.shares[1]) else 1
        lpd = -r[f"load_{big + 1}_uy"]           # the supports do not move
        h5 = os.path.join(run_dir, "results.h5")
        path = broken_bar_midpoints(h5) if os.path.exists(h5) else None
        return SimCurve(load, {"cmsd": cmsd, "cmod": cmod, "displacement": lpd, "stroke": lpd},
                        r.get("iterations", np.zeros_like(load)), unconverged_steps(run_dir), path=path)


KIND = FourPointShear()
