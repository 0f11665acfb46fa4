"""Kind `pmma_crack_path`: plates with holes and notches loaded on edge contact zones (crack-path specimens;
load against displacement and the crack path)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import DatasetError, UnsupportedError
from ..kind import (CurveKind, SimCurve, broken_bar_midpoints, read_reactions, toml_float, toml_point,
                    unconverged_steps)


# Modules through the plate's height: a plate needs more modules than a beam, for the hole's outline and
# for the crack path (its resolution is about Lc). "coarse": a 70 mm plate at Lc = 2.5 mm, 56 × 28 modules.
PLATE_MODULES = {"test": 14, "coarse": 28, "normal": 40}


@dataclass
class PlateGeometry:
    """The lattice of a plate (one module thick) and its contact zones as node sets."""
    spacing: float
    modules: tuple
    width: float
    height: float
    thickness: float
    holes: list               # [{"center": (x, y), "radius": r}]
    notches: list             # [{"from": (x, y), "to": (x, y)}] as in the dataset
    contacts: list            # [{"edge", "from", "to", "motion", "direction"}]
    driven: int               # index of the displaced contact zone
    notes: list = field(default_factory=list)
    # the CMOD gauge (`_mouth`): the corner-node columns either side of the mouth of the one notch that opens on an
    # edge along x or y, and the displacement component across it; None if no notch does (or several)
    mouth: dict | None = None
    outline: dict | None = None   # {"vertices", "arcs"} as in the dataset: the plate's outline, or None: the box

    @property
    def depth(self) -> float:      # the size the residual statistics and effects use
        return self.height

    @property
    def span(self) -> float:
        return self.width

    def describe(self) -> dict:
        return {"Lc": self.spacing, "modules": list(self.modules), "force_scale": self.thickness / self.spacing,
                "holes": len(self.holes), "notches": len(self.notches), "notes": self.notes,
                "run_control": getattr(self, "run_control", None)}


def _contact_box(c: dict, g: "PlateGeometry", eps: float) -> str:
    """The node-set box of a contact zone: the edge's node column (all z) between `from` and `to`."""
    lc = g.spacing
    if c["edge"] in ("x_min", "x_max"):
        x = 0.0 if c["edge"] == "x_min" else g.width
        lo, hi = [x - eps, c["from"] - eps, -eps], [x + eps, c["to"] + eps, lc + eps]
    else:
        y = 0.0 if c["edge"] == "y_min" else g.height
        lo, hi = [c["from"] - eps, y - eps, -eps], [c["to"] + eps, y + eps, lc + eps]
    return f"{{ min = {toml_point(lo)}, max = {toml_point(hi)} }}"


def _contact_mid(c: dict, g: "PlateGeometry") -> list:
    """The corner node (z = 0) nearest the middle of a contact zone."""
    lc = g.spacing
    s = lc * round(0.5 * (c["from"] + c["to"]) / lc)
    if c["edge"] in ("x_min", "x_max"):
        return [0.0 if c["edge"] == "x_min" else g.width, s, 0.0]
    return [s, 0.0 if c["edge"] == "y_min" else g.height, 0.0]


