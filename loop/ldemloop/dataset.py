"""Loader and validator for ldem measured datasets (the format: validation/measured/FORMAT.md).

    from ldemloop.dataset import load_dataset, DatasetError
    ds = load_dataset("validation/measured/gregoire2013_beams")
    hn = ds.data["hn_load_cmod"]          # a Curve: hn.x, hn.y, hn.y_min, hn.y_max in SI units
    ds.split.calibration[0].mask          # the rows of hn that are for calibration

CLI:  /usr/bin/python3 -m ldemloop.dataset DATASET_DIR
prints a summary of the dataset, or the error (exit status 2).

What each experiment kind adds (its specimen keys and checks, the axes of its curves, the data it needs) is
the kind's schema (ldemloop/kinds/<kind>.py, `kind.Kind`); this module knows no kind by name.
"""

from __future__ import annotations

import csv
import difflib
import math
import os
import re
import sys
import tomllib
from dataclasses import dataclass, field

import numpy as np

from .errors import DatasetError
from .kinds import KINDS

FORMAT_VERSION = 1
EXPERIMENT_FILE = "experiment.toml"
PROVENANCE_FILE = "PROVENANCE.md"


# --------------------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------------------

def _suggest(word: str, allowed) -> str:
    allowed = sorted(allowed)
    close = difflib.get_close_matches(word, allowed, n=1, cutoff=0.6)
    hint = f"did you mean {close[0]}? " if close else ""
    return f"{hint}allowed: {', '.join(allowed)}"


# --------------------------------------------------------------------------------------------------
# Units
# --------------------------------------------------------------------------------------------------

_SQRT_M = "sqrt(m)"


def normalise_unit(unit: str) -> str:
    """Canonical spelling of a unit string: no spaces, '·' '*' '.' as separators dropped,
    micro signs unified, superscripts written with ^, and every spelling of √m as sqrt(m)."""
    s = unit.strip()
    s = s.replace("μ", "µ")          # Greek mu -> micro sign
    s = s.replace("²", "^2").replace("³", "^3").replace("⁻¹", "^-1")
    s = re.sub(r"\s+", "", s)
    for base in ("mm", "m"):   # mm first: "mm^0.5" also ends in "m^0.5"
        root = f"sqrt({base})"
        for spelling in (f"√({base})", f"√{base}", f"{base}^(1/2)", f"{base}^1/2", f"{base}^(0.5)", f"{base}^0.5"):
            s = s.replace(spelling, root)
    s = s.replace("·", ".").replace("⋅", ".").replace("*", ".")
    s = re.sub(r"(?<!\d)\.|\.(?!\d)", "", s)   # a '.' not inside a number is a separator
    return s


def _build_units():
    table: dict[str, dict[str, float]] = {}

    def add(dim, factor, *spellings):
        d = table.setdefault(dim, {})
        for sp in spellings:
            d[normalise_unit(sp)] = factor

    add("length", 1.0, "m")
    add("length", 1e-2, "cm")
    add("length", 1e-3, "mm")
    add("length", 1e-6, "µm", "um")
    add("length", 1e-9, "nm")
    add("force", 1.0, "N")
    add("force", 1e3, "kN")
    add("force", 1e6, "MN")
    add("force", 1e-3, "mN")
    add("stress", 1.0, "Pa", "N/m^2")
    add("stress", 1e3, "kPa", "kN/m^2")
    add("stress", 1e6, "MPa", "N/mm^2", "MN/m^2")
    add("stress", 1e9, "GPa", "kN/mm^2")
    add("stress", 1e5, "bar")
    add("dimensionless", 1.0, "-", "1", "m/m", "mm/mm")
    add("dimensionless", 1e-2, "%")
    add("dimensionless", 1e-3, "‰")
    add("dimensionless", 1e-6, "µε", "ue", "microstrain")
    add("strain_rate", 1.0, "1/s", "/s", "s^-1", "s-1")
    add("strain_rate", 1.0 / 60.0, "1/min", "/min")
    add("time", 1.0, "s")
    add("time", 1e-3, "ms")
    add("time", 1e-6, "µs", "us")
    add("time", 60.0, "min")
    add("time", 3600.0, "h")
    add("velocity", 1.0, "m/s")
    add("velocity", 1e-3, "mm/s")
    add("velocity", 1e-6, "µm/s", "um/s")
    add("velocity", 1.0 / 60.0, "m/min")
    add("velocity", 1e-3 / 60.0, "mm/min")
    add("velocity", 1e-6 / 60.0, "µm/min", "um/min")
    add("force_rate", 1.0, "N/s")
    add("force_rate", 1e3, "kN/s")
    add("force_rate", 1.0 / 60.0, "N/min")
    add("force_rate", 1e3 / 60.0, "kN/min")
    add("stress_rate", 1.0, "Pa/s")
    add("stress_rate", 1e3, "kPa/s")
    add("stress_rate", 1e6, "MPa/s", "N/mm^2/s")
    add("stress_rate", 1e6 / 60.0, "MPa/min")
    add("energy", 1.0, "J", "N.m", "Nm")
    add("energy", 1e-3, "mJ", "N.mm", "Nmm")
    add("energy", 1e3, "kJ")
    add("fracture_energy", 1.0, "J/m^2", "N/m")
    add("fracture_energy", 1e3, "N/mm", "kJ/m^2")
    add("stress_intensity", 1.0, "Pa.m^0.5", "Pa√m", "Pa.sqrt(m)", "N/m^1.5", "N/m^(3/2)")
    add("stress_intensity", 1e3, "kPa.m^0.5", "kPa√m", "kPa.sqrt(m)")
    add("stress_intensity", 1e6, "MPa.m^0.5", "MPa√m", "MPa.sqrt(m)", "MN/m^1.5", "MN/m^(3/2)")
    add("stress_intensity", 1e6 * 1e-3 ** 0.5, "MPa.mm^0.5", "MPa√mm", "MPa.sqrt(mm)", "N/mm^1.5", "N/mm^(3/2)")
    add("density", 1.0, "kg/m^3")
    add("density", 1e3, "g/cm^3", "g/cc", "t/m^3", "kg/dm^3")
    add("mass", 1.0, "kg")
    add("mass", 1e-3, "g")
    add("mass", 1e-6, "mg")
    add("energy_density", 1.0, "J/m^3")
    add("energy_density", 1e3, "kJ/m^3")
    add("energy_density", 1e6, "MJ/m^3")
    add("angle", 1.0, "rad")
    add("angle", math.pi / 180.0, "deg", "°")
    return table


UNITS = _build_units()

SI_UNIT = {
    "length": "m", "force": "N", "stress": "Pa", "dimensionless": "-", "strain_rate": "1/s",
    "time": "s", "velocity": "m/s", "force_rate": "N/s", "stress_rate": "Pa/s", "energy": "J",
    "fracture_energy": "J/m^2", "stress_intensity": "Pa·m^0.5", "density": "kg/m^3", "mass": "kg",
    "energy_density": "J/m^3", "angle": "rad",
}


def to_si(value: float, factor: float) -> float:
    """value·factor, dividing by 1/factor when that is an integer (175 mm -> 0.175 exactly, not 0.17500000000000002)."""
    inv = 1.0 / factor
    if factor < 1.0 and abs(inv - round(inv)) < 1e-9 * inv:
        return value / round(inv)
    return value * factor


def unit_factor(unit: str, dimension: str) -> float | None:
    """SI factor of `unit` for `dimension`, or None when the unit is not one of that dimension."""
    return UNITS[dimension].get(normalise_unit(unit))


def unit_dimension(unit: str) -> str | None:
    n = normalise_unit(unit)
    for dim, spellings in UNITS.items():
        if n in spellings:
            return dim
    return None


def allowed_units(dimension: str) -> list[str]:
    return sorted(UNITS[dimension])


# --------------------------------------------------------------------------------------------------
# Vocabulary: column quantities, material properties, kinds
# --------------------------------------------------------------------------------------------------

