#!/usr/bin/python3
"""Tests of the measured-dataset format and loader (plain asserts).

    /usr/bin/python3 validation/measured/test_datasets.py

Every shared dataset must load with the expected content; deliberately broken copies (made in a temporary
directory) must raise DatasetError naming the file, the key or column, and the value at fault.
Prints "N passed, M failed" and exits non-zero when anything failed.
"""

import os
import shutil
import subprocess
import sys
import tempfile
import traceback

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

from ldemloop.dataset import (Curve, DatasetError, Path, Table, load_dataset, normalise_unit,
                     unit_factor)

KORMELING = os.path.join(HERE, "kormeling_reinhardt_tpb")
GREGOIRE = os.path.join(HERE, "gregoire2013_beams")
RAE = os.path.join(HERE, "rae2021_rock_strength")
RETHORE = os.path.join(HERE, "rethore2018_pmma")

TESTS = []


def test(fn):
    TESTS.append(fn)
    return fn


def close(a, b, rel=1e-3):
    return abs(a - b) <= rel * abs(b)


# --------------------------------------------------------------------------------------------------
# helpers for broken copies
# --------------------------------------------------------------------------------------------------

def replace(folder, name, old, new, count=1):
    p = os.path.join(folder, name)
    with open(p, encoding="utf-8") as fh:
        text = fh.read()
    assert old in text, f"test setup: {old!r} not in {name}"
    with open(p, "w", encoding="utf-8") as fh:
        fh.write(text.replace(old, new, count))


def write(folder, name, text):
    with open(os.path.join(folder, name), "w", encoding="utf-8") as fh:
        fh.write(text)


def expect_error(src, mutate, *needles, file=None):
    """Copy dataset `src`, apply `mutate(folder)`, and check that loading raises a DatasetError whose
    message contains every needle (and, if given, whose .file is `file`)."""
    with tempfile.TemporaryDirectory() as tmp:
        d = os.path.join(tmp, os.path.basename(src))
        shutil.copytree(src, d)
        mutate(d)
        try:
            load_dataset(d)
        except DatasetError as e:
            msg = str(e)
            for n in needles:
                assert n in msg, f"expected {n!r} in the error message: {msg}"
            if file is not None:
                assert e.file == file, f"error names file {e.file!r}, expected {file!r}: {msg}"
            return e
        raise AssertionError(f"no DatasetError for a broken copy of {os.path.basename(src)}")


