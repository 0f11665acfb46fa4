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
    return out