QUANTITIES = {
    # lengths and displacements
    "deflection": "length", "cmod": "length", "displacement": "length",
    "platen_displacement": "length", "load_line_displacement": "length", "stroke": "length",
    "crack_opening": "length", "ctod": "length", "crack_length": "length", "x": "length", "cmsd": "length",
    "y": "length", "length": "length", "diameter": "length", "arc_length": "length",
    # forces
    "load": "force", "splitting_force": "force", "vertical_force": "force",
    # stresses and moduli
    "stress": "stress", "strength": "stress", "max_stress": "stress", "young_modulus": "stress",
    "apparent_modulus": "stress", "T_stress": "stress", "pressure": "stress",
    # dimensionless
    "strain": "dimensionless", "failure_strain": "dimensionless", "max_strain": "dimensionless",
    "poisson_ratio": "dimensionless", "porosity": "dimensionless",
    # rates and time
    "strain_rate": "strain_rate", "time": "time",
    # fracture mechanics
    "K_I": "stress_intensity", "K_II": "stress_intensity", "fracture_energy": "fracture_energy",
    # energies, masses
    "energy": "energy", "dissipated_energy": "energy", "energy_density": "energy_density",
    "mass": "mass", "density": "density",
}
STATS = ("mean", "min", "max", "sd")
PEAK_SUFFIX = "_at_peak"

PROPERTIES = {
    # name: (dimension, lower bound, lower inclusive, upper bound, upper inclusive)
    "young_modulus": ("stress", 0.0, False, math.inf, False),
    "poisson_ratio": ("dimensionless", -1.0, False, 0.5, False),
    "density": ("density", 0.0, False, math.inf, False),
    "tensile_strength": ("stress", 0.0, False, math.inf, False),
    "compressive_strength": ("stress", 0.0, False, math.inf, False),
    "flexural_strength": ("stress", 0.0, False, math.inf, False),
    "splitting_tensile_strength": ("stress", 0.0, False, math.inf, False),
    "fracture_energy": ("fracture_energy", 0.0, False, math.inf, False),
    "fracture_toughness": ("stress_intensity", 0.0, False, math.inf, False),
    "porosity": ("dimensionless", 0.0, True, 1.0, False),
    "max_aggregate_size": ("length", 0.0, False, math.inf, False),
    "shear_modulus": ("stress", 0.0, False, math.inf, False),
    "p_wave_velocity": ("velocity", 0.0, False, math.inf, False),
}
PROPERTY_KEYS = {"value", "unit", "status", "sd", "n", "bounds", "source", "note"}
STATUSES = ("known", "fit")

SPECIMEN_COMMON_KEYS = {"description": "text", "note": "text", "loading": "table"}

CONTROLS = {
    # control: dimension of loading.rate (None: no rate may be given)
    "displacement": "velocity", "stroke": "velocity", "deflection": "velocity",
    "cmod": "velocity", "crack_opening": "velocity", "cmsd": "velocity", "force": "force_rate",
    "stress": "stress_rate", "strain": "strain_rate", "impact": None, "unknown": None,
}
SELF_WEIGHT = ("included", "compensated", "negligible", "unknown")
EDGES = ("x_min", "x_max", "y_min", "y_max")
MOTIONS = ("fixed", "displaced", "loaded")
DATA_TYPES = ("curve", "table", "path")
PARTS = ("all", "pre_peak", "post_peak")


# --------------------------------------------------------------------------------------------------
# Result classes
# --------------------------------------------------------------------------------------------------

@dataclass
class Column:
    name: str             # as in the header, e.g. "load_mean"
    quantity: str | None  # "load" (None for a text column)
    stat: str | None      # "mean", "min", "max", "sd" or None
    unit: str | None      # unit as written, e.g. "kN" (None for a text column)
    factor: float         # SI factor applied
    values: object        # np.ndarray (SI) or list[str] for a text column


@dataclass
class Data:
    name: str
    type: str
    file: str
    specimen: str | None
    material: str | None
    material_column: str | None
    group: str | None
    description: str
    columns: dict[str, Column]

    @property
    def rows(self) -> int:
        return len(next(iter(self.columns.values())).values)

    def column(self, name: str):
        return self.columns[name].values

    def has(self, name: str) -> bool:
        return name in self.columns


@dataclass
class Curve(Data):
    x_quantity: str = ""
    y_quantity: str = ""

    @property
    def x(self) -> np.ndarray:
        return self.columns[self.x_quantity].values

    def _y(self, stat):
        name = self.y_quantity if stat is None else f"{self.y_quantity}_{stat}"
        c = self.columns.get(name)
        return None if c is None else c.values

    @property
    def y(self) -> np.ndarray | None:
        """The central curve: the plain y column, else its _mean column, else None (envelope only)."""
        v = self._y(None)
        return v if v is not None else self._y("mean")

    @property
    def y_min(self):
        return self._y("min")

    @property
    def y_max(self):
        return self._y("max")

    @property
    def y_sd(self):
        return self._y("sd")

    @property
    def y_reference(self) -> np.ndarray:
        """The curve a model is compared with and whose peak splits pre_peak from post_peak: the central column;
        without one, the mid-band of a `_min` and `_max` pair (the same rule as for a band given as two grouped
        files, `group_reference`); else the single envelope column."""
        if self.y is not None:
            return self.y
        if self.y_min is not None and self.y_max is not None:
            return 0.5 * (self.y_min + self.y_max)
        for v in (self.y_max, self.y_min):
            if v is not None:
                return v
        raise AssertionError("curve without a y column")

    @property
    def band(self) -> str:
        parts = []
        if self.y_min is not None or self.y_max is not None:
            parts.append("min/max" if (self.y_min is not None and self.y_max is not None)
                         else ("min only" if self.y_min is not None else "max only"))
        if self.y_sd is not None:
            parts.append("sd")
        return ", ".join(parts) if parts else "none"

    @property
    def peak_index(self) -> int:
        return int(np.nanargmax(self.y_reference))

    @property
    def x_monotonic(self) -> bool:
        return bool(np.all(np.diff(self.x) >= 0))


@dataclass
class Table(Data):
    pass


@dataclass
class Path(Data):
    @property
    def x(self) -> np.ndarray:
        return self.columns["x"].values

    @property
    def y(self) -> np.ndarray:
        return self.columns["y"].values

    @property
    def length(self) -> float:
        return float(np.sum(np.hypot(np.diff(self.x), np.diff(self.y))))


@dataclass
class Property:
    name: str
    status: str                    # "known" or "fit"
    value: float | None            # SI
    sd: float | None = None
    n: int | None = None
    bounds: tuple[float, float] | None = None
    source: str = ""
    note: str = ""


@dataclass
class Selection:
    data: str
    part: str
    where: dict
    mask: np.ndarray               # rows of the data entry selected

    @property
    def count(self) -> int:
        return int(self.mask.sum())


@dataclass
class Split:
    calibration: list[Selection]
    held_out: list[Selection]
    note: str = ""


@dataclass
class Dataset:
    path: str
    name: str
    kind: str
    title: str
    description: str
    references: list[str]
    specimens: dict[str, dict]
    materials: dict[str, dict[str, Property]]
    material_names: dict[str, str]
    loading: dict                  # dataset-wide loading
    data: dict[str, Data]
    split: Split
    provenance: str
    warnings: list[str] = field(default_factory=list)

    def loading_for(self, specimen: str) -> dict:
        """The loading of a specimen: the dataset-wide [loading] with the specimen's own keys over it."""
        merged = dict(self.loading)
        merged.update(self.specimens[specimen].get("loading", {}))
        return merged

    @property
    def curves(self) -> dict[str, Curve]:
        return {k: v for k, v in self.data.items() if isinstance(v, Curve)}

    @property
    def tables(self) -> dict[str, Table]:
        return {k: v for k, v in self.data.items() if isinstance(v, Table)}

    @property
    def paths(self) -> dict[str, Path]:
        return {k: v for k, v in self.data.items() if isinstance(v, Path)}