MINIMAL = {
    "brazilian_disc": ("""
[dataset]
format = 1
name = "disc"
kind = "brazilian_disc"
title = "a made-up Brazilian disc"
[specimens.disc]
diameter = { value = 100, unit = "mm" }
thickness = { value = 50, unit = "mm" }
[materials.rock]
young_modulus = { value = 30, unit = "GPa", status = "known" }
tensile_strength = { status = "fit" }
[loading]
control = "displacement"
rate = { value = 0.1, unit = "mm/min" }
bearing_width = { value = 10, unit = "mm" }
[data.curve]
type = "curve"
file = "curve.csv"
x = "platen_displacement"
y = "load"
[split]
calibration = [{ data = "curve", part = "pre_peak" }]
held_out = [{ data = "curve", part = "post_peak" }]
""", "platen_displacement [mm],load [kN]\n0,0\n0.05,40\n0.1,80\n0.12,60\n0.2,5\n"),
    "wedge_splitting": ("""
[dataset]
format = 1
name = "wst"
kind = "wedge_splitting"
title = "a made-up wedge-splitting test"
[specimens.cube]
width = 0.2
height = 0.2
thickness = 0.1
notch_depth = 0.09
load_line_depth = 0.02
wedge_angle = { value = 15, unit = "deg" }
[materials.concrete]
fracture_energy = { status = "fit" }
[loading]
control = "cmod"
rate = { value = 0.5, unit = "µm/s" }
[data.fh]
type = "curve"
file = "fh.csv"
x = "cmod"
y = "splitting_force"
[split]
calibration = [{ data = "fh", where = { cmod = [0, 2e-4] } }]
held_out = [{ data = "fh", where = { cmod = [2.5e-4, inf] } }]
""", "cmod [mm],splitting_force_mean [kN],splitting_force_sd [kN]\n0,0,0\n0.1,5,0.3\n0.2,4,0.3\n0.3,2,0.2\n"),
    "l_shaped_panel": ("""
[dataset]
format = 1
name = "lpanel"
kind = "l_shaped_panel"
title = "a made-up L-shaped panel"
[specimens.panel]
size = { value = 500, unit = "mm" }
cutout_size = { value = 250, unit = "mm" }
thickness = { value = 100, unit = "mm" }
load_offset = { value = 30, unit = "mm" }
[materials.concrete]
young_modulus = { value = 25.85, unit = "GPa", status = "known" }
[loading]
control = "displacement"
[data.fu]
type = "curve"
file = "fu.csv"
x = "displacement"
y = "load"
[data.path]
type = "path"
file = "path.csv"
[split]
calibration = [{ data = "fu" }]
held_out = [{ data = "path" }]
""", "displacement [mm],load [kN]\n0,0\n0.2,7\n0.5,4\n"),
    "uniaxial_tension": ("""
[dataset]
format = 1
name = "tension"
kind = "uniaxial_tension"
title = "a made-up notched tension prism"
[specimens.prism]
shape = "prism"
width = 0.05
depth = 0.05
length = 0.15
notch_depth = 0.005
[materials.concrete]
tensile_strength = { value = 3, unit = "MPa", status = "fit", bounds = [1, 6] }
[loading]
control = "crack_opening"
rate = { value = 0.08, unit = "um/s" }
[data.sw]
type = "curve"
file = "sw.csv"
x = "crack_opening"
y = "stress"
[split]
calibration = [{ data = "sw" }]
held_out = []
""", "crack_opening [um],stress [MPa]\n0,0\n10,3\n50,1\n100,0.2\n"),
    "uniaxial_compression": ("""
[dataset]
format = 1
name = "ucs"
kind = "uniaxial_compression"
title = "a made-up compression cylinder"
[specimens.cyl]
shape = "cylinder"
diameter = 0.05
length = 0.1
[materials.rock]
compressive_strength = { value = 120, unit = "MPa", status = "known", sd = 5, n = 3 }
[loading]
control = "strain"
rate = 1e-5
[data.ss]
type = "curve"
file = "ss.csv"
x = "strain"
y = "stress"
[split]
calibration = [{ data = "ss" }]
held_out = []
""", "strain [%],stress [MPa]\n0,0\n0.1,40\n0.3,120\n0.35,90\n"),
}


def make_minimal(tmp, kind):
    toml, csv = MINIMAL[kind]
    d = os.path.join(tmp, kind)
    os.makedirs(d)
    write(d, "experiment.toml", toml)
    import re
    for m in re.finditer(r'file = "([^"]+)"', toml):
        name = m.group(1)
        write(d, name, "x [mm],y [mm]\n470,270\n300,250\n250,250\n" if name == "path.csv" else csv)
    write(d, "PROVENANCE.md", "# Provenance\n\nMade up for the tests of the format; not measured data.\n")
    return d


def expect_minimal_error(kind, mutate, *needles, file=None):
    with tempfile.TemporaryDirectory() as tmp:
        d = make_minimal(tmp, kind)
        mutate(d)
        try:
            load_dataset(d)
        except DatasetError as e:
            for n in needles:
                assert n in str(e), f"expected {n!r} in the error message: {e}"
            if file is not None:
                assert e.file == file, f"error names file {e.file!r}, expected {file!r}: {e}"
            return e
        raise AssertionError(f"no DatasetError for a broken minimal {kind}")


# --------------------------------------------------------------------------------------------------
# the shared datasets load, with the expected content in SI units
# --------------------------------------------------------------------------------------------------