class PlateCrackPath(CurveKind):
    """A plate with holes and notches, loaded through contact zones on its edges; the crack path is read
    from the broken bars (kind `pmma_crack_path`, any plate of the documented format).

    - One module thick (free z faces, near plane stress); forces scaled by thickness/Lc. Lc = height/n with
      n near PLATE_MODULES[resolution], chosen so that the contact zones' ends fall on nodes.
    - Outline (optional `outline`, a polygon whose edges may be circular arcs, inside the W × H box): written as
      ldem's `[[lattice.outline]]`: a module is kept when its centre lies inside it (a plate of any shape with
      rounded or curved edges). The contact zones must still lie on the box's edges, where the outline must
      keep material.
    - Holes: `[[lattice.cutout]]` cylinders (a module is removed when its centre is inside). Notches:
      `[[lattice.notch]]` segments; a notch that starts on a hole's rim is extended Lc into the hole, so that
      the cut meets the outline the module removal leaves (no bridge of bars between notch and hole).
    - Contact zones (`loading.contact`) are frictionless rigid platens: `fixed` fixes the displacement
      normal to its edge (and the tangential one at the zone's middle node only: the rigid translation);
      `displaced` prescribes the component along `direction` (which must be x or y) and leaves the other
      free. A no-slip platen (both components held) was tried on the Réthoré plate at Lc = 2.5 mm: the
      restrained lateral expansion broke bars from both ends of the driven zone and around the hole, and the
      notch crack grew only ~15 mm (563 broken bars at 3e-5 m, reference material); with frictionless zones
      the notch crack ran to the left edge (610 broken bars at 3e-5 m). Friction is left to a candidate effect. Exactly one zone must be displaced: it is the machine, and its displacement along
      `direction` (the fixed zones do not move) is the controlled quantity and the measured
      `displacement` / `stroke`. `loaded` (a force boundary) cannot be followed by the displacement-
      controlled solver: an error. z is fixed at the middle corner node of each contact zone and at one
      more node (the rigid modes out of the plane).
    - Load = the reaction of the driven zone along `direction` (positive in the sense of loading).
    - Crack path: midpoints of the bars broken at the last snapshot (damage ≥ 1 − 1e-9) that were not
      initially broken, in the x–y plane (SimCurve.path); `crack_polyline` orders them into a polyline.
    - CMOD (where a notch opens on an edge, along x or y, and only one does): the displacement across the notch
      (x for a notch along y, y for one along x) of the edge's corner-node column just beyond the notch line
      minus that just before it (gauge: their distance, about Lc), as on the beams.
    - Past the measured range the run continues to PATH_EXTENSION × the range, so that the crack has
      grown through the plate when the measured curve stops at the peak.
    """
    kind = "pmma_crack_path"
    reads_paths = True
    x_quantities = frozenset({"displacement", "stroke", "cmod", "time"})
    y_quantities = frozenset({"load"})
    needs = "path"
    specimen_keys = frozenset({"width", "height", "thickness", "holes", "notches", "outline"})
    abscissae = ("displacement", "stroke", "cmod")
    control_quantity = "displacement"
    # the crack must grow after the measured peak (the records stop there): run to this multiple of the
    # measured range (a PMMA plate in compression peaks when the crack starts)
    PATH_EXTENSION = 2.0
    # increments per run: ~15 up to the peak at the starting f_t/E (the records are nearly linear up to
    # it); a run of the 56 × 28 plate took 49 s CPU for 100 increments (2557 secant iterations)
    STEPS_RANGE = (30, 40)
    # secant iterations per increment: where a bar snaps, the cascade finishes over the next increments
    # (an increment still out of balance is accepted and counted); 200 (the beams') spent most of a
    # plate run's time in a few snap-through increments
    MAX_ITERATIONS = 60

    def parse_specimen(self, t, raw, p):
        s = {}
        for k in ("width", "height", "thickness"):
            s[k] = t.positive(raw, k, p)
        W, H = s["width"], s["height"]
        tol = 1e-9 * max(W, H)

        def inside(pt, margin=0.0):
            return -tol + margin <= pt[0] <= W + tol - margin and -tol + margin <= pt[1] <= H + tol - margin

        holes = []
        for i, h in enumerate(raw.get("holes", [])):
            hp = f"{p}.holes[{i}]"
            if not isinstance(h, dict):
                raise t.error(hp, "must be a table { center = [x, y], radius = r }", value=h)
            t.check_keys(h, hp, {"center", "radius"}, required=("center", "radius"))
            c = t.point(h["center"], f"{hp}.center")
            r = t.positive(h, "radius", hp)
            if not (c[0] - r > -tol and c[0] + r < W + tol and c[1] - r > -tol and c[1] + r < H + tol):
                raise t.error(f"{hp}", f"hole of radius {r:g} m at ({c[0]:g}, {c[1]:g}) m does not lie inside "
                              f"the {W:g} × {H:g} m plate", value=c)
            holes.append({"center": c, "radius": r})
        notches = []
        for i, n in enumerate(raw.get("notches", [])):
            np_ = f"{p}.notches[{i}]"
            if not isinstance(n, dict):
                raise t.error(np_, "must be a table { from = [x, y], to = [x, y] }", value=n)
            t.check_keys(n, np_, {"from", "to", "width"}, required=("from", "to"))
            a = t.point(n["from"], f"{np_}.from")
            b = t.point(n["to"], f"{np_}.to")
            for key, pt in (("from", a), ("to", b)):
                if not inside(pt):
                    raise t.error(f"{np_}.{key}", f"= ({pt[0]:g}, {pt[1]:g}) m lies outside the {W:g} × {H:g} m "
                                  "plate", value=pt)
            if math.hypot(b[0] - a[0], b[1] - a[1]) <= tol:
                raise t.error(np_, "has zero length (from = to)", value=a)
            entry = {"from": a, "to": b}
            if "width" in n:
                entry["width"] = t.positive(n, "width", np_)
            notches.append(entry)
        s["holes"] = holes
        s["notches"] = notches
        if "outline" in raw:
            s["outline"] = self._parse_outline(t, raw["outline"], f"{p}.outline", W, H, tol)
        return s

    def _parse_outline(self, t, o, op, W, H, tol):
        """`outline = { vertices = [[x, y], ...], arcs = [{ edge, center, direction }] }`: the plate's outline,
        a polygon with circular arcs (ldem's [[lattice.outline]]), inside the W × H plate."""
        if not isinstance(o, dict):
            raise t.error(op, "must be a table { vertices = [[x, y], ...], arcs = [{ edge, center, direction }] }",
                          value=o)
        t.check_keys(o, op, {"vertices", "arcs"}, required=("vertices",))
        vs, unit = o["vertices"], None
        if isinstance(vs, dict):            # { value = [[x, y], ...], unit = "mm" }
            t.check_keys(vs, f"{op}.vertices", {"value", "unit"}, required=("value", "unit"))
            vs, unit = vs["value"], vs["unit"]
        arcs_raw = o.get("arcs", [])
        least = 2 if arcs_raw else 3
        if not isinstance(vs, list) or len(vs) < least:
            raise t.error(f"{op}.vertices", f"= {vs!r}: an outline needs at least {least} vertices [x, y]", value=vs)
        verts = [t.point(v if unit is None else {"value": v, "unit": unit}, f"{op}.vertices[{i}]")
                 for i, v in enumerate(vs)]
        for i, v in enumerate(verts):
            if not (-tol <= v[0] <= W + tol and -tol <= v[1] <= H + tol):
                raise t.error(f"{op}.vertices[{i}]", f"= ({v[0]:g}, {v[1]:g}) m lies outside the {W:g} × {H:g} m "
                              "plate", value=v)
            w = verts[(i + 1) % len(verts)]
            if math.hypot(w[0] - v[0], w[1] - v[1]) <= tol:
                raise t.error(f"{op}.vertices[{(i + 1) % len(verts)}]", f"is the same point as vertex {i}", value=w)
        if not isinstance(arcs_raw, list):
            raise t.error(f"{op}.arcs", "must be an array of tables { edge, center, direction }", value=arcs_raw)
        arcs, edges = [], set()
        for j, a in enumerate(arcs_raw):
            ap = f"{op}.arcs[{j}]"
            if not isinstance(a, dict):
                raise t.error(ap, "must be a table { edge = i, center = [x, y], direction = \"ccw\" | \"cw\" }",
                              value=a)
            t.check_keys(a, ap, {"edge", "center", "direction"}, required=("edge", "center", "direction"))
            e = a["edge"]
            if isinstance(e, bool) or not isinstance(e, int) or not 0 <= e < len(verts) or e in edges:
                raise t.error(f"{ap}.edge", f"= {e!r}: an edge index in [0, {len(verts) - 1}] (edge i runs from vertex i "
                              "to i + 1), each at most once", value=e)
            edges.add(e)
            c = t.point(a["center"], f"{ap}.center")
            d = t.string(a["direction"], f"{ap}.direction", choices=("ccw", "cw"))
            p0, p1 = verts[e], verts[(e + 1) % len(verts)]
            r0, r1 = math.hypot(p0[0] - c[0], p0[1] - c[1]), math.hypot(p1[0] - c[0], p1[1] - c[1])
            if not (r0 > tol and abs(r1 - r0) <= 1e-6 * r0):
                raise t.error(f"{ap}.center", f"= ({c[0]:g}, {c[1]:g}) m is not equidistant from the edge's vertices "
                              f"({r0:g} and {r1:g} m)", value=c)
            arcs.append({"edge": e, "center": c, "direction": d})
        return {"vertices": tuple(verts), "arcs": tuple(arcs)}

    def contact_edge_length(self, specimen, edge):
        return specimen["height"] if edge in ("x_min", "x_max") else specimen["width"]

    def check_path(self, rel, px, py, specimen, sname, row_lines):
        W, H = specimen["width"], specimen["height"]
        tol = 1e-6 * max(W, H)
        bad = np.where((px < -tol) | (px > W + tol) | (py < -tol) | (py > H + tol))[0]
        if bad.size:
            i = bad[0]
            raise DatasetError(rel, "column x", f"point ({px[i]:g}, {py[i]:g}) m lies outside "
                               f"the {W:g} × {H:g} m plate of specimen {sname}", value=(px[i], py[i]),
                               line=row_lines[i])

    def control_per_abscissa(self, x_quantity: str, g) -> float:
        if x_quantity == "cmod" and g.mouth is None:
            raise UnsupportedError("data: x = \"cmod\" on a plate: the CMOD gauge is the mouth of a notch that opens "
                                   "on an edge along x or y, and the plate has " +
                                   ("none" if not g.notches else "no such notch, or more than one"))
        # the control is the machine displacement itself; a notch mouth in these plates opens by about as much as
        # the machine moves (the run goes on to PATH_EXTENSION × the measured range)
        return 1.0

    def geometry(self, spec: dict, loading: dict, resolution: str) -> PlateGeometry:
        W, H, T = spec["width"], spec["height"], spec["thickness"]
        contacts = loading.get("contact") or []
        if not contacts:
            raise UnsupportedError("loading.contact: a plate needs contact zones (at least one fixed and one "
                                   "displaced); the dataset gives none")
        driven = [i for i, c in enumerate(contacts) if c["motion"] == "displaced"]
        if any(c["motion"] == "loaded" for c in contacts):
            raise UnsupportedError("loading.contact: motion = \"loaded\" (a force) cannot be followed past "
                                   "the peak by the displacement-controlled solver; give the zone as displaced")
        if len(driven) != 1:
            raise UnsupportedError(f"loading.contact: exactly one zone must be displaced (the machine); "
                                   f"the dataset has {len(driven)}")
        if not any(c["motion"] == "fixed" for c in contacts):
            raise UnsupportedError("loading.contact: at least one zone must be fixed (the reaction side)")
        d = contacts[driven[0]]["direction"]
        if abs(d[0]) > 1e-12 and abs(d[1]) > 1e-12:
            raise UnsupportedError(f"loading.contact[{driven[0]}].direction = {list(d)}: the solver controls "
                                   "one displacement component; give a direction along x or y")
        target = PLATE_MODULES[resolution]
        ends = [v for c in contacts for v in (c["from"], c["to"])]
        best = None
        for ny in range(max(6, int(0.8 * target)), int(1.25 * target) + 1):
            lc = H / ny
            miss = sum(abs(v / lc - round(v / lc)) for v in ends) + abs(W / lc - round(W / lc))
            key = (round(miss, 6), abs(ny - target))
            if best is None or key < best[0]:
                best = (key, ny)
        ny = best[1]
        lc = H / ny
        nx = int(round(W / lc))
        notes = []
        if abs(nx * lc - W) > 1e-9 * W:
            notes.append(f"width built {nx * lc:.6g} m instead of {W:.6g} m")
        for h in spec.get("holes", []):
            if h["radius"] < 2 * lc:
                notes.append(f"hole of radius {h['radius']:.4g} m is under 2 Lc: its outline is crude")
        if any("width" in n for n in spec.get("notches", [])):
            notes.append("notch width not modelled (zero-width cut)")
        g = PlateGeometry(lc, (nx, ny, 1), nx * lc, H, T, list(spec.get("holes", [])),
                          list(spec.get("notches", [])), list(contacts), driven[0], notes,
                          outline=spec.get("outline"))
        g.mouth = self._mouth(g)
        return g

    @staticmethod
    def _mouth(g: PlateGeometry) -> dict | None:
        """The CMOD gauge of the one notch with an end on an edge and running along x or y: the corner-node
        columns on that edge nearest either side of the notch line ("before", "after" along the edge) and the
        component across the notch. None if there is no such notch or more than one."""
        lc, tol = g.spacing, 1e-9 * max(g.width, g.height)
        found = []
        for n in g.notches:
            for a, b in ((n["from"], n["to"]), (n["to"], n["from"])):
                on_x_edge = abs(a[1]) < tol or abs(a[1] - g.height) < tol      # y_min or y_max
                on_y_edge = abs(a[0]) < tol or abs(a[0] - g.width) < tol       # x_min or x_max
                if on_x_edge and abs(b[0] - a[0]) < tol:       # a notch along y opening on a horizontal edge
                    along, at, across = a[0], a[1], "x"
                elif on_y_edge and abs(b[1] - a[1]) < tol:     # a notch along x opening on a vertical edge
                    along, at, across = a[1], a[0], "y"
                else:
                    continue
                k = along / lc
                lo = math.floor(k - 1e-6) if abs(k - round(k)) > 1e-6 else round(k) - 1
                hi = lo + 1 if abs(k - round(k)) > 1e-6 else round(k) + 1
                before, after = lo * lc, hi * lc
                pts = ([[before, at], [after, at]] if across == "x" else [[at, before], [at, after]])
                found.append({"before": pts[0], "after": pts[1], "component": across, "gauge": after - before})
        return found[0] if len(found) == 1 else None

    def _notch_segment(self, n: dict, g: PlateGeometry):
        a, b = np.array(n["from"], float), np.array(n["to"], float)
        u = (b - a) / np.linalg.norm(b - a)
        lc = g.spacing
        for h in g.holes:
            c = np.array(h["center"], float)
            for end, sgn in ((a, -1.0), (b, 1.0)):
                if abs(np.linalg.norm(end - c) - h["radius"]) < 0.5 * lc:
                    if sgn < 0:
                        a = a - lc * u
                    else:
                        b = b + lc * u
        return a, b

    def case_toml(self, g: PlateGeometry, name: str, material_toml: str, final_control: float,
                  steps: int) -> str:
        lc = g.spacing
        eps = 1e-3 * lc
        out = [f'[case]\nname = "{name}"\ndescription = "plate with holes and notches, built by loop/ldemloop/kinds/pmma_crack_path.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", ""]
        for i, h in enumerate(g.holes):
            out += ["[[lattice.cutout]]", 'shape = "cylinder"', f'name = "hole{i}"',
                    f"center = {toml_point(h['center'])}", f"radius = {toml_float(h['radius'])}", ""]
        for n in g.notches:
            a, b = self._notch_segment(n, g)
            out += ["[[lattice.notch]]", f"from = {toml_point(a)}", f"to = {toml_point(b)}", ""]
        if g.outline:
            o = g.outline
            arcs = ", ".join(f'{{ edge = {a["edge"]}, center = {toml_point(a["center"])}, direction = "{a["direction"]}" }}'
                             for a in o["arcs"])
            out += ["[[lattice.outline]]", "vertices = [" + ", ".join(toml_point(v) for v in o["vertices"]) + "]"]
            out += ([f"arcs = [{arcs}]"] if o["arcs"] else []) + [""]
        out += [material_toml, ""]
        zfix = []
        for i, c in enumerate(g.contacts):
            out += [f"[node_sets.contact{i}]", f"box = {_contact_box(c, g, eps)}", "",
                    f"[node_sets.contact{i}_mid]", f"point = {toml_point(_contact_mid(c, g))}", ""]
            zfix.append(f"contact{i}_mid")
        # a third z support off the line of the contact zones' middles (their line may be straight)
        out += ["[node_sets.zfix_extra]", f"point = {toml_point([lc * round(g.width / 2 / lc), g.height, 0.0])}", ""]
        zfix.append("zfix_extra")
        dr = g.contacts[g.driven]
        comp = "x" if abs(dr["direction"][0]) > 0 else "y"
        sign = dr["direction"][0] if comp == "x" else dr["direction"][1]
        sign = 1.0 if sign > 0 else -1.0
        out += ['[solver]', 'method = "quasi_static"', "",
                "[quasi_static]", f"steps = {steps}", f'control_nodes = "contact{g.driven}"',
                f'control_component = "{comp}"', f"final_control = {toml_float(sign * final_control)}",
                f"max_iterations = {self.MAX_ITERATIONS}", "tolerance = 1e-3", ""]
        bcs = []
        for i, c in enumerate(g.contacts):
            if c["motion"] == "fixed":
                normal = "x" if c["edge"] in ("x_min", "x_max") else "y"
                tangent = "y" if normal == "x" else "x"
                bcs += [(f"contact{i}", normal, 0.0), (f"contact{i}_mid", tangent, 0.0)]
        bcs += [(f"contact{g.driven}", comp, sign * 1e-4)]
        bcs += [(z, "z", 0.0) for z in zfix]
        for nodes, c, disp in bcs:
            out += ["[[boundary]]", f'nodes = "{nodes}"', f'component = "{c}"', f"displacement = {toml_float(disp)}", ""]
        probes = [f"contact{g.driven}"]
        if g.mouth is not None:
            for side in ("before", "after"):
                x, y = g.mouth[side]
                out += [f"[node_sets.mouth_{side}]", f"box = {{ min = {toml_point([x - eps, y - eps, -eps])}, "
                        f"max = {toml_point([x + eps, y + eps, lc + eps])} }}", ""]
            probes += ["mouth_before", "mouth_after"]
        out += ["[output]", "plots = false", "probes = [" + ", ".join(f'"{p}"' for p in probes) + "]", ""]
        return "\n".join(out)

    def read(self, run_dir: str, g: PlateGeometry) -> SimCurve:
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        scale = g.thickness / (g.modules[2] * g.spacing)
        dr = g.contacts[g.driven]
        comp = "x" if abs(dr["direction"][0]) > 0 else "y"
        sign = 1.0 if (dr["direction"][0] if comp == "x" else dr["direction"][1]) > 0 else -1.0
        name = f"contact{g.driven}"
        load = sign * r[f"{name}_{comp}_force"] * scale
        disp = sign * r[f"{name}_u{comp}"]
        it = r.get("iterations", np.zeros_like(load))
        channels = {"displacement": disp, "stroke": disp}
        if g.mouth is not None:
            c = g.mouth["component"]
            channels["cmod"] = r[f"mouth_after_u{c}"] - r[f"mouth_before_u{c}"]
        return SimCurve(load, channels, it, unconverged_steps(run_dir),
                        path=broken_bar_midpoints(os.path.join(run_dir, "results.h5")))

    def characteristic_size(self, g: PlateGeometry) -> float:
        return g.height


KIND = PlateCrackPath()
