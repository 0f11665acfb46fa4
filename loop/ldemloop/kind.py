"""What every experiment kind is (`CurveKind`, `TableKind`) and what their modules share.

An experiment kind (`dataset.kind`, validation/measured/FORMAT.md §3) is one module of `ldemloop/kinds/`
named after it, registered by one line of `kinds.KIND_MODULES`. The module holds the kind's whole knowledge:
its schema (the specimen keys and their checks, the axes a curve may have, the data it needs), the builder of
its ldem case and the reader of a finished run, and an example the synthetic self-test makes data from. It
defines `KIND`, an instance of one of the two classes below:

- `CurveKind`: load–displacement (or stress–strain) curves and crack paths, fitted by the loop of `run.py`:
  `geometry`, `case_toml`, `read` and the schema methods.
- `TableKind`: tables (one row per test) with a loop of their own: `run_loop` is what `run.run_loop` calls.

The dataset loader (`dataset.py`) asks the kind only for its schema; the loop asks only for the builder.
This module imports nothing of the package, so that every other module may import it.
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

# Lattice resolution: modules through the depth (the builder picks the count nearest to this for which the
# supports fall on nodes). "test" is for the self-test (its synthetic data are made on the same lattice, so
# the lattice error cancels), "coarse" and "normal" for measured data. The quasi-static solver costs
# ~13 ms per secant iteration on a 28 x 8 beam on this machine, so "normal" is for single runs only.
RESOLUTION_MODULES = {"test": 4, "coarse": 10, "normal": 20}


class Kind:
    """The schema part every kind has: what the dataset loader checks (FORMAT.md §3).

    `x_quantities` / `y_quantities`: the axes a curve of this kind may have (FORMAT.md §1); `needs`: the data
    type a dataset of the kind must have at least once; `specimen_keys`: the keys of `[specimens.NAME]` besides
    description, note and loading; `example`: the synthetic self-test's specimen (tests/loop/test_kinds.py)."""
    kind: str = ""
    x_quantities: frozenset = frozenset()
    y_quantities: frozenset = frozenset()
    needs: str = "curve"
    table_columns: tuple = ()
    specimen_keys: frozenset = frozenset()
    example: dict | None = None
    # the builder reads the simulated crack path (broken bars): a dataset of crack paths without any load curve is
    # then a path-only record, fitted on the path metric alone (path_only.py; FORMAT.md §3.2)
    reads_paths: bool = False

    def parse_specimen(self, t, raw: dict, p: str) -> dict:
        """The kind's keys of `[specimens.NAME]` (prefix `p`) in SI units, checked; `t` is the loader's typed
        access to experiment.toml (dataset._Toml: t.positive, t.string, t.point, t.error)."""
        raise NotImplementedError

    def check_loading(self, t, loading: dict, specimen: dict, p: str, sname: str) -> None:
        """Checks of a specimen's merged loading against its geometry (a bearing strip wider than the disc)."""

    def contact_edge_length(self, specimen: dict, edge: str) -> float | None:
        """The length of `edge` (x_min, ...) that `loading.contact` zones must lie on, or None: no check."""
        return None

    def check_path(self, rel: str, px, py, specimen: dict, sname: str, row_lines: list) -> None:
        """Checks of a measured crack path's points against the specimen (raise errors.DatasetError)."""


class CurveKind(Kind):
    """A kind whose data are curves (and paths) fitted by the loop of run.py. The builder:

    - `geometry(spec, loading, resolution)` -> a geometry object (`spacing`, `modules`, `depth`, `span`,
      `describe()`): the lattice the specimen becomes;
    - `case_toml(g, name, material_toml, final_control, steps)` -> the ldem case (the material part is written
      by simulate.material_toml from the shape parameters, so a builder knows nothing about fitting);
    - `read(run_dir, g)` -> `SimCurve` of the quantities the dataset can measure;
    - `abscissae`: the x quantities it simulates; `control_quantity`: what the solver controls;
      `control_per_abscissa(x, g)`: control per unit of abscissa x (sizes the run's ramp);
      `ordinate_factor(y, g)`: the ordinate per newton of load (e.g. stress = force / area).
    """
    abscissae: tuple = ()
    control_quantity: str = ""
    # a builder may run past the measured range (a crack path grows after a record that stops at the peak)
    PATH_EXTENSION = 1.0
    # the range of the number of increments of a run (None: run.STEPS..run.MAX_STEPS)
    STEPS_RANGE: tuple | None = None
    # the model is physical up to the record's first drop only (a lattice split by bearing strips: without crushing
    # bars its halves carry a rising load after the split): a record is compared, and the runs are driven, up to
    # observe.PAST_FIRST_DROP times the abscissa of its first drop (observe.up_to_first_drop)
    PHYSICAL_UP_TO_FIRST_DROP = False
    # shape parameters merged into every run's material (an effect's own value overrides them)
    base_shape: dict = {}

    def geometry(self, spec: dict, loading: dict, resolution: str):
        raise NotImplementedError

    def case_toml(self, g, name: str, material_toml: str, final_control: float, steps: int) -> str:
        raise NotImplementedError

    def read(self, run_dir: str, g) -> "SimCurve":
        raise NotImplementedError

    def control_per_abscissa(self, x_quantity: str, g) -> float:
        raise NotImplementedError

    def ordinate_factor(self, y_quantity: str, g) -> float:
        return 1.0

    def characteristic_size(self, g) -> float:
        return g.depth

    def ligament(self, g) -> float | None:
        """The ligament a crack crosses [m] where the specimen has one (selection.resolution_flags), else None."""
        return None

    def base_params(self, material: dict) -> list:
        """Base parameters of the kind besides E, f_t, G_f (fit.material_params), as effects.Param."""
        return []