@test
def kormeling_loads():
    ds = load_dataset(KORMELING)
    assert ds.kind == "three_point_bending"
    s = ds.specimens["notched_beam"]
    assert close(s["span"], 0.45) and close(s["depth"], 0.1) and close(s["notch_depth"], 0.05)
    lo, hi = ds.data["envelope_lower"], ds.data["envelope_upper"]
    assert isinstance(lo, Curve) and lo.rows == 159 and hi.rows == 170
    assert lo.y is None and lo.y_min is not None and hi.y_max is not None and lo.group == hi.group == "envelope"
    assert close(lo.y_min.max(), 1240.2) and close(hi.y_max.max(), 1567.9), "peaks in N"
    assert np.all(lo.y_min >= 0) and np.all(lo.x >= 0), "signs flipped to positive"
    assert close(lo.x[lo.peak_index], 8.907e-5), "deflection in m"
    assert ds.materials["concrete"]["fracture_energy"].status == "known"
    assert close(ds.materials["concrete"]["young_modulus"].value, 20e9)
    assert ds.materials["concrete"]["young_modulus"].bounds == (10e9, 45e9)
    # pre-peak and post-peak partition each envelope
    cal, ho = ds.split.calibration, ds.split.held_out
    for c, h in zip(cal, ho):
        assert c.data == h.data and not np.any(c.mask & h.mask) and np.all(c.mask | h.mask)
    assert any("decreases" in w for w in ds.warnings)


@test
def gregoire_loads():
    ds = load_dataset(GREGOIRE)
    hn, un = ds.data["hn_load_cmod"], ds.data["un_load_cmod"]
    assert hn.rows <= 2000 and un.rows <= 2000
    assert close(float(hn.y.max()), 978.6) and close(float(un.y.max()), 4649.2)
    assert close(float(hn.x[hn.peak_index]), 1.935e-5, rel=1e-2)
    assert np.all(hn.y_min <= hn.y) and np.all(hn.y <= hn.y_max)
    assert hn.band == "min/max"
    assert ds.specimens["half_notched"]["notch_depth"] == 0.025 and ds.specimens["unnotched"]["notch_depth"] == 0
    assert close(ds.specimens["unnotched"]["length"], 0.175)
    assert [s.data for s in ds.split.calibration] == ["hn_load_cmod"]
    assert [s.data for s in ds.split.held_out] == ["un_load_cmod"]
    assert ds.materials["concrete"]["tensile_strength"].status == "fit"


@test
def gregoire_decimation_keeps_the_curve():
    """The decimated curves stay within 1 % of the peak of the full source curves (convert_shared.py)."""
    src = os.path.join(os.environ.get("LDEM_MEASURED_SOURCES", ""), "gregoire2013_hn_beam",
                       "gregoire2013_D50_UNNOTCHED_load_cmod_mean_min_max.csv")
    if not os.path.isfile(src):
        return  # LDEM_MEASURED_SOURCES does not name the source files: nothing to compare with
    full = np.loadtxt(src, delimiter=",", skiprows=1)
    un = load_dataset(GREGOIRE).data["un_load_cmod"]
    for j, y in ((1, un.y), (2, un.y_min), (3, un.y_max)):
        yi = np.interp(full[:, 0] * 1e-3, un.x, y)
        err = np.max(np.abs(yi - full[:, j] * 1e3)) / np.max(full[:, j] * 1e3)
        assert err < 0.01, f"column {j}: decimation error {err:.3%}"


@test
def rae_loads():
    ds = load_dataset(RAE)
    qs, dyn = ds.data["quasi_static"], ds.data["dynamic"]
    assert isinstance(qs, Table) and qs.rows == 40 and dyn.rows == 125
    assert len(ds.materials) == 7
    assert set(qs.column("material")) == set(ds.materials) == set(dyn.column("material"))
    s = dyn.column("strength")
    assert np.nanmax(s) > 4e8 and np.nanmin(s) > 1e7, "strength in Pa"
    intact = np.array([o == "intact" for o in dyn.column("outcome")])
    assert np.all(np.isnan(s[intact])) and np.all(~np.isnan(dyn.column("max_stress")[intact]))
    assert np.nanmax(qs.column("strain_rate")) < 1e-4 and np.nanmin(dyn.column("strain_rate")) > 1
    assert close(ds.materials["carrara_marble"]["young_modulus"].value, 44.8e9)
    assert close(ds.materials["carrara_marble"]["fracture_toughness"].value, 0.755e6)
    assert ds.materials["taunus_quartzite"]["tensile_strength"].value is None
    assert ds.loading_for("shpb_cylinder")["control"] == "impact"
    assert ds.loading_for("ucs_cylinder")["stress_state"] == "compression"


