"""Kind `uniaxial_tension`: prisms and cylinders pulled along their axis (stress against strain)."""

from __future__ import annotations

import os

import numpy as np

from ..kind import (AXIAL_SPECIMEN_KEYS, RESOLUTION_MODULES, AxialKind, SectionGeometry, SimCurve, boundaries,
                    parse_prism_or_cylinder, prism_section, quasi_static_section, read_reactions, toml_float,
                    toml_point, unconverged_steps, z_supports)


class UniaxialTension(AxialKind):
    """A prism or cylinder pulled along its axis: the plane section through the axis (width = the prism's
    width or the cylinder's diameter, length along y), one module thick; forces scaled by the real loaded
    area / (width·Lc), so `stress` = force / area of the real section.

    - Ends: the bottom face fixes y (and x at its middle node), the top face is displaced in +y (rigid,
      glued platens: the usual bonded end plates of a tension test; the ends' x is free, no lateral
      restraint). The elongation top − bottom is the control (`displacement`, `stroke`); `strain` =
      elongation / length (the whole length is the gauge: a clip gauge's length is rarely reported).
    - `notch_depth` > 0: two side notches at mid-length (`[[lattice.notch]]` from each side). Without
      notches a seed flaw (the edge bars crossing y = length/2 + Lc/4 on the left face start broken) picks the
      crack plane: a homogeneous bar would otherwise soften everywhere at once.
    - The softening branch of an unnotched specimen snaps back under elongation control (the solver then
      accepts unconverged steps); the curve up to the peak and the peak are exact.
    - Measured: the section's apparent modulus (stress / strain in the elastic range) is 0.840 E at 4 modules
      across (`test`) and 0.912 E at 10 (`coarse`), seed flaw included (the free faces of a thin lattice are
      softer; the cause was not separated further): a modulus fitted on measured stress–strain data is the
      lattice's, about 1/0.91 of the material's at `coarse`.
    """
    kind = "uniaxial_tension"
    x_quantities = frozenset({"strain", "displacement", "crack_opening", "stroke", "time"})
    y_quantities = frozenset({"stress", "load"})
    specimen_keys = AXIAL_SPECIMEN_KEYS | {"notch_depth"}
    abscissae = ("strain", "displacement", "stroke")
    control_quantity = "displacement"

    # The synthetic self-test's specimen (ldemloop/synthetic.py, tests/loop/test_kinds.py): specimen keys (SI),
    # loading keys, the measured curve (x, y quantity, file units), the final control of the synthetic run
    # (normalised: reference material, simulate.E_REF / EPS_REF), and a malformed variant (text replacement in
    # experiment.toml) with the key its error must name
    example = {
        "specimen": 'shape = "prism"\nwidth = 0.05\ndepth = 0.05\nlength = 0.1',
        "spec": {"shape": "prism", "width": 0.05, "depth": 0.05, "length": 0.1},
        "loading": 'control = "displacement"\nstress_state = "tension"', "load": {},
        "x": ("strain", "-", 1.0), "y": ("stress", "MPa", 1e-6), "final": 2.5e-5,
        "bad": ('shape = "prism"', 'shape = "cylinder"', "specimens.block.diameter"),
        # an abscissa the builder cannot simulate (the self-test expects exit 2 naming it)
        "unsupported_x": "time",
    }

    def parse_specimen(self, t, raw, p):
        s, lateral = parse_prism_or_cylinder(t, raw, p)
        v = t.positive(raw, "notch_depth", p, required=False, allow_zero=True)
        if v is not None:
            if 2 * v >= lateral:
                raise t.error(f"{p}.notch_depth", f"= {v:g} m: two notches of this depth meet across "
                              f"the {lateral:g} m section", value=v)
            s["notch_depth"] = v
        return s

    def ligament(self, g):
        return g.width - 2 * g.notches if g.notches else None

    def geometry(self, spec, loading, resolution):
        L, w, area = prism_section(spec)
        notch = spec.get("notch_depth") or 0.0
        target = RESOLUTION_MODULES[resolution]
        nx = max(4, target)
        lc = w / nx
        ny = max(2, 2 * int(round(L / lc / 2)))       # even: mid-length on a node row
        notes = []
        if abs(ny * lc - L) > 1e-9 * L:
            notes.append(f"length built {ny * lc:.6g} m instead of {L:.6g} m (whole modules)")
        if spec["shape"] == "cylinder":
            notes.append("cylinder as its axial plane section (force scaled by the circular area)")
        return SectionGeometry(lc, (nx, ny, 1), w, ny * lc, area, area / (w * lc), ny * lc, notch, notes)

    def case_toml(self, g, name, material_toml, final_control, steps):
        lc, eps = g.spacing, 1e-3 * g.spacing
        H, W = g.height, g.width
        ym = lc * (g.modules[1] // 2) + 0.25 * lc       # the crack plane, no node on it
        out = [f'[case]\nname = "{name}"\ndescription = "uniaxial tension, built by loop/ldemloop/kinds/uniaxial_tension.py"\n',
               "[lattice]", f"spacing = {toml_float(lc)}", f"modules = [{g.modules[0]}, {g.modules[1]}, 1]", ""]
        if g.notches > 0:
            out += ["[[lattice.notch]]", f"from = {toml_point([-0.5 * lc, ym])}", f"to = {toml_point([g.notches, ym])}", "",
                    "[[lattice.notch]]", f"from = {toml_point([W - g.notches, ym])}", f"to = {toml_point([W + 0.5 * lc, ym])}", ""]
        else:
            out += ["[[lattice.notch]]", f"from = {toml_point([-0.1 * lc, ym])}", f"to = {toml_point([0.1 * lc, ym])}", ""]
        out += [material_toml, ""]
        box = lambda y: f"{{ min = {toml_point([-eps, y - eps, -eps])}, max = {toml_point([W + eps, y + eps, lc + eps])} }}"
        xm = lc * (g.modules[0] // 2)
        out += ["[node_sets.bottom]", f"box = {box(0.0)}", "", "[node_sets.top]", f"box = {box(H)}", "",
                "[node_sets.bottom_mid]", f"point = {toml_point([xm, 0.0, 0.0])}", ""]
        zs, zb = z_supports([(0.0, 0.0), (W, 0.0), (xm, H)], lc)
        out += zs + quasi_static_section(steps, "top", "bottom", "y", final_control)
        out += boundaries([("bottom", "y", 0.0), ("bottom_mid", "x", 0.0), ("top", "y", 1e-4)] + zb)
        out += ["[output]", "plots = false", 'probes = ["top", "bottom"]', ""]
        return "\n".join(out)

    def read(self, run_dir, g):
        r = read_reactions(os.path.join(run_dir, "reactions.csv"))
        load = r["top_y_force"] * g.force_scale
        elong = r["top_uy"] - r["bottom_uy"]
        return SimCurve(load, {"displacement": elong, "stroke": elong, "strain": elong / g.gauge},
                        r.get("iterations", np.zeros_like(load)), unconverged_steps(run_dir))

    def characteristic_size(self, g):
        return g.width


KIND = UniaxialTension()
