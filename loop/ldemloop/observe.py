"""The measured curves of a dataset as observation sets the model is compared with.

An `Observation` is one measured curve on its own abscissae, sorted by x (digitised curves go backwards
a little; the model is interpolated at the measured x, so the order only matters for plots and the
residual-structure statistics, which follow x). It holds the reference ordinate (the central column, or
the mid-band of an envelope), the band where one exists, and the calibration / held-out masks of the
dataset's [split], row by row.

Envelopes given as two curves of one `group` (one with only `_min`, one with only `_max`) are merged into
one observation on the union of their abscissae within their common range: the band is the two envelopes
interpolated there, the reference is the mid-band, and each point keeps the split role of the row it came
from. The same rule for a band given in one file (`_min` and `_max` columns, no central one): the reference is
the mid-band. A central column, where given, is the reference whatever the band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import UnsupportedError


@dataclass
class Observation:
    name: str
    specimen: str
    material: str | None
    x_quantity: str
    y_quantity: str
    x: np.ndarray
    y: np.ndarray               # reference ordinate
    y_lo: np.ndarray | None
    y_hi: np.ndarray | None
    calibration: np.ndarray     # bool per point
    held_out: np.ndarray        # bool per point
    reference_kind: str = "central"   # central | mid-band

    @property
    def peak(self) -> float:
        return float(np.max(self.y))

    @property
    def has_band(self) -> bool:
        return self.y_lo is not None and self.y_hi is not None


def _masks(ds, name: str, rows: int):
    cal = np.zeros(rows, bool)
    held = np.zeros(rows, bool)
    for s in ds.split.calibration:
        if s.data == name:
            cal |= s.mask
    for s in ds.split.held_out:
        if s.data == name:
            held |= s.mask
    return cal, held


def _interp_sorted(x, xs, ys):
    o = np.argsort(xs, kind="stable")
    return np.interp(x, xs[o], ys[o])


# A record of a kind that is physical up to its first drop only (kind.CurveKind.PHYSICAL_UP_TO_FIRST_DROP) is
# compared up to PAST_FIRST_DROP times the abscissa of its first drop: its first point whose load lies more than
# FIRST_DROP of the record's largest load below the largest load before it. 0.1: a splitting drop takes the load
# down by half or more in a few points, and 10 % of the peak is ten times the noise of a load cell's record (1 % of
# the peak in the self-tests), so noise, near zero load or before the peak, is not taken for the drop. 2: the range where crushing under the strips (the mohr_coulomb
# candidate) shapes the curve after the split; the disc self-test with crushing planted (tests/loop/
# test_selftest_disc.py) ends its record at twice its peak's displacement and is kept whole. Beyond it a machine's
# record is mostly the split halves pressed by the platens.
FIRST_DROP = 0.1
PAST_FIRST_DROP = 2.0


def up_to_first_drop(o: Observation):
    """(the observation cut at PAST_FIRST_DROP × its first drop's abscissa, the abscissa of the drop) or (o, None)
    when its load never falls by FIRST_DROP of its peak below the largest load before it."""
    run_max = np.maximum.accumulate(o.y)
    below = np.nonzero(o.y < run_max - FIRST_DROP * o.peak)[0]
    if not below.size:
        return o, None
    x_drop = float(o.x[below[0]])
    keep = o.x <= PAST_FIRST_DROP * x_drop
    if keep.all():
        return o, x_drop
    cut = Observation(o.name, o.specimen, o.material, o.x_quantity, o.y_quantity, o.x[keep], o.y[keep],
                      None if o.y_lo is None else o.y_lo[keep], None if o.y_hi is None else o.y_hi[keep],
                      o.calibration[keep], o.held_out[keep], o.reference_kind)
    return cut, x_drop


def observations(ds, builder) -> list:
    """The observation sets of a dataset's curves (tables and paths are not compared by this builder)."""
    out = []
    groups = {}
    for name, c in ds.curves.items():
        if c.x_quantity not in builder.abscissae:
            raise UnsupportedError(
                f"data.{name}.x = {c.x_quantity!r}: the {builder.kind} builder cannot simulate this abscissa; "
                f"supported: {', '.join(builder.abscissae)}")
        if c.group:
            groups.setdefault(c.group, []).append(name)
            continue
        cal, held = _masks(ds, name, c.rows)
        o = np.argsort(c.x, kind="stable")
        band = c.y_min is not None and c.y_max is not None
        if c.y is not None:
            ref, kind = c.y_reference[o], "central"
        elif band:
            # a band without a central column: the mid-band, as for a band given as two grouped files (one rule)
            ref, kind = 0.5 * (c.y_min[o] + c.y_max[o]), "mid-band"
        else:
            ref, kind = c.y_reference[o], "envelope"   # a lone min or max column: that side of the envelope
        out.append(Observation(name, c.specimen, c.material, c.x_quantity, c.y_quantity, c.x[o], ref,
                               c.y_min[o] if band else None, c.y_max[o] if band else None, cal[o], held[o], kind))
    for gname, members in groups.items():
        cs = [ds.curves[m] for m in members]
        lo = [c for c in cs if c.y is None and c.y_min is not None and c.y_max is None]
        hi = [c for c in cs if c.y is None and c.y_max is not None and c.y_min is None]
        if len(lo) == 1 and len(hi) == 1 and len(cs) == 2:
            lo, hi = lo[0], hi[0]
            xa = max(lo.x.min(), hi.x.min())
            xb = min(lo.x.max(), hi.x.max())
            pts, cal, held = [], [], []
            for c in (lo, hi):
                m_cal, m_held = _masks(ds, c.name, c.rows)
                keep = (c.x >= xa) & (c.x <= xb)
                pts.append(c.x[keep]); cal.append(m_cal[keep]); held.append(m_held[keep])
            x = np.concatenate(pts); cal = np.concatenate(cal); held = np.concatenate(held)
            o = np.argsort(x, kind="stable")
            x, cal, held = x[o], cal[o], held[o]
            ylo = _interp_sorted(x, lo.x, lo.y_min)
            yhi = _interp_sorted(x, hi.x, hi.y_max)
            ylo, yhi = np.minimum(ylo, yhi), np.maximum(ylo, yhi)
            out.append(Observation(gname, lo.specimen, lo.material, lo.x_quantity, lo.y_quantity, x,
                                   0.5 * (ylo + yhi), ylo, yhi, cal, held, "mid-band"))
        else:
            # not a lower/upper pair: compare each member on its own
            for c in cs:
                cal_m, held_m = _masks(ds, c.name, c.rows)
                o = np.argsort(c.x, kind="stable")
                out.append(Observation(c.name, c.specimen, c.material, c.x_quantity, c.y_quantity, c.x[o],
                                       c.y_reference[o], None, None, cal_m[o], held_m[o]))
    if not out:
        raise UnsupportedError("the dataset has no curve the loop can compare with (tables and paths only)")
    if getattr(builder, "PHYSICAL_UP_TO_FIRST_DROP", False):
        cut = []
        for o in out:
            c, x_drop = up_to_first_drop(o)
            if len(c.x) < len(o.x):
                ds.warnings.append(
                    f"data.{o.name}: compared up to {PAST_FIRST_DROP:g} x its first drop ({o.x_quantity} "
                    f"{x_drop:.4g}, the first point {FIRST_DROP:g} x the peak below the largest load before it): "
                    f"{len(o.x) - len(c.x)} of {len(o.x)} points past it are not compared and the runs stop "
                    f"there (the {builder.kind} model has no crushing: after the split its halves carry a rising "
                    "load)")
            if (o.calibration.any() or o.held_out.any()) and not (c.calibration.any() or c.held_out.any()):
                raise UnsupportedError(f"data.{o.name}: no point of the split's parts lies before "
                                       f"{PAST_FIRST_DROP:g} x the record's first drop ({o.x_quantity} {x_drop:.4g})")
            cut.append(c)
        out = cut
    return out