@test
def rethore_loads():
    ds = load_dataset(RETHORE)
    fd, path, tip = ds.data["force_displacement"], ds.data["crack_path"], ds.data["crack_tip_sif"]
    assert isinstance(fd, Curve) and isinstance(path, Path) and isinstance(tip, Table)
    assert fd.rows == 112 and close(float(fd.y.max()), 6881.4)
    assert path.rows == 86 and close(path.length, 0.05485, rel=1e-3)
    assert np.allclose(np.c_[tip.column("x"), tip.column("y")], np.c_[path.x[1:], path.y[1:]])
    assert close(float(np.max(tip.column("K_I"))), 2.101e6)
    plate = ds.specimens["plate"]
    assert plate["holes"][0]["center"] == (0.095, 0.035)
    assert len(ds.loading["contact"]) == 2
    assert ds.materials["pmma"]["young_modulus"].status == "fit"


@test
def cli_summary_and_error_exit():
    script = ["/usr/bin/python3", "-m", "ldemloop.dataset"]
    r = subprocess.run([*script, GREGOIRE], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "three_point_bending" in r.stdout and "calibration: hn_load_cmod" in r.stdout
    with tempfile.TemporaryDirectory() as tmp:
        r = subprocess.run([*script, tmp], capture_output=True, text=True)
        assert r.returncode == 2 and "experiment.toml" in r.stderr, (r.returncode, r.stderr)


@test
def units():
    for u in ("MPa.sqrt(m)", "MPa·√m", "MPa m^0.5", "MPa*m^(1/2)", "MN/m^1.5"):
        assert unit_factor(u, "stress_intensity") == 1e6, u
    assert unit_factor("µm", "length") == unit_factor("μm", "length") == unit_factor("um", "length") == 1e-6
    assert close(unit_factor("MPa.mm^0.5", "stress_intensity"), 1e6 * 1e-3 ** 0.5)
    assert close(unit_factor("N/mm^1.5", "stress_intensity"), 1e6 * 1e-3 ** 0.5)
    assert unit_factor("N/mm", "fracture_energy") == 1e3 and unit_factor("J/m²", "fracture_energy") == 1.0
    assert unit_factor("g/cm³", "density") == 1e3
    assert close(unit_factor("mm/min", "velocity"), 1e-3 / 60)
    assert unit_factor("%", "dimensionless") == 1e-2
    assert unit_factor("kgf", "force") is None and unit_factor("mm", "force") is None
    assert normalise_unit(" kN ") == "kN"


@test
def new_kinds_load_from_a_new_folder():
    """A new dataset is a new folder: minimal datasets of the other kinds load without code changes."""
    with tempfile.TemporaryDirectory() as tmp:
        for kind in MINIMAL:
            ds = load_dataset(make_minimal(tmp, kind))
            assert ds.kind == kind
        ds = load_dataset(os.path.join(tmp, "wedge_splitting"))
        c = ds.data["fh"]
        assert c.y_sd is not None and close(float(c.y.max()), 5000.0)
        assert close(ds.specimens["cube"]["wedge_angle"], np.radians(15))
        assert close(ds.loading["rate"], 0.5e-6)
        assert ds.split.calibration[0].count == 3 and ds.split.held_out[0].count == 1
        ds = load_dataset(os.path.join(tmp, "uniaxial_compression"))
        assert close(float(ds.data["ss"].x.max()), 0.0035), "strain in % -> 1"
        ds = load_dataset(os.path.join(tmp, "uniaxial_tension"))
        assert any("held_out is empty" in w for w in ds.warnings)


# --------------------------------------------------------------------------------------------------
# broken copies: each raises DatasetError naming the right thing
# --------------------------------------------------------------------------------------------------

BROKEN = [
    # (name, dataset, mutate, needles, file)
    ("missing experiment.toml", KORMELING,
     lambda d: os.remove(os.path.join(d, "experiment.toml")), ("experiment.toml", "missing"), "experiment.toml"),
    ("TOML syntax error", KORMELING,
     lambda d: replace(d, "experiment.toml", 'kind = "three_point_bending"', 'kind = three_point_bending'),
     ("not valid TOML",), "experiment.toml"),
    ("unknown kind", KORMELING,
     lambda d: replace(d, "experiment.toml", 'kind = "three_point_bending"', 'kind = "three_point_bend"'),
     ("dataset.kind", "three_point_bend", "did you mean three_point_bending"), "experiment.toml"),
    ("wrong format version", KORMELING,
     lambda d: replace(d, "experiment.toml", "format = 1", "format = 2"), ("dataset.format", "2"), None),
    ("unknown key with a suggestion", GREGOIRE,
     lambda d: replace(d, "experiment.toml", "notch_depth = { value = 25", "notch_dept = { value = 25"),
     ("specimens.half_notched.notch_dept", "did you mean notch_depth", "line"), "experiment.toml"),
    ("required geometry key missing", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'span = { value = 125, unit = "mm" }\n', ""),
     ("specimens.half_notched.span", "required"), "experiment.toml"),
    ("notch deeper than the beam", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'notch_depth = { value = 25, unit = "mm" }',
                       'notch_depth = { value = 60, unit = "mm" }'),
     ("specimens.half_notched.notch_depth", "0.06", "depth", "cut through"), "experiment.toml"),
    ("negative size", KORMELING,
     lambda d: replace(d, "experiment.toml", 'thickness = { value = 100, unit = "mm" }',
                       'thickness = { value = -100, unit = "mm" }'),
     ("specimens.notched_beam.thickness", "-0.1", "> 0"), "experiment.toml"),
    ("beam shorter than its span", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'length = { value = 175, unit = "mm" }',
                       'length = { value = 100, unit = "mm" }'),
     ("specimens.half_notched.length", "0.1", "span"), None),
    ("geometry in a unit of force", KORMELING,
     lambda d: replace(d, "experiment.toml", 'depth = { value = 100, unit = "mm" }',
                       'depth = { value = 100, unit = "kN" }'),
     ("specimens.notched_beam.depth.unit", "kN", "not a unit of length"), None),
    ("unknown unit in a CSV header", GREGOIRE,
     lambda d: replace(d, "half_notched_load_cmod.csv", "load_mean [kN]", "load_mean [kgf]"),
     ("half_notched_load_cmod.csv", "column load_mean", "kgf", "not a known unit"), "half_notched_load_cmod.csv"),
    ("unit of the wrong dimension in a CSV header", KORMELING,
     lambda d: replace(d, "envelope_lower.csv", "load_min [kN]", "load_min [mm]"),
     ("envelope_lower.csv", "load_min", "[mm]", "unit of length", "force"), "envelope_lower.csv"),
    ("column without a unit", KORMELING,
     lambda d: replace(d, "envelope_upper.csv", "deflection [mm]", "deflection"),
     ("envelope_upper.csv", "column deflection", "no unit"), "envelope_upper.csv"),
    ("missing x column", GREGOIRE,
     lambda d: replace(d, "unnotched_load_cmod.csv", "cmod [mm]", "deflection [mm]"),
     ("unnotched_load_cmod.csv", "column cmod", "missing"), "unnotched_load_cmod.csv"),
    ("missing y column", KORMELING,
     lambda d: replace(d, "envelope_lower.csv", "load_min [kN]", "stress [MPa]"),
     ("envelope_lower.csv", "column load", "missing"), "envelope_lower.csv"),
    ("unknown quantity", RETHORE,
     lambda d: replace(d, "crack_tip_sif.csv", "K_II [", "K_2 ["),
     ("crack_tip_sif.csv", "column K_2", "not a known quantity"), "crack_tip_sif.csv"),
    ("non-numeric value", KORMELING,
     lambda d: replace(d, "envelope_upper.csv", "0.00232019,", "0.0023x,"),
     ("envelope_upper.csv", "column deflection", "0.0023x", "not a number", "line"), "envelope_upper.csv"),
    ("empty value in a curve", RETHORE,
     lambda d: replace(d, "force_displacement.csv", "0.0081029,70.588", "0.0081029,"),
     ("force_displacement.csv", "column load", "empty"), "force_displacement.csv"),
    ("semicolon-separated file", RETHORE,
     lambda d: write(d, "crack_path.csv", "x [mm];y [mm]\n1;2\n3;4\n"),
     ("crack_path.csv", "commas"), "crack_path.csv"),
    ("min above max", GREGOIRE,
     lambda d: replace(d, "half_notched_load_cmod.csv", "2e-05,0.0280293,0.01973,0.035268",
                       "2e-05,0.0280293,0.05,0.035268"),
     ("half_notched_load_cmod.csv", "load_min", "exceeds"), "half_notched_load_cmod.csv"),
    ("data file missing", GREGOIRE,
     lambda d: os.remove(os.path.join(d, "unnotched_load_cmod.csv")),
     ("data.un_load_cmod.file", "unnotched_load_cmod.csv", "does not exist"), "experiment.toml"),
    ("calibration names a curve that does not exist", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'calibration = [{ data = "hn_load_cmod" }]',
                       'calibration = [{ data = "hn_load_cmd" }]'),
     ("split.calibration[0].data", "hn_load_cmd", "not a data entry", "did you mean hn_load_cmod"), "experiment.toml"),
    ("calibration and held-out overlap", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'held_out = [{ data = "un_load_cmod" }]',
                       'held_out = [{ data = "un_load_cmod" }, { data = "hn_load_cmod", part = "post_peak" }]'),
     ("split.held_out[1]", "overlaps", "hn_load_cmod"), "experiment.toml"),
    ("split missing", RETHORE,
     lambda d: replace(d, "experiment.toml", "[split]", "[splits]"),
     ("splits", "not a known key", "did you mean split"), None),
    ("empty calibration", RETHORE,
     lambda d: replace(d, "experiment.toml", 'calibration = [{ data = "force_displacement" }]', "calibration = []"),
     ("split.calibration", "empty"), None),
    ("where selects nothing", RAE,
     lambda d: replace(d, "experiment.toml", 'calibration = [{ data = "quasi_static" }]',
                       'calibration = [{ data = "quasi_static", where = { strain_rate = [1, 10] } }]'),
     ("split.calibration[0]", "selects no rows", "quasi_static"), None),
    ("where on a column that does not exist", RAE,
     lambda d: replace(d, "experiment.toml", 'calibration = [{ data = "quasi_static" }]',
                       'calibration = [{ data = "quasi_static", where = { lithology = "marble" } }]'),
     ("split.calibration[0].where.lithology", "names no column"), None),
    ("part on a table", RAE,
     lambda d: replace(d, "experiment.toml", 'held_out = [{ data = "dynamic" }]',
                       'held_out = [{ data = "dynamic", part = "post_peak" }]'),
     ("split.held_out[0].part", "only applies to a curve"), None),
    ("property without a status", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'density = { value = 2346, unit = "kg/m^3", status = "known",',
                       'density = { value = 2346, unit = "kg/m^3",'),
     ("materials.concrete.density.status", "required"), None),
    ("property given as a bare number", GREGOIRE,
     lambda d: replace(d, "experiment.toml",
                       'density = { value = 2346, unit = "kg/m^3", status = "known", source = "pypd model input" }',
                       "density = 2346"),
     ("materials.concrete.density", "status must be stated"), None),
    ("bad status", KORMELING,
     lambda d: replace(d, "experiment.toml", 'status = "known", note = "standard', 'status = "measured", note = "standard'),
     ("materials.concrete.poisson_ratio.status", "measured", "allowed: fit, known"), None),
    ("known property without value", RAE,
     lambda d: replace(d, "experiment.toml", 'porosity = { value = 0.2003, sd = 0.0081, status = "known" }',
                       'porosity = { status = "known" }'),
     ("materials.seeberger_sandstone.porosity.value", "required"), None),
    ("value outside its bounds", RETHORE,
     lambda d: replace(d, "experiment.toml", "bounds = [2.0, 6.0]", "bounds = [4.0, 6.0]"),
     ("materials.pmma.young_modulus.value", "outside its bounds"), None),
    ("unphysical Poisson ratio", KORMELING,
     lambda d: replace(d, "experiment.toml", "poisson_ratio = { value = 0.2,", "poisson_ratio = { value = 0.6,"),
     ("materials.concrete.poisson_ratio.value", "0.6", "outside the physical range"), None),
    ("property unit of the wrong dimension", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'value = 143.2, unit = "J/m^2"', 'value = 143.2, unit = "MPa"'),
     ("materials.concrete.fracture_energy.unit", "MPa", "fracture_energy"), None),
    ("material column names an unknown material", RAE,
     lambda d: replace(d, "dynamic_shpb.csv", "Rae2021,carrara_marble,CaMa_SHPB_001", "Rae2021,carrara,CaMa_SHPB_001"),
     ("dynamic_shpb.csv", "column material", "carrara", "not a material"), "dynamic_shpb.csv"),
    ("required table column missing", RAE,
     lambda d: replace(d, "quasi_static_ucs.csv", "strength [MPa]", "max_stress [MPa]"),
     ("quasi_static_ucs.csv", "column strength", "missing"), "quasi_static_ucs.csv"),
    ("rate given with unknown control", RAE,
     lambda d: replace(d, "experiment.toml", 'control = "unknown"\nstress_state', 'control = "unknown"\nrate = 1e-5\nstress_state'),
     ("loading.rate", "cannot be given", "unknown"), None),
    ("hole outside the plate", RETHORE,
     lambda d: replace(d, "experiment.toml", "value = [95, 35]", "value = [130, 35]"),
     ("specimens.plate.holes[0]", "does not lie inside"), None),
    ("notch end outside the plate", RETHORE,
     lambda d: replace(d, "experiment.toml", "value = [64.6891, 17.5]", "value = [64.6891, -17.5]"),
     ("specimens.plate.notches[0].to", "outside"), None),
    ("contact zone runs off the edge", RETHORE,
     lambda d: replace(d, "experiment.toml", '{ edge = "x_min", from = { value = 15, unit = "mm" }, to = { value = 55,',
                       '{ edge = "x_min", from = { value = 15, unit = "mm" }, to = { value = 85,'),
     ("loading.contact[0]", "runs off the x_min edge"), None),
    ("crack path outside the plate", RETHORE,
     lambda d: replace(d, "crack_path.csv", "64.608,18.911", "164.608,18.911"),
     ("crack_path.csv", "outside", "plate"), "crack_path.csv"),
    ("curve on an axis the kind does not have", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'x = "cmod"', 'x = "strain"'),
     ("data.hn_load_cmod.x", "strain", "allowed"), None),
    ("specimen reference ambiguous", GREGOIRE,
     lambda d: replace(d, "experiment.toml", 'specimen = "half_notched"\n', ""),
     ("data.hn_load_cmod.specimen", "required", "half_notched, unnotched"), None),
    ("group members with different axes", KORMELING,
     lambda d: (replace(d, "experiment.toml", 'x = "deflection"', 'x = "cmod"'),
                replace(d, "envelope_lower.csv", "deflection [mm]", "cmod [mm]")),
     ("group", "envelope", "must share"), None),
    ("missing PROVENANCE.md", RAE,
     lambda d: os.remove(os.path.join(d, "PROVENANCE.md")), ("PROVENANCE.md", "missing"), "PROVENANCE.md"),
]