class TableKind(Kind):
    """A kind whose data are tables (one row per test), with a loop of its own (kinds/dynamic_strength.py)."""
    needs = "table"

    def run_loop(self, ds, ldem: str, out_dir: str, jobs: int = 2, resolution: str = "coarse", cache_dir=None,
                 log=print, only_effects=None, budget_min: float = 15.0) -> dict:
        """The whole loop on dataset `ds`; returns the report (as run.run_loop)."""
        raise NotImplementedError


def parse_prism_or_cylinder(t, raw: dict, p: str) -> tuple[dict, float]:
    """`shape` = cylinder (diameter, length) or prism (width, depth, length) of an axial specimen, checked;
    returns the keys and the smaller lateral size."""
    s: dict = {}
    if "shape" not in raw:
        raise t.error(f"{p}.shape", "is required but missing (\"cylinder\" or \"prism\")")
    shape = t.string(raw["shape"], f"{p}.shape", choices=("cylinder", "prism"))
    s["shape"] = shape
    s["length"] = t.positive(raw, "length", p)
    if shape == "cylinder":
        s["diameter"] = t.positive(raw, "diameter", p)
        for k in ("width", "depth"):
            if k in raw:
                raise t.error(f"{p}.{k}", "is a key of a prism, not of a cylinder", value=raw[k])
        lateral = s["diameter"]
    else:
        s["width"] = t.positive(raw, "width", p)
        s["depth"] = t.positive(raw, "depth", p)
        if "diameter" in raw:
            raise t.error(f"{p}.diameter", "is a key of a cylinder, not of a prism", value=raw["diameter"])
        lateral = min(s["width"], s["depth"])
    return s, lateral


AXIAL_SPECIMEN_KEYS = frozenset({"shape", "diameter", "width", "depth", "length"})


@dataclass
class SimCurve:
    """One simulated test in the units of the specimen (forces already scaled to the real thickness).

    `channels` maps a measurable quantity (cmod, deflection, ...) to its values at each step; `load` is the
    machine load (positive in the sense of loading)."""
    load: np.ndarray
    channels: dict
    iterations: np.ndarray
    unconverged: int = 0
    path: np.ndarray | None = None     # crack points (x, y) at the end of the run, where the builder reads them

    def scaled(self, force_factor: float, length_factor: float) -> "SimCurve":
        # the crack path is geometry: the scaling of E and f_t leaves it unchanged
        return SimCurve(self.load * force_factor, {k: v * length_factor for k, v in self.channels.items()},
                        self.iterations, self.unconverged, self.path)

    def to_arrays(self) -> dict:
        out = {"load": self.load, "iterations": self.iterations, "unconverged": np.array(self.unconverged)}
        out.update({f"ch_{k}": v for k, v in self.channels.items()})
        if self.path is not None:
            out["path"] = self.path
        return out

    @staticmethod
    def from_arrays(a) -> "SimCurve":
        ch = {k[3:]: np.asarray(a[k]) for k in a.keys() if k.startswith("ch_")}
        path = np.asarray(a["path"]) if "path" in a.keys() else None
        return SimCurve(np.asarray(a["load"]), ch, np.asarray(a["iterations"]), int(a["unconverged"]), path)