# --------------------------------------------------------------------------------------------------
# TOML helpers
# --------------------------------------------------------------------------------------------------

class _Toml:
    """Typed access to the parsed experiment.toml, with errors that name the file, key and line."""

    def __init__(self, file: str, text: str):
        self.file = file
        self.lines = text.splitlines()

    def line_of(self, key: str) -> int | None:
        """Best-effort line of a dotted key (a.b[1].c): the line that sets it, else the header of the
        deepest table on its path."""
        parts = re.sub(r"\[(\d+)\]", r".\1", key).split(".")
        header: list[str] = []
        counts: dict[tuple, int] = {}
        fallback, fallback_depth = None, 0
        for i, line in enumerate(self.lines):
            m = re.match(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]", line)
            if m:
                h = m.group(2).replace('"', "").replace(" ", "").split(".")
                if m.group(1) == "[[":
                    n = counts.get(tuple(h), -1) + 1
                    counts[tuple(h)] = n
                    h = h + [str(n)]
                header = h
                if h == parts[: len(h)] and len(h) > fallback_depth:
                    fallback, fallback_depth = i + 1, len(h)
                continue
            m = re.match(r'^\s*([A-Za-z0-9_."-]+)\s*=', line)
            if m:
                full = header + m.group(1).replace('"', "").split(".")
                if full == parts[: len(full)]:
                    return i + 1
        return fallback

    def error(self, key: str, message: str, value=None):
        return DatasetError(self.file, key, message, value=value, line=self.line_of(key))

    def check_keys(self, table: dict, prefix: str, allowed, required=()):
        for k in table:
            if k not in allowed:
                raise self.error(f"{prefix}.{k}" if prefix else k,
                                 f"is not a known key{' in ' + prefix if prefix else ''}: {_suggest(k, allowed)}",
                                 value=k)
        for k in required:
            if k not in table:
                raise self.error(f"{prefix}.{k}" if prefix else k, "is required but missing")

    def table(self, parent: dict, key: str, prefix: str, required=True) -> dict:
        full = f"{prefix}.{key}" if prefix else key
        if key not in parent:
            if required:
                raise self.error(full, "is required but missing")
            return {}
        v = parent[key]
        if not isinstance(v, dict):
            raise self.error(full, f"= {v!r} must be a table", value=v)
        return v

    def string(self, value, key: str, choices=None, identifier=False) -> str:
        if not isinstance(value, str):
            raise self.error(key, f"= {value!r} must be a string", value=value)
        if choices is not None and value not in choices:
            raise self.error(key, f"= \"{value}\" is not allowed: {_suggest(value, choices)}", value=value)
        if identifier and not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", value):
            raise self.error(key, f"= \"{value}\" may only contain letters, digits, _, - and .", value=value)
        return value

    def quantity(self, value, key: str, dimension: str) -> float:
        """A number in SI units, or { value = v, unit = "u" } converted to SI."""
        if isinstance(value, dict):
            self.check_keys(value, key, {"value", "unit"}, required=("value", "unit"))
            unit = self.string(value["unit"], f"{key}.unit")
            factor = unit_factor(unit, dimension)
            if factor is None:
                raise self.error(f"{key}.unit", f"= \"{unit}\" is not a unit of {dimension}: "
                                 f"allowed: {', '.join(allowed_units(dimension))}", value=unit)
            return to_si(self._number(value["value"], f"{key}.value"), factor)
        return self._number(value, key)

    def _number(self, value, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"= {value!r} must be a number", value=value)
        if not math.isfinite(value):
            raise self.error(key, f"= {value!r} must be finite", value=value)
        return float(value)

    def bound(self, value, key: str) -> float:
        """A number, where -inf and inf are allowed (open ends of a range)."""
        if isinstance(value, float) and math.isinf(value):
            return value
        return self._number(value, key)

    def point(self, value, key: str) -> tuple[float, float]:
        """[x, y] in m, or { value = [x, y], unit = "mm" }."""
        factor = 1.0
        if isinstance(value, dict):
            self.check_keys(value, key, {"value", "unit"}, required=("value", "unit"))
            unit = self.string(value["unit"], f"{key}.unit")
            f = unit_factor(unit, "length")
            if f is None:
                raise self.error(f"{key}.unit", f"= \"{unit}\" is not a unit of length: "
                                 f"allowed: {', '.join(allowed_units('length'))}", value=unit)
            factor, value = f, value["value"]
        if not isinstance(value, list) or len(value) != 2:
            raise self.error(key, f"= {value!r} must be a point [x, y]", value=value)
        return (to_si(self._number(value[0], f"{key}[0]"), factor), to_si(self._number(value[1], f"{key}[1]"), factor))

    def positive(self, table: dict, key: str, prefix: str, dimension="length", required=True,
                 allow_zero=False) -> float | None:
        full = f"{prefix}.{key}"
        if key not in table:
            if required:
                raise self.error(full, "is required but missing")
            return None
        v = self.quantity(table[key], full, dimension)
        if v < 0 or (v == 0 and not allow_zero):
            raise self.error(full, f"= {v:g} {SI_UNIT[dimension]} must be {'≥ 0' if allow_zero else '> 0'}",
                             value=v)
        return v


# --------------------------------------------------------------------------------------------------
# Specimens
# --------------------------------------------------------------------------------------------------

def _parse_specimen(t: _Toml, kind: str, name: str, raw: dict) -> dict:
    p = f"specimens.{name}"
    k = KINDS[kind]
    t.check_keys(raw, p, set(k.specimen_keys) | set(SPECIMEN_COMMON_KEYS))
    s: dict = {}
    for key in ("description", "note"):
        if key in raw:
            s[key] = t.string(raw[key], f"{p}.{key}")
    if "loading" in raw:
        s["loading"] = _parse_loading(t, t.table(raw, "loading", p), f"{p}.loading", partial=True)
    s.update(k.parse_specimen(t, raw, p))
    return s


# --------------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------------

LOADING_KEYS = {"control", "rate", "strain_rate", "method", "machine", "self_weight",
                "support_roller_diameter", "load_roller_diameter", "bearing_width", "stress_state",
                "contact", "description", "note"}


def _parse_loading(t: _Toml, raw: dict, p: str, partial=False) -> dict:
    t.check_keys(raw, p, LOADING_KEYS, required=() if partial else ("control",))
    out: dict = {}
    for k in ("method", "machine", "description", "note"):
        if k in raw:
            out[k] = t.string(raw[k], f"{p}.{k}")
    if "control" in raw:
        out["control"] = t.string(raw["control"], f"{p}.control", choices=CONTROLS)
    if "rate" in raw:
        control = out.get("control")
        if control is None:
            raise t.error(f"{p}.rate", "needs a control in the same table (the rate's unit depends on it)")
        dim = CONTROLS[control]
        if dim is None:
            raise t.error(f"{p}.rate", f"cannot be given with control = \"{control}\"", value=raw["rate"])
        out["rate"] = t.quantity(raw["rate"], f"{p}.rate", dim)
        if out["rate"] <= 0:
            raise t.error(f"{p}.rate", f"= {out['rate']:g} {SI_UNIT[dim]} must be > 0", value=out["rate"])
    for k, dim in (("strain_rate", "strain_rate"), ("support_roller_diameter", "length"),
                   ("load_roller_diameter", "length"), ("bearing_width", "length")):
        if k in raw:
            out[k] = t.positive(raw, k, p, dimension=dim)
    if "self_weight" in raw:
        out["self_weight"] = t.string(raw["self_weight"], f"{p}.self_weight", choices=SELF_WEIGHT)
    if "stress_state" in raw:
        out["stress_state"] = t.string(raw["stress_state"], f"{p}.stress_state",
                                       choices=("compression", "tension"))
    if "contact" in raw:
        contacts = []
        if not isinstance(raw["contact"], list):
            raise t.error(f"{p}.contact", "must be an array of tables [[loading.contact]]", value=raw["contact"])
        for i, c in enumerate(raw["contact"]):
            cp = f"{p}.contact[{i}]"
            if not isinstance(c, dict):
                raise t.error(cp, "must be a table", value=c)
            t.check_keys(c, cp, {"edge", "from", "to", "motion", "direction", "note"},
                         required=("edge", "from", "to", "motion"))
            e = {"edge": t.string(c["edge"], f"{cp}.edge", choices=EDGES),
                 "from": t.quantity(c["from"], f"{cp}.from", "length"),
                 "to": t.quantity(c["to"], f"{cp}.to", "length"),
                 "motion": t.string(c["motion"], f"{cp}.motion", choices=MOTIONS)}
            if e["to"] <= e["from"]:
                raise t.error(f"{cp}.to", f"= {e['to']:g} m must exceed from = {e['from']:g} m", value=e["to"])
            if "direction" in c:
                d = c["direction"]
                if (not isinstance(d, list) or len(d) != 2
                        or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in d)
                        or math.hypot(*d) == 0):
                    raise t.error(f"{cp}.direction", f"= {d!r} must be a non-zero vector [dx, dy]", value=d)
                e["direction"] = (float(d[0]), float(d[1]))
            elif e["motion"] != "fixed":
                raise t.error(f"{cp}.direction", f"is required for motion = \"{e['motion']}\"")
            if "note" in c:
                e["note"] = t.string(c["note"], f"{cp}.note")
            contacts.append(e)
        out["contact"] = contacts
    return out