MINIMAL_BROKEN = [
    ("L panel cutout as large as the panel", "l_shaped_panel",
     lambda d: replace(d, "experiment.toml", 'cutout_size = { value = 250', 'cutout_size = { value = 500'),
     ("specimens.panel.cutout_size", "not smaller than the panel size")),
    ("disc bearing strip wider than the disc", "brazilian_disc",
     lambda d: replace(d, "experiment.toml", 'bearing_width = { value = 10', 'bearing_width = { value = 120'),
     ("loading.bearing_width", "diameter")),
    ("wedge-splitting notch through the cube", "wedge_splitting",
     lambda d: replace(d, "experiment.toml", "notch_depth = 0.09", "notch_depth = 0.2"),
     ("specimens.cube.notch_depth", "height")),
    ("wedge angle of 90 degrees", "wedge_splitting",
     lambda d: replace(d, "experiment.toml", "value = 15, unit = \"deg\"", "value = 90, unit = \"deg\""),
     ("specimens.cube.wedge_angle", "90")),
    ("tension notches that meet", "uniaxial_tension",
     lambda d: replace(d, "experiment.toml", "notch_depth = 0.005", "notch_depth = 0.03"),
     ("specimens.prism.notch_depth", "meet")),
    ("cylinder given a prism key", "uniaxial_compression",
     lambda d: replace(d, "experiment.toml", "diameter = 0.05", "diameter = 0.05\nwidth = 0.05"),
     ("specimens.cyl.width", "prism")),
    ("shape missing", "uniaxial_compression",
     lambda d: replace(d, "experiment.toml", 'shape = "cylinder"\n', ""),
     ("specimens.cyl.shape", "required")),
    ("velocity rate in a force unit", "brazilian_disc",
     lambda d: replace(d, "experiment.toml", 'rate = { value = 0.1, unit = "mm/min" }', 'rate = { value = 0.1, unit = "kN/s" }'),
     ("loading.rate.unit", "kN/s", "velocity")),
    ("empty unit brackets", "uniaxial_compression",
     lambda d: replace(d, "ss.csv", "strain [%]", "strain []"),
     ("ss.csv", "column strain", "[-]")),
    ("curve of a single point", "brazilian_disc",
     lambda d: write(d, "curve.csv", "platen_displacement [mm],load [kN]\n0,0\n"),
     ("curve.csv", "at least 2 points")),
    ("sd without a central column", "wedge_splitting",
     lambda d: write(d, "fh.csv", "cmod [mm],splitting_force_min [kN],splitting_force_sd [kN]\n0,0,0\n0.1,5,0.3\n"),
     ("fh.csv", "splitting_force_sd", "central")),
    ("duplicate column", "l_shaped_panel",
     lambda d: write(d, "fu.csv", "displacement [mm],load [kN],load [N]\n0,0,0\n1,1,1000\n"),
     ("fu.csv", "column load", "twice")),
    ("held-out names a removed data entry", "l_shaped_panel",
     lambda d: replace(d, "experiment.toml", "[data.path]\ntype = \"path\"\nfile = \"path.csv\"\n", ""),
     ("split.held_out[0].data", "path", "not a data entry")),
    ("where range reversed", "wedge_splitting",
     lambda d: replace(d, "experiment.toml", "cmod = [0, 2e-4]", "cmod = [2e-4, 0]"),
     ("split.calibration[0].where.cmod", "min must be below max")),
]


def _make_broken_test(name, src, mutate, needles, file):
    def fn():
        expect_error(src, mutate, *needles, file=file)
    fn.__name__ = "broken: " + name
    return fn


def _make_minimal_broken_test(name, kind, mutate, needles):
    def fn():
        expect_minimal_error(kind, mutate, *needles)
    fn.__name__ = f"broken {kind}: " + name
    return fn


for _b in BROKEN:
    TESTS.append(_make_broken_test(*_b))
for _b in MINIMAL_BROKEN:
    TESTS.append(_make_minimal_broken_test(*_b))


def main():
    passed = failed = 0
    for fn in TESTS:
        try:
            fn()
        except Exception:  # noqa: BLE001 - report every failure and go on
            failed += 1
            print(f"FAIL {fn.__name__}")
            traceback.print_exc(limit=3)
        else:
            passed += 1
            print(f"ok   {fn.__name__}")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