def read_reactions(path: str) -> dict:
    """reactions.csv of a quasi-static run as column name -> float array."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {h: np.array([float(r[i]) for r in body]) for i, h in enumerate(head)}


def toml_float(v: float) -> str:
    return repr(float(v))


def toml_point(p) -> str:
    return "[" + ", ".join(toml_float(c) for c in p) + "]"


def unconverged_steps(run_dir: str) -> int:
    """Increments accepted out of balance (ldem's summary.json -> quasi_static.unconverged_steps)."""
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            return int(json.load(f).get("quasi_static", {}).get("unconverged_steps", 0))
    except (OSError, ValueError):
        return 0


def broken_bar_midpoints(h5_path: str, snapshot: int = -1) -> np.ndarray:
    """x, y of the midpoints (reference configuration) of the bars broken at a snapshot and not initially
    broken (docs/results_format.md: /snapshots/damage, /bars/initially_broken): the simulated crack."""
    import h5py
    with h5py.File(h5_path, "r") as f:
        xyz = f["/geometry/reference_position"][()]
        ends = f["/bars/connectivity"][()]
        dmg = f["/snapshots/damage"][snapshot]
        notch = f["/bars/initially_broken"][()].astype(bool) if "/bars/initially_broken" in f else np.zeros(len(ends), bool)
    broken = (dmg >= 1.0 - 1e-9) & ~notch
    mid = 0.5 * (xyz[ends[broken, 0], :2] + xyz[ends[broken, 1], :2])
    return mid


# The closest a node may come to an inclined notch's line [Lc]: a node on it (to round-off) would leave a bar
# bridging the cut (lattice.notch cuts a bar only when its ends lie strictly on opposite sides); 0.01 Lc is far
# above round-off and reachable within a ±0.2 Lc shift of the mouth.
MIN_CLEARANCE = 0.01


def notch_line_clear(mouth, angle, depth, lc, nx, ny, x0=0.0) -> float:
    """The smallest distance (in Lc) of a lattice node (corner or centre, x–y) to the notch segment's line within
    its extent (nodes at x0 + i·Lc, j·Lc and the module centres): a node on the line would leave a bar bridging the cut (lattice.notch cuts a bar only when its ends
    lie strictly on opposite sides)."""
    ux, uy = math.sin(angle), math.cos(angle)
    best = math.inf
    for cx, cy in ((0.0, 0.0), (0.5, 0.5)):
        for j in range(ny + 1):
            y = (j + cy) * lc
            if y > depth * uy + lc:
                break
            for i in range(nx + 1):
                x = x0 + (i + cx) * lc
                s = (x - mouth) * ux + y * uy          # along the notch
                if -lc <= s <= depth + lc:
                    best = min(best, abs((x - mouth) * uy - y * ux) / lc)
    return best


def clear_notch_shift(mouth, angle, depth, lc, nx, ny, x0=0.0) -> float:
    """The smallest shift of an inclined notch's mouth along x (steps of 0.01 Lc, within ±0.2 Lc) that keeps every
    node MIN_CLEARANCE off its line, else the shift of the largest clearance."""
    tried = []
    for d in sorted(np.linspace(-0.2, 0.2, 41), key=abs):
        c = notch_line_clear(mouth + d * lc, angle, depth, lc, nx, ny, x0)
        if c > MIN_CLEARANCE:
            return d * lc
        tried.append((c, d))
    return max(tried)[1] * lc


# --------------------------------------------------------------------------------------------------
# Uniaxial tension (prism or cylinder) and Brazilian discs: plane sections, one module thick
# --------------------------------------------------------------------------------------------------

@dataclass
class SectionGeometry:
    """A plane section of a specimen, one module thick, and how its forces scale to the real specimen."""
    spacing: float
    modules: tuple
    width: float              # as built, along x
    height: float             # as built, along y (the loading axis)
    area: float               # of the real specimen's loaded section (tension) or D·t (disc) [m²]
    force_scale: float        # real force / force of the one-module-thick section
    gauge: float              # strain gauge length (tension) [m]
    notches: float            # depth of each of the two side notches at mid-height (tension) [m]
    notes: list = field(default_factory=list)

    @property
    def depth(self) -> float:
        return self.height

    @property
    def span(self) -> float:
        return self.width

    def describe(self) -> dict:
        return {"Lc": self.spacing, "modules": list(self.modules), "force_scale": self.force_scale,
                "width_built": self.width, "height_built": self.height, "notes": self.notes,
                "run_control": getattr(self, "run_control", None)}


def z_supports(points, lc):
    """node sets + z boundaries at the given corner nodes (z = 0): the rigid modes out of the plane."""
    sets, bcs = [], []
    for i, p in enumerate(points):
        sets += [f"[node_sets.zfix{i}]", f"point = {toml_point([p[0], p[1], 0.0])}", ""]
        bcs.append((f"zfix{i}", "z", 0.0))
    return sets, bcs


def boundaries(bcs):
    out = []
    for nodes, c, disp in bcs:
        out += ["[[boundary]]", f'nodes = "{nodes}"', f'component = "{c}"', f"displacement = {toml_float(disp)}", ""]
    return out


def quasi_static_section(steps, control, reference, comp, final):
    out = ['[solver]', 'method = "quasi_static"', "", "[quasi_static]", f"steps = {steps}",
           f'control_nodes = "{control}"']
    if reference:
        out.append(f'control_reference = "{reference}"')
    return out + [f'control_component = "{comp}"', f"final_control = {toml_float(final)}", "max_iterations = 200",
                  "tolerance = 1e-3", ""]


class AxialKind(CurveKind):
    """What uniaxial tension and compression share: `strain` = control / gauge length, `stress` = force / the
    real section's area, and the section of a cylinder or a prism."""

    def control_per_abscissa(self, x_quantity, g):
        return g.gauge if x_quantity == "strain" else 1.0

    def ordinate_factor(self, y_quantity, g):
        return 1.0 / g.area if y_quantity == "stress" else 1.0


def prism_section(spec: dict):
    """(length, width across the lattice, area of the real section) of a cylinder or a prism specimen."""
    if spec["shape"] == "cylinder":
        w = spec["diameter"]
        return spec["length"], w, math.pi * w * w / 4
    return spec["length"], spec["width"], spec["width"] * spec["depth"]