def _check_loading_geometry(t: _Toml, kind: str, loading: dict, specimen: dict, p: str, sname: str):
    k = KINDS[kind]
    k.check_loading(t, loading, specimen, p, sname)
    for i, c in enumerate(loading.get("contact", [])):
        extent = k.contact_edge_length(specimen, c["edge"])
        if extent is None:
            continue
        if c["from"] < -1e-12 or c["to"] > extent * (1 + 1e-9):
            raise t.error(f"{p}.contact[{i}]", f"from {c['from']:g} m to {c['to']:g} m runs off the "
                          f"{c['edge']} edge (length {extent:g} m) of specimen {sname}", value=(c["from"], c["to"]))


# --------------------------------------------------------------------------------------------------
# Materials
# --------------------------------------------------------------------------------------------------

def _parse_material(t: _Toml, name: str, raw: dict) -> tuple[str, dict[str, Property]]:
    p = f"materials.{name}"
    t.check_keys(raw, p, set(PROPERTIES) | {"name", "description", "note"})
    label = t.string(raw["name"], f"{p}.name") if "name" in raw else name
    props: dict[str, Property] = {}
    for key, val in raw.items():
        if key in ("name", "description", "note"):
            if key != "name":
                t.string(val, f"{p}.{key}")
            continue
        kp = f"{p}.{key}"
        dim, lo, lo_inc, hi, hi_inc = PROPERTIES[key]
        if not isinstance(val, dict):
            raise t.error(kp, f"= {val!r}: a property is a table {{ value = ..., status = \"known\" | \"fit\" }}"
                          " (the status must be stated)", value=val)
        t.check_keys(val, kp, PROPERTY_KEYS, required=("status",))
        status = t.string(val["status"], f"{kp}.status", choices=STATUSES)
        unit_factor_ = 1.0
        if "unit" in val:
            u = t.string(val["unit"], f"{kp}.unit")
            f = unit_factor(u, dim)
            if f is None:
                raise t.error(f"{kp}.unit", f"= \"{u}\" is not a unit of {dim}: allowed: "
                              f"{', '.join(allowed_units(dim))}", value=u)
            unit_factor_ = f

        def num(k):
            return to_si(t._number(val[k], f"{kp}.{k}"), unit_factor_)

        def in_range(v, k):
            ok = (v > lo or (lo_inc and v == lo)) and (v < hi or (hi_inc and v == hi))
            if not ok:
                rng = f"{'[' if lo_inc else '('}{lo:g}, {hi:g}{']' if hi_inc else ')'}"
                u = "" if dim == "dimensionless" else f" {SI_UNIT[dim]}"
                raise t.error(f"{kp}.{k}", f"= {v:g}{u} is outside the physical range {rng}", value=v)

        value = None
        if "value" in val:
            value = num("value")
            in_range(value, "value")
        elif status == "known":
            raise t.error(f"{kp}.value", "is required for status = \"known\"")
        prop = Property(name=key, status=status, value=value)
        if "sd" in val:
            prop.sd = num("sd")
            if prop.sd < 0:
                raise t.error(f"{kp}.sd", f"= {prop.sd:g} must be ≥ 0", value=prop.sd)
        if "n" in val:
            n = val["n"]
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise t.error(f"{kp}.n", f"= {n!r} must be an integer ≥ 1", value=n)
            prop.n = n
        if "bounds" in val:
            b = val["bounds"]
            if not isinstance(b, list) or len(b) != 2:
                raise t.error(f"{kp}.bounds", f"= {b!r} must be [lower, upper]", value=b)
            b0 = to_si(t._number(b[0], f"{kp}.bounds[0]"), unit_factor_)
            b1 = to_si(t._number(b[1], f"{kp}.bounds[1]"), unit_factor_)
            if not b0 < b1:
                raise t.error(f"{kp}.bounds", f"= [{b0:g}, {b1:g}]: lower must be below upper", value=b)
            in_range(b0, "bounds")
            in_range(b1, "bounds")
            if status == "known":
                raise t.error(f"{kp}.bounds", "are only meaningful for status = \"fit\"", value=b)
            if value is not None and not b0 <= value <= b1:
                raise t.error(f"{kp}.value", f"= {value:g} lies outside its bounds [{b0:g}, {b1:g}]", value=value)
            prop.bounds = (b0, b1)
        for k in ("source", "note"):
            if k in val:
                setattr(prop, k, t.string(val[k], f"{kp}.{k}"))
        props[key] = prop
    return label, props


# --------------------------------------------------------------------------------------------------
# CSV files
# --------------------------------------------------------------------------------------------------

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[(.*)\])?\s*$")


def _parse_column_name(name: str):
    """(quantity, stat) of a numeric column name, or (None, None) when it is not in the vocabulary."""
    if name in QUANTITIES:
        return name, None
    for st in STATS:
        if name.endswith("_" + st) and name[: -len(st) - 1] in QUANTITIES:
            return name[: -len(st) - 1], st
    if name.endswith(PEAK_SUFFIX) and name[: -len(PEAK_SUFFIX)] in QUANTITIES:
        return name[: -len(PEAK_SUFFIX)], None
    if name.startswith("peak_") and name[5:] in QUANTITIES:
        return name[5:], None
    return None, None


def _csv_fields(rel: str, line: str, lineno: int) -> list[str]:
    """The fields of one CSV line; the csv module's own errors (a field over its 131,072-character
    limit, a stray quote) as a DatasetError."""
    try:
        return next(csv.reader([line]))
    except csv.Error as e:
        raise DatasetError(rel, f"line {lineno}", f"cannot be read as CSV: {e}", line=lineno) from None


def _read_csv(path: str, rel: str) -> tuple[dict[str, Column], int, list[int]]:
    """The columns (numbers in SI), the header's line number and the line number of every data row."""
    if not os.path.isfile(path):
        raise DatasetError(rel, "", "the file does not exist")
    with open(path, "rb") as fh:
        blob = fh.read()
    try:
        text = blob.decode("utf-8")
    except UnicodeDecodeError as e:
        line = blob[:e.start].count(b"\n") + 1
        raise DatasetError(rel, "", f"is not UTF-8 text: byte 0x{blob[e.start]:02x} cannot be decoded "
                           "(save the file as UTF-8)", value=f"0x{blob[e.start]:02x}", line=line) from None
    if "\0" in text:
        line = text[:text.index("\0")].count("\n") + 1
        raise DatasetError(rel, "", "contains a NUL byte: not a text file", line=line)
    raw_lines = text.splitlines()
    lines = [(i + 1, ln) for i, ln in enumerate(raw_lines) if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise DatasetError(rel, "", "the file is empty (no header line)")
    header_line, header = lines[0]
    if ";" in header and "," not in header:
        raise DatasetError(rel, "header", "columns must be separated by commas, not semicolons", line=header_line)
    names = _csv_fields(rel, header, header_line)
    cols = []
    seen = set()
    for j, h in enumerate(names):
        m = _HEADER.match(h)
        if not m:
            raise DatasetError(rel, f"column {j + 1}", f"header \"{h.strip()}\" is not of the form "
                               "'name [unit]' (numbers) or 'name' (text)", value=h, line=header_line)
        cname, unit = m.group(1), m.group(2)
        if cname in seen:
            raise DatasetError(rel, f"column {cname}", "appears twice in the header", value=cname, line=header_line)
        seen.add(cname)
        q, st = _parse_column_name(cname)
        if unit is None:
            if q is not None:
                raise DatasetError(rel, f"column {cname}", f"has no unit: write '{cname} "
                                   f"[{SI_UNIT[QUANTITIES[q]]}]' (allowed: {', '.join(allowed_units(QUANTITIES[q]))})",
                                   value=cname, line=header_line)
            cols.append((cname, None, None, None, 1.0))
            continue
        if q is None:
            raise DatasetError(rel, f"column {cname}", f"is not a known quantity: "
                               f"{_suggest(cname, QUANTITIES)} (optionally with _mean, _min, _max, _sd, "
                               f"_at_peak, or peak_ before it)", value=cname, line=header_line)
        dim = QUANTITIES[q]
        if unit.strip() == "":
            raise DatasetError(rel, f"column {cname}", "has an empty unit []: write [-] for a dimensionless "
                               "quantity", value=unit, line=header_line)
        f = unit_factor(unit, dim)
        if f is None:
            other = unit_dimension(unit)
            why = f"is a unit of {other}" if other else "is not a known unit"
            raise DatasetError(rel, f"column {cname}", f"unit [{unit}] {why}; {q} is a {dim}: allowed: "
                               f"{', '.join(allowed_units(dim))}", value=unit, line=header_line)
        cols.append((cname, q, st, unit.strip(), f))
    data = [[] for _ in cols]
    row_lines = [lineno for lineno, _ in lines[1:]]
    for lineno, ln in lines[1:]:
        fields = _csv_fields(rel, ln, lineno)
        if len(fields) != len(cols):
            raise DatasetError(rel, f"line {lineno}", f"has {len(fields)} fields, the header has {len(cols)}",
                               value=ln, line=lineno)
        for j, (cname, q, st, unit, f) in enumerate(cols):
            v = fields[j].strip()
            if q is None:
                data[j].append(v)
                continue
            if v == "":
                data[j].append(math.nan)
                continue
            try:
                x = float(v)
            except ValueError:
                raise DatasetError(rel, f"column {cname}", f"value \"{v}\" is not a number", value=v,
                                   line=lineno) from None
            if not math.isfinite(x):
                raise DatasetError(rel, f"column {cname}", f"value \"{v}\" is not finite (write an empty "
                                   "field for a missing value)", value=v, line=lineno)
            data[j].append(to_si(x, f))
    if not data[0]:
        raise DatasetError(rel, "", "has a header but no data rows")
    out = {}
    for (cname, q, st, unit, f), vals in zip(cols, data):
        out[cname] = Column(cname, q, st, unit, f, vals if q is None else np.asarray(vals, dtype=float))
    return out, header_line, row_lines


def _is_number(v: str) -> bool:
    try:
        float(v)
    except ValueError:
        return False
    return True


# --------------------------------------------------------------------------------------------------
# Data entries
# --------------------------------------------------------------------------------------------------

DATA_KEYS = {"file", "type", "specimen", "material", "material_column", "x", "y", "group", "description"}


def _parse_data(t: _Toml, root: str, kind: str, name: str, raw: dict, specimens: dict, materials: dict,
                warnings: list) -> Data:
    p = f"data.{name}"
    t.check_keys(raw, p, DATA_KEYS, required=("file", "type"))
    dtype = t.string(raw["type"], f"{p}.type", choices=DATA_TYPES)
    rel = t.string(raw["file"], f"{p}.file")
    if os.path.isabs(rel) or ".." in rel.replace("\\", "/").split("/"):
        raise t.error(f"{p}.file", f"= \"{rel}\" must be a path inside the dataset folder", value=rel)
    if not rel.endswith(".csv"):
        raise t.error(f"{p}.file", f"= \"{rel}\" must be a .csv file", value=rel)
    full = os.path.join(root, rel)
    if not os.path.isfile(full):
        raise t.error(f"{p}.file", f"= \"{rel}\": the file does not exist in the dataset folder", value=rel)

    def ref(key, table, what):
        if key in raw:
            v = t.string(raw[key], f"{p}.{key}")
            if v not in table:
                raise t.error(f"{p}.{key}", f"= \"{v}\" is not a {what}: {_suggest(v, table)}", value=v)
            return v
        if len(table) == 1:
            return next(iter(table))
        return None

    specimen = ref("specimen", specimens, "specimen")
    if specimen is None:
        raise t.error(f"{p}.specimen", f"is required: the dataset has {len(specimens)} specimens "
                      f"({', '.join(sorted(specimens))})")
    material_column = None
    if "material_column" in raw:
        if "material" in raw:
            raise t.error(f"{p}.material_column", "and material are exclusive: give one", value=raw["material_column"])
        material_column = t.string(raw["material_column"], f"{p}.material_column")
        material = None
    else:
        material = ref("material", materials, "material")
        if material is None:
            raise t.error(f"{p}.material", f"is required: the dataset has {len(materials)} materials "
                          f"({', '.join(sorted(materials))}); give material or material_column")
    group = t.string(raw["group"], f"{p}.group", identifier=True) if "group" in raw else None
    desc = t.string(raw["description"], f"{p}.description") if "description" in raw else ""

    cols, header_line, row_lines = _read_csv(full, rel)
    nrows = len(next(iter(cols.values())).values)
    for c in cols.values():
        if c.quantity is None and c.values and all(_is_number(v) for v in c.values if v != ""):
            if any(v != "" for v in c.values):
                warnings.append(f"{rel}: column {c.name} has only numbers but no [unit]: it is read as text")
    common = dict(name=name, type=dtype, file=rel, specimen=specimen, material=material,
                  material_column=material_column, group=group, description=desc, columns=cols)

    if material_column is not None:
        c = cols.get(material_column)
        if c is None:
            raise DatasetError(rel, f"column {material_column}", f"is named by {p}.material_column but is "
                               f"not in the file (columns: {', '.join(cols)})", value=material_column,
                               line=header_line)
        if c.quantity is not None:
            raise DatasetError(rel, f"column {material_column}", "must be a text column (no unit)",
                               line=header_line)
        for i, v in enumerate(c.values):
            if v not in materials:
                raise DatasetError(rel, f"column {material_column}", f"\"{v}\" is not a material "
                                   f"of experiment.toml: {_suggest(v, materials)}", value=v, line=row_lines[i])

    def need(col, why):
        if col not in cols:
            raise DatasetError(rel, f"column {col}", f"is missing ({why}); the file has: {', '.join(cols)}",
                               value=col, line=header_line)
        if cols[col].quantity is None:
            raise DatasetError(rel, f"column {col}", "must be numeric (a header 'name [unit]')", value=col,
                               line=header_line)
        return cols[col].values

    spec = KINDS[kind]
    if dtype == "curve":
        for k in ("x", "y"):
            if k not in raw:
                raise t.error(f"{p}.{k}", "is required for a curve (the quantity on that axis)")
        xq = t.string(raw["x"], f"{p}.x", choices=spec.x_quantities)
        yq = t.string(raw["y"], f"{p}.y", choices=spec.y_quantities)
        x = need(xq, f"{p}.x = \"{xq}\"")
        ys = [n for n in (yq, f"{yq}_mean", f"{yq}_min", f"{yq}_max") if n in cols]
        if not ys:
            raise DatasetError(rel, f"column {yq}", f"is missing ({p}.y = \"{yq}\"): give {yq}, {yq}_mean, "
                               f"or an envelope {yq}_min / {yq}_max; the file has: {', '.join(cols)}", value=yq,
                               line=header_line)
        if yq in cols and f"{yq}_mean" in cols:
            raise DatasetError(rel, f"column {yq}_mean", f"and {yq} are both given: a curve has one central "
                               "column", value=yq, line=header_line)
        if f"{yq}_sd" in cols and yq not in cols and f"{yq}_mean" not in cols:
            raise DatasetError(rel, f"column {yq}_sd", f"needs a central column {yq} or {yq}_mean", value=yq,
                               line=header_line)
        for n in ys + [f"{yq}_sd"]:
            if n in cols:
                need(n, "")
        if nrows < 2:
            raise DatasetError(rel, "", f"a curve needs at least 2 points, the file has {nrows}", value=nrows)
        for n in [xq] + ys:
            bad = np.where(np.isnan(cols[n].values))[0]
            if bad.size:
                raise DatasetError(rel, f"column {n}", "is empty: a curve may not have missing values",
                                   value="", line=row_lines[bad[0]])
        if f"{yq}_min" in cols and f"{yq}_max" in cols:
            lo, hi = cols[f"{yq}_min"].values, cols[f"{yq}_max"].values
            bad = np.where(lo > hi)[0]
            if bad.size:
                i = bad[0]
                u = _si(yq)
                raise DatasetError(rel, f"column {yq}_min", f"{yq}_min = {lo[i]:g} {u} exceeds "
                                   f"{yq}_max = {hi[i]:g} {u}", value=lo[i], line=row_lines[i])
            central = cols.get(yq) or cols.get(f"{yq}_mean")
            if central is not None:
                out = np.sum((central.values < lo - 1e-12 * np.abs(hi)) | (central.values > hi + 1e-12 * np.abs(hi)))
                if out:
                    warnings.append(f"{rel}: the central column lies outside the min/max band at {out} rows")
        if f"{yq}_sd" in cols and np.nanmin(cols[f"{yq}_sd"].values) < 0:
            i = int(np.nanargmin(cols[f"{yq}_sd"].values))
            raise DatasetError(rel, f"column {yq}_sd", "has a negative standard deviation",
                               value=cols[f"{yq}_sd"].values[i], line=row_lines[i])
        curve = Curve(**common, x_quantity=xq, y_quantity=yq)
        if not curve.x_monotonic:
            back = int(np.sum(np.diff(x) < 0))
            warnings.append(f"{rel}: {xq} decreases at {back} of {nrows - 1} steps (points are kept in "
                            "recorded order)")
        yr = curve.y_reference
        if np.mean(yr < 0) > 0.5:
            warnings.append(f"{rel}: most {yq} values are negative; the format's sign convention is "
                            "positive in the sense of loading")
        return curve

    if dtype == "path":
        for k in ("x", "y"):
            if k in raw and raw[k] != k:
                raise t.error(f"{p}.{k}", f"= {raw[k]!r}: a path's columns are always named x and y", value=raw[k])
        px = need("x", "a path needs x and y columns")
        py = need("y", "a path needs x and y columns")
        if nrows < 2:
            raise DatasetError(rel, "", f"a path needs at least 2 points, the file has {nrows}", value=nrows)
        for n, v in (("x", px), ("y", py)):
            bad = np.where(np.isnan(v))[0]
            if bad.size:
                raise DatasetError(rel, f"column {n}", "is empty: a path may not have missing points",
                                   value="", line=row_lines[bad[0]])
        path = Path(**common)
        spec.check_path(rel, px, py, specimens[specimen], specimen, row_lines)
        return path

    # table
    for k in ("x", "y"):
        if k in raw:
            raise t.error(f"{p}.{k}", "is only for curves and paths", value=raw[k])
    for col in spec.table_columns:
        v = need(col, f"every table of a {kind} dataset needs it")
        if np.all(np.isnan(v)):
            raise DatasetError(rel, f"column {col}", "has no values", value=col, line=header_line)
    return Table(**common)


# --------------------------------------------------------------------------------------------------
# Split
# --------------------------------------------------------------------------------------------------

def envelope_pair(members) -> tuple | None:
    """(lower, upper) when a group is a band given as two files (one curve with only `_min`, one with only `_max`,
    neither with a central column), else None."""
    cs = [m for m in members if isinstance(m, Curve)]
    lo = [c for c in cs if c.y is None and c.y_min is not None and c.y_max is None]
    hi = [c for c in cs if c.y is None and c.y_max is not None and c.y_min is None]
    return (lo[0], hi[0]) if len(lo) == 1 and len(hi) == 1 and len(members) == 2 else None


def group_reference(lower: Curve, upper: Curve) -> tuple[np.ndarray, np.ndarray]:
    """The mid-band of a band given as two files: the abscissae of both within their common range (sorted), and
    the mean of the two envelopes interpolated there (the loop's observation of the group, observe.py)."""
    xa, xb = max(lower.x.min(), upper.x.min()), min(lower.x.max(), upper.x.max())
    x = np.sort(np.concatenate([c.x[(c.x >= xa) & (c.x <= xb)] for c in (lower, upper)]), kind="stable")

    def at(c, y):
        o = np.argsort(c.x, kind="stable")
        return np.interp(x, c.x[o], y[o])
    return x, 0.5 * (at(lower, lower.y_min) + at(upper, upper.y_max))


def _peak_row(d: Curve, data: dict[str, Data]) -> int:
    """The row of d at the peak that splits pre_peak from post_peak: the peak of its reference (Curve.y_reference);
    for a member of a band given as two grouped files, the row nearest the abscissa of the group's mid-band peak,
    so that both members split where the loop's reference peaks (one rule for a band in one file or in two)."""
    if d.group:
        pair = envelope_pair([m for m in data.values() if m.group == d.group])
        if pair is not None:
            x, mid = group_reference(*pair)
            return int(np.argmin(np.abs(d.x - x[int(np.argmax(mid))])))
    return d.peak_index


def _parse_selection(t: _Toml, raw, key: str, data: dict[str, Data]) -> Selection:
    if not isinstance(raw, dict):
        raise t.error(key, f"= {raw!r} must be a table {{ data = \"name\", ... }}", value=raw)
    t.check_keys(raw, key, {"data", "part", "where"}, required=("data",))
    name = t.string(raw["data"], f"{key}.data")
    if name not in data:
        raise t.error(f"{key}.data", f"= \"{name}\" is not a data entry of this dataset: "
                      f"{_suggest(name, data)}", value=name)
    d = data[name]
    part = t.string(raw.get("part", "all"), f"{key}.part", choices=PARTS)
    mask = np.ones(d.rows, dtype=bool)
    if part != "all":
        if not isinstance(d, Curve):
            raise t.error(f"{key}.part", f"= \"{part}\" only applies to a curve; {name} is a {d.type}", value=part)
        k = _peak_row(d, data)
        idx = np.arange(d.rows)
        mask = idx <= k if part == "pre_peak" else idx > k
    where = {}
    if "where" in raw:
        w = raw["where"]
        if not isinstance(w, dict) or not w:
            raise t.error(f"{key}.where", f"= {w!r} must be a non-empty table {{ column = value or [min, max] }}",
                          value=w)
        for col, cond in w.items():
            ck = f"{key}.where.{col}"
            if col not in d.columns:
                raise t.error(ck, f"names no column of {d.file} (columns: {', '.join(d.columns)})", value=col)
            c = d.columns[col]
            if isinstance(cond, str):
                if c.quantity is not None:
                    raise t.error(ck, f"= \"{cond}\": {col} is numeric, give a range [min, max] in SI units",
                                  value=cond)
                mask &= np.array([v == cond for v in c.values])
            elif isinstance(cond, list) and len(cond) == 2:
                if c.quantity is None:
                    raise t.error(ck, f"= {cond!r}: {col} is a text column, give a string", value=cond)
                lo, hi = (t.bound(cond[0], f"{ck}[0]"), t.bound(cond[1], f"{ck}[1]"))
                if not lo < hi:
                    raise t.error(ck, f"= {cond!r}: min must be below max", value=cond)
                v = c.values
                mask &= (v >= lo) & (v <= hi)
            else:
                raise t.error(ck, f"= {cond!r} must be a string or [min, max]", value=cond)
            where[col] = cond
    if not mask.any():
        raise t.error(key, f"selects no rows of {name} ({d.file})", value=raw)
    return Selection(data=name, part=part, where=where, mask=mask)


def _parse_split(t: _Toml, raw: dict, data: dict[str, Data], warnings: list) -> Split:
    p = "split"
    t.check_keys(raw, p, {"calibration", "held_out", "note"}, required=("calibration", "held_out"))
    out = {}
    for part in ("calibration", "held_out"):
        v = raw[part]
        if not isinstance(v, list):
            raise t.error(f"{p}.{part}", f"= {v!r} must be an array of selections", value=v)
        out[part] = [_parse_selection(t, s, f"{p}.{part}[{i}]", data) for i, s in enumerate(v)]
    if not out["calibration"]:
        raise t.error(f"{p}.calibration", "is empty: at least one part of the data must be for calibration")
    if not out["held_out"]:
        warnings.append("split.held_out is empty: the loop can report only the error on the calibration data")
    # no row may be both calibration and held out
    for cal in out["calibration"]:
        for i, ho in enumerate(out["held_out"]):
            if cal.data == ho.data and np.any(cal.mask & ho.mask):
                n = int(np.sum(cal.mask & ho.mask))
                raise t.error(f"{p}.held_out[{i}]", f"overlaps the calibration data: {n} rows of {cal.data} "
                              "are in both", value=ho.data)
    used = {s.data for s in out["calibration"] + out["held_out"]}
    for name in data:
        if name not in used:
            warnings.append(f"data.{name} is neither calibration nor held out")
    note = t.string(raw["note"], f"{p}.note") if "note" in raw else ""
    return Split(calibration=out["calibration"], held_out=out["held_out"], note=note)


# --------------------------------------------------------------------------------------------------
# Entry point
# --------------------------------------------------------------------------------------------------

TOP_KEYS = {"dataset", "specimens", "materials", "loading", "data", "split"}
DATASET_KEYS = {"format", "name", "kind", "title", "description", "references"}


def load_dataset(path: str) -> Dataset:
    """Read and check a dataset folder; raise DatasetError naming the file, key/column and value."""
    path = os.path.normpath(path)
    if not os.path.isdir(path):
        raise DatasetError(path, "", "is not a directory")
    exp_path = os.path.join(path, EXPERIMENT_FILE)
    if not os.path.isfile(exp_path):
        raise DatasetError(EXPERIMENT_FILE, "", f"is missing from {path}")
    with open(exp_path, "rb") as fh:
        blob = fh.read()
    try:
        text = blob.decode("utf-8")
        doc = tomllib.loads(text)
    except UnicodeDecodeError as e:
        raise DatasetError(EXPERIMENT_FILE, "", f"is not UTF-8 text ({e})") from None
    except tomllib.TOMLDecodeError as e:
        raise DatasetError(EXPERIMENT_FILE, "", f"is not valid TOML: {e}") from None
    except RecursionError:
        # tomllib descends one Python call per level of an array or inline table.
        raise DatasetError(EXPERIMENT_FILE, "", "is nested too deeply to read (arrays or inline tables "
                           "within each other, hundreds of levels)") from None
    t = _Toml(EXPERIMENT_FILE, text)
    warnings: list[str] = []

    t.check_keys(doc, "", TOP_KEYS, required=("dataset", "specimens", "materials", "loading", "data", "split"))
    ds = t.table(doc, "dataset", "")
    t.check_keys(ds, "dataset", DATASET_KEYS, required=("format", "name", "kind", "title"))
    fmt = ds["format"]
    if isinstance(fmt, bool) or not isinstance(fmt, int) or fmt != FORMAT_VERSION:
        raise t.error("dataset.format", f"= {fmt!r}: this loader reads format {FORMAT_VERSION}", value=fmt)
    name = t.string(ds["name"], "dataset.name", identifier=True)
    if name != os.path.basename(path):
        warnings.append(f"dataset.name = \"{name}\" differs from the folder name {os.path.basename(path)}")
    kind = t.string(ds["kind"], "dataset.kind", choices=KINDS)
    title = t.string(ds["title"], "dataset.title")
    description = t.string(ds["description"], "dataset.description") if "description" in ds else ""
    refs = ds.get("references", [])
    if not isinstance(refs, list) or not all(isinstance(r, str) for r in refs):
        raise t.error("dataset.references", "must be an array of strings", value=refs)

    specimens_raw = t.table(doc, "specimens", "")
    if not specimens_raw:
        raise t.error("specimens", "is empty: give at least one [specimens.NAME]")
    specimens = {}
    for sname, sraw in specimens_raw.items():
        t.string(sname, f"specimens.{sname}", identifier=True)
        if not isinstance(sraw, dict):
            raise t.error(f"specimens.{sname}", "must be a table [specimens.NAME]", value=sraw)
        specimens[sname] = _parse_specimen(t, kind, sname, sraw)

    materials_raw = t.table(doc, "materials", "")
    if not materials_raw:
        raise t.error("materials", "is empty: give at least one [materials.NAME]")
    materials, material_names = {}, {}
    for mname, mraw in materials_raw.items():
        t.string(mname, f"materials.{mname}", identifier=True)
        if not isinstance(mraw, dict):
            raise t.error(f"materials.{mname}", "must be a table [materials.NAME]", value=mraw)
        material_names[mname], materials[mname] = _parse_material(t, mname, mraw)

    loading = _parse_loading(t, t.table(doc, "loading", ""), "loading")
    for sname, s in specimens.items():
        merged = dict(loading)
        merged.update(s.get("loading", {}))
        where = f"specimens.{sname}.loading" if "loading" in s else "loading"
        _check_loading_geometry(t, kind, merged, s, where, sname)

    data_raw = t.table(doc, "data", "")
    if not data_raw:
        raise t.error("data", "is empty: give at least one [data.NAME]")
    data = {}
    for dname, draw in data_raw.items():
        t.string(dname, f"data.{dname}", identifier=True)
        if not isinstance(draw, dict):
            raise t.error(f"data.{dname}", "must be a table [data.NAME]", value=draw)
        data[dname] = _parse_data(t, path, kind, dname, draw, specimens, materials, warnings)
    need = KINDS[kind].needs
    path_only = need == "curve" and getattr(KINDS[kind], "reads_paths", False) and any(
        d.type == "path" for d in data.values())      # a path-only record (FORMAT.md §3.2)
    if not any(d.type == need for d in data.values()) and not path_only:
        also = " or, a path-only record, a path (type = \"path\")" if getattr(KINDS[kind], "reads_paths", False) else ""
        raise t.error("data", f"a {kind} dataset needs at least one {need} (type = \"{need}\"){also}")
    groups: dict[str, list[Data]] = {}
    for d in data.values():
        if d.group:
            groups.setdefault(d.group, []).append(d)
    for g, members in groups.items():
        first = members[0]
        for m in members[1:]:
            if m.type != first.type or m.specimen != first.specimen or (
                    isinstance(m, Curve) and (m.x_quantity, m.y_quantity) != (first.x_quantity, first.y_quantity)):
                raise t.error(f"data.{m.name}.group", f"= \"{g}\": members of a group must share type, specimen "
                              f"and axes, but {m.name} differs from {first.name}", value=g)

    split = _parse_split(t, t.table(doc, "split", ""), data, warnings)

    prov_path = os.path.join(path, PROVENANCE_FILE)
    if not os.path.isfile(prov_path):
        raise DatasetError(PROVENANCE_FILE, "", f"is missing from {path}: every dataset states where its data "
                           "came from")
    with open(prov_path, "rb") as fh:
        blob = fh.read()
    try:
        provenance = blob.decode("utf-8")
    except UnicodeDecodeError as e:
        raise DatasetError(PROVENANCE_FILE, "", f"is not UTF-8 text: byte 0x{blob[e.start]:02x} cannot be "
                           "decoded (save the file as UTF-8)", line=blob[:e.start].count(b"\n") + 1) from None
    if len(provenance.strip()) < 20:
        raise DatasetError(PROVENANCE_FILE, "", "is (nearly) empty: cite the original paper(s) and the source "
                           "of the files")

    return Dataset(path=path, name=name, kind=kind, title=title, description=description, references=refs,
                   specimens=specimens, materials=materials, material_names=material_names, loading=loading,
                   data=data, split=split, provenance=provenance, warnings=warnings)


# --------------------------------------------------------------------------------------------------
# Summary (CLI)
# --------------------------------------------------------------------------------------------------

def _g(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, tuple):
        return "(" + ", ".join(_g(x) for x in v) + ")"
    return str(v)


def _si(q: str) -> str:
    return SI_UNIT[QUANTITIES[q]]


def for_material(ds: Dataset, material: str) -> Dataset:
    """The part of a dataset measured on one material (e.g. the high-strength series of a dataset that tested a
    normal- and a high-strength concrete alike): its data entries of that material, the specimens they were measured
    on, the split's selections of those entries, and that material alone. Data entries with a `material_column`
    (a material per row: tables) are left out. Raises DatasetError when the material has no calibration data."""
    import dataclasses
    if material not in ds.materials:
        raise DatasetError(EXPERIMENT_FILE, "materials", f"has no material \"{material}\"", value=material)
    data = {n: d for n, d in ds.data.items() if d.material == material}
    if not any(s.data in data for s in ds.split.calibration):
        raise DatasetError(EXPERIMENT_FILE, "split.calibration",
                           f"selects no data of material {material}: each material of a dataset is fitted on its own "
                           "calibration data", value=material)
    split = dataclasses.replace(ds.split, calibration=[s for s in ds.split.calibration if s.data in data],
                                held_out=[s for s in ds.split.held_out if s.data in data])
    specimens = {n: v for n, v in ds.specimens.items() if any(d.specimen == n for d in data.values())}
    return dataclasses.replace(ds, name=f"{ds.name}/{material}", specimens=specimens,
                               materials={material: ds.materials[material]},
                               material_names={material: ds.material_names.get(material, material)},
                               data=data, split=split, warnings=list(ds.warnings))


def summary(ds: Dataset) -> str:
    out = [f"dataset   {ds.name}  ({ds.kind})", f"title     {ds.title}", f"folder    {ds.path}"]
    out.append("specimens:")
    for n, s in ds.specimens.items():
        items = []
        for k, v in s.items():
            if k in ("description", "note", "loading"):
                continue
            if k == "holes":
                items += [f"hole r={_g(h['radius'])} m at {_g(h['center'])} m" for h in v]
            elif k == "notches":
                items += [f"notch {_g(h['from'])} -> {_g(h['to'])} m" for h in v]
            elif isinstance(v, str):
                items.append(f"{k} {v}")
            else:
                items.append(f"{k} {_g(v)} {'rad' if k.endswith('angle') else 'm'}")
        out.append(f"  {n}: " + ", ".join(items))
        if "loading" in s:
            out.append("    loading (own): " + ", ".join(f"{k} {_g(v)}" for k, v in s["loading"].items()
                                                          if k not in ("description", "note", "contact")))
    out.append("materials:")
    for n, props in ds.materials.items():
        label = ds.material_names[n]
        items = [f"{p.name} {'?' if p.value is None else _g(p.value) + ' ' + SI_UNIT[PROPERTIES[p.name][0]]}"
                 f" ({p.status})" for p in props.values()]
        out.append(f"  {n}{'' if label == n else ' [' + label + ']'}: " + (", ".join(items) or "no properties"))
    out.append("loading:  " + ", ".join(f"{k} {_g(v)}" for k, v in ds.loading.items()
                                        if k not in ("description", "note", "contact")))
    for c in ds.loading.get("contact", []):
        out.append(f"  contact {c['edge']} {_g(c['from'])}..{_g(c['to'])} m {c['motion']}"
                   + (f" direction {_g(c['direction'])}" if "direction" in c else ""))
    out.append("data:")
    for n, d in ds.data.items():
        who = f"specimen {d.specimen}, material " + (d.material or f"per row ({d.material_column})")
        if isinstance(d, Curve):
            x, y = d.x, d.y_reference
            k = d.peak_index
            out.append(f"  {n}  curve  {d.file}  {d.rows} points  ({who}{', group ' + d.group if d.group else ''})")
            out.append(f"      {d.x_quantity} {_g(float(x.min()))} .. {_g(float(x.max()))} {_si(d.x_quantity)}"
                       f"{'' if d.x_monotonic else ' (not monotonic)'};  {d.y_quantity} {_g(float(np.min(y)))} .. "
                       f"{_g(float(np.max(y)))} {_si(d.y_quantity)};  band {d.band};  peak {_g(float(y[k]))} "
                       f"{_si(d.y_quantity)} at {d.x_quantity} {_g(float(x[k]))} {_si(d.x_quantity)}")
        elif isinstance(d, Path):
            out.append(f"  {n}  path  {d.file}  {d.rows} points, length {_g(d.length)} m  ({who})")
            out.append(f"      from ({_g(float(d.x[0]))}, {_g(float(d.y[0]))}) to ({_g(float(d.x[-1]))}, "
                       f"{_g(float(d.y[-1]))}) m")
        else:
            out.append(f"  {n}  table  {d.file}  {d.rows} rows  ({who})")
            for cn, c in d.columns.items():
                if c.quantity is None:
                    vals = sorted(set(c.values))
                    shown = ", ".join(vals[:6]) + (", ..." if len(vals) > 6 else "")
                    out.append(f"      {cn}: text, {len(vals)} distinct ({shown})")
                else:
                    v = c.values
                    ok = v[~np.isnan(v)]
                    miss = int(np.isnan(v).sum())
                    rng = f"{_g(float(ok.min()))} .. {_g(float(ok.max()))}" if ok.size else "no values"
                    out.append(f"      {cn}: {rng} {SI_UNIT[QUANTITIES[c.quantity]]}"
                               + (f" ({miss} missing)" if miss else ""))
    out.append("split:")
    for label, sels in (("calibration", ds.split.calibration), ("held out", ds.split.held_out)):
        if not sels:
            out.append(f"  {label:11s}: (none)")
        for s in sels:
            cond = "" if not s.where else " where " + ", ".join(f"{k} = {v!r}" for k, v in s.where.items())
            out.append(f"  {label:11s}: {s.data} ({s.part}{cond}) {s.count} of {ds.data[s.data].rows} rows")
    if ds.split.note:
        out.append(f"  note: {ds.split.note}")
    if ds.warnings:
        out.append("warnings:")
        out += [f"  - {w}" for w in ds.warnings]
    return "\n".join(out)


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        print(f"usage: {argv[0]} DATASET_DIR", file=sys.stderr)
        return 2 if len(argv) != 2 else 0
    try:
        ds = load_dataset(argv[1])
    except DatasetError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(summary(ds))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
