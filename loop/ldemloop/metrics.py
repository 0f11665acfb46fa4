"""Residual metrics and the structure of a residual.

All functions are pure (numpy arrays in, floats/dicts out) so that they are unit-tested against values
computed by hand (tests/loop/test_metrics.py).

Conventions: residual e = model − measured, on the measured abscissae; curve errors are normalised by the
measured peak. The model is a parametric curve (x_m, y_m) in step order; `model_at` evaluates it at the
measured x on its first monotonic branch (points where x goes back, a snap-back, are dropped), from the
origin (0, 0) where the model starts and with its last value beyond its end. The fits compare `model_at`; the
scores compare `model_near`: the same, except that a snap-through of the model (a jump of the load within one
increment) may sit anywhere within its increment and the neighbouring ones.
"""

from __future__ import annotations

import math

import numpy as np

# A residual is "structured" when the Wald–Wolfowitz runs test rejects randomness of its signs at
# z < RUNS_Z_STRUCTURED (one-sided p ≈ 0.001: too few runs, residual in long same-sign stretches) AND its
# lag-1 autocorrelation exceeds LAG1_STRUCTURED. For white noise of n points r1 has sd 1/√n (0.03 at
# n = 1000): 0.3 is 10 sd away; a smooth misfit of the size of the noise gives r1 ≈ 0.5, so structure that
# is small against the noise (e.g. the cache's interpolation error) does not count as structure.
RUNS_Z_STRUCTURED = -3.0
LAG1_STRUCTURED = 0.3
# Where along the curve: "peak" = the points with the measured load ≥ PEAK_BAND of the peak.
PEAK_BAND = 0.9


def _monotone_branch(x_model, y_model):
    """The model curve from the origin on its first monotonic branch: the points where x goes back (a snap-back)
    are dropped."""
    xm = np.concatenate([[0.0], np.asarray(x_model, float)])
    ym = np.concatenate([[0.0], np.asarray(y_model, float)])
    keep = np.ones(len(xm), bool)
    run_max = -np.inf
    for i, v in enumerate(xm):
        if v > run_max:
            run_max = v
        else:
            keep[i] = False
    keep[0] = True
    return xm[keep], ym[keep]


def model_at(x_obs, x_model, y_model):
    """The model ordinate at the measured abscissae (see module docstring)."""
    xm, ym = _monotone_branch(x_model, y_model)
    return np.interp(x_obs, xm, ym)


# A snap-through of the model: a segment of its (monotonic) curve whose ordinate falls by more than SNAP_DROP of the
# model's peak in one control increment. A lattice with few bars across its ligament drops its load in such jumps
# (tens of percent of the peak at the `test` and `coarse` lattices); where in its increment the jump happens is not
# resolved, so a drop a fraction of an increment early or late is not a misfit. 5 %: 5× the 1 % noise of the
# synthetic tests, and only drops count (a rising branch never snaps); far below the drops it is meant for (55 % and
# 24 % of the peak on the wedge-splitting test lattice of validation/loop_blind).
SNAP_DROP = 0.05


def model_near(x_obs, y_obs, x_model, y_model):
    """The model ordinate compared with each measured point: `model_at`, except within one increment of a
    snap-through (a drop of more than SNAP_DROP of the peak in one increment), where it is the value of the model
    closest to the measured one over the snap's increment and the increments on either side of it (the model's
    values there span the interval between their smallest and largest vertex: the curve is continuous and
    piecewise linear)."""
    x_obs = np.asarray(x_obs, float)
    y_obs = np.asarray(y_obs, float)
    xm, ym = _monotone_branch(x_model, y_model)
    y = np.interp(x_obs, xm, ym)
    if len(xm) < 2:
        return y
    peak = float(np.max(np.abs(ym)))
    for k in np.nonzero(np.diff(ym) < -SNAP_DROP * peak)[0]:    # drops only: a rising branch never snaps
        first, last = max(k - 1, 0), min(k + 2, len(xm) - 1)
        window = (x_obs >= xm[first]) & (x_obs <= xm[last])
        lo, hi = float(np.min(ym[first:last + 1])), float(np.max(ym[first:last + 1]))
        y[window] = np.clip(y_obs[window], lo, hi)
    return y


def curve_rms(residual, peak):
    """RMS of the residual normalised by the measured peak."""
    r = np.asarray(residual, float)
    if r.size == 0:
        return float("nan")
    return float(np.sqrt(np.mean(r ** 2)) / peak)


def peak_error(y_model, y_obs):
    """Relative error of the peak on the measured abscissae: (max model − max measured) / max measured."""
    return float((np.max(y_model) - np.max(y_obs)) / np.max(y_obs))


def area(x, y):
    """Area under y(x) by the trapezoidal rule over the given (sorted) points."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def energy_error(x, y_model, y_obs):
    """Relative error of the area under the load–displacement curve (the work, or dissipated energy once
    the specimen is broken) over the measured range of x."""
    a_obs = area(x, y_obs)
    return float((area(x, y_model) - a_obs) / a_obs)


def band_fraction(y_model, lo, hi):
    """Fraction of the points where the model lies inside the measured band [lo, hi]."""
    y = np.asarray(y_model, float)
    return float(np.mean((y >= lo) & (y <= hi)))


def runs_test(residual):
    """Wald–Wolfowitz runs test on the signs of the residual (zeros dropped).

    Returns (runs, expected, z): expected = 2·n+·n−/n + 1, variance = 2n+n−(2n+n− − n)/(n²(n − 1)).
    z < 0: fewer runs than random (same-sign stretches, structure)."""
    s = np.sign(np.asarray(residual, float))
    s = s[s != 0]
    n = s.size
    npos = int(np.sum(s > 0))
    nneg = n - npos
    if n < 2 or npos == 0 or nneg == 0:
        return (1 if n else 0), float("nan"), float("-inf") if n >= 2 else float("nan")
    runs = 1 + int(np.sum(s[1:] != s[:-1]))
    mu = 2.0 * npos * nneg / n + 1.0
    var = 2.0 * npos * nneg * (2.0 * npos * nneg - n) / (n * n * (n - 1.0))
    return runs, mu, (runs - mu) / math.sqrt(var) if var > 0 else float("nan")


def lag1_autocorrelation(residual):
    """r1 = Σ (e_i − ē)(e_{i+1} − ē) / Σ (e_i − ē)²."""
    e = np.asarray(residual, float)
    d = e - e.mean()
    den = float(np.sum(d * d))
    if den == 0:
        return 0.0
    return float(np.sum(d[1:] * d[:-1]) / den)


def correlation(a, b):
    """Pearson correlation (0 when either is constant)."""
    a = np.asarray(a, float) - np.mean(a)
    b = np.asarray(b, float) - np.mean(b)
    den = math.sqrt(float(np.sum(a * a) * np.sum(b * b)))
    return float(np.sum(a * b) / den) if den > 0 else 0.0


def regions(x, y_obs):
    """Masks of pre-peak, peak and post-peak points of a measured curve (sorted by x)."""
    y = np.asarray(y_obs, float)
    ip = int(np.argmax(y))
    xp = x[ip]
    near = y >= PEAK_BAND * y[ip]
    pre = (x < xp) & ~near
    post = (x > xp) & ~near
    return {"pre_peak": pre, "peak": near & ~pre & ~post, "post_peak": post}


def structure(x, residual, y_obs, peak):
    """The residual's structure: where, which sign, runs, lag-1 autocorrelation, correlation with x."""
    e = np.asarray(residual, float)
    runs, mu, z = runs_test(e)
    r1 = lag1_autocorrelation(e)
    where = {}
    for name, m in regions(x, y_obs).items():
        where[name] = {"points": int(m.sum()),
                       "mean": float(np.mean(e[m]) / peak) if m.any() else None,
                       "rms": float(np.sqrt(np.mean(e[m] ** 2)) / peak) if m.any() else None}
    return {"points": int(e.size), "mean": float(np.mean(e) / peak), "fraction_positive": float(np.mean(e > 0)),
            "runs": runs, "runs_expected": mu, "runs_z": z, "lag1_autocorrelation": r1,
            "correlation_with_x": correlation(x, e), "where": where,
            "structured": bool(np.isfinite(z) and z < RUNS_Z_STRUCTURED and r1 > LAG1_STRUCTURED)
            or bool(z == float("-inf"))}


def curve_metrics(obs, y_model, mask=None) -> dict:
    """All metrics of one observation (optionally restricted to a mask of its points)."""
    m = np.ones(obs.x.size, bool) if mask is None else mask
    if not m.any():
        return None
    x, yo, ym = obs.x[m], obs.y[m], y_model[m]
    r = ym - yo
    peak = obs.peak
    out = {"points": int(m.sum()), "rms": curve_rms(r, peak), "peak_error": peak_error(ym, yo)}
    if m.sum() > 2 and area(x, yo) > 0:
        out["energy_error"] = energy_error(x, ym, yo)
    if obs.has_band:
        out["band_fraction"] = band_fraction(ym, obs.y_lo[m], obs.y_hi[m])
    return out


# --------------------------------------------------------------------------------------------------
# Crack paths
# --------------------------------------------------------------------------------------------------

# The elastic branch: the measured points before the peak whose load lies between these fractions of the peak
# (above the seating/zero noise of a record, below the softening of the notch-tip bars that precedes the peak on a
# coarse lattice; the Grégoire beam's measured slope in validation/measured/README.md is taken below 40 %).
# ELASTIC_TOLERANCE: the model's slope there may fall this far below the measured one before it counts as "the
# measurement is stiffer than the model can be" (or 3 standard errors of the measured slope, if larger): the
# lattice's own elastic compliance of a notched beam changes by 8 % between the coarse and normal lattices (1.22 and
# 1.13x LEFM, tests/loop/test_cmod_compliance.py), so a smaller deficit may be the lattice's resolution of the
# notch; on the self-test's synthetic beam (the model's own lattice, 1 % noise) the fitted models' slopes are
# 0.96–0.99 of the data's.
ELASTIC_WINDOW = (0.1, 0.4)
ELASTIC_TOLERANCE = 0.10


def _slope(x, y):
    """Least-squares slope of y on x with its standard error (None if fewer than 3 points or no spread in x)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.size < 3 or np.ptp(x) <= 0:
        return None, None
    xc = x - x.mean()
    k = float(np.sum(xc * (y - y.mean())) / np.sum(xc ** 2))
    res = y - y.mean() - k * xc
    se = float(math.sqrt(np.sum(res ** 2) / (x.size - 2) / np.sum(xc ** 2)))
    return k, se


def elastic_stiffness(x, y_obs, y_model):
    """The slope of the elastic branch (ELASTIC_WINDOW of the measured peak, before it), measured and model at the
    same abscissae, as least-squares slopes (an offset of the abscissa, e.g. seating, does not change them).
    Returns dict(points, measured, model, ratio = model/measured, tolerance) or None where the record has fewer
    than 3 points there. A ratio below 1 − tolerance: the measurement is stiffer than the model."""
    x, y, ym = (np.asarray(v, float) for v in (x, y_obs, y_model))
    ip = int(np.argmax(y))
    peak = float(y[ip])
    lo, hi = ELASTIC_WINDOW
    m = (np.arange(y.size) < ip) & (y >= lo * peak) & (y <= hi * peak)
    km, se = _slope(x[m], y[m])
    if km is None or km <= 0:
        return None
    kmod, _ = _slope(x[m], ym[m])
    tol = max(ELASTIC_TOLERANCE, 3.0 * se / km)
    return {"points": int(m.sum()), "measured": km, "model": kmod, "ratio": kmod / km, "tolerance": tol}


def point_segment_distances(points, polyline):
    """Distance of each point (n × 2) to a polyline (m × 2, m ≥ 1; a single point is a degenerate path):
    the smallest distance to any of its segments, each point projected onto the segment and clamped to
    its ends."""
    p = np.asarray(points, float).reshape(-1, 2)
    q = np.asarray(polyline, float).reshape(-1, 2)
    if len(q) == 1:
        return np.hypot(p[:, 0] - q[0, 0], p[:, 1] - q[0, 1])
    a, b = q[:-1], q[1:]
    ab = b - a
    len2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    # t of every point on every segment (n × m-1)
    t = ((p[:, None, 0] - a[None, :, 0]) * ab[None, :, 0] + (p[:, None, 1] - a[None, :, 1]) * ab[None, :, 1]) / len2
    t = np.clip(t, 0.0, 1.0)
    cx = a[None, :, 0] + t * ab[None, :, 0]
    cy = a[None, :, 1] + t * ab[None, :, 1]
    return np.min(np.hypot(p[:, None, 0] - cx, p[:, None, 1] - cy), axis=1)


def arc_length(path):
    """Cumulative length along a polyline, 0 at its first point."""
    q = np.asarray(path, float).reshape(-1, 2)
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(q, axis=0).T))])


def initial_direction_angle(path, reference_direction, length):
    """Angle [deg] of the chord from the path's first point to its point at arc length `length` (linearly
    interpolated; the last point if the path is shorter), measured from `reference_direction` (e.g. the
    notch's direction, mouth to tip), counter-clockwise positive, in (−180, 180]. With the notch direction
    this is the kink angle of the crack leaving the notch."""
    q = np.asarray(path, float).reshape(-1, 2)
    s = arc_length(q)
    L = min(length, s[-1])
    end = np.array([np.interp(L, s, q[:, 0]), np.interp(L, s, q[:, 1])])
    d = end - q[0]
    r = np.asarray(reference_direction, float)
    ang = math.atan2(r[0] * d[1] - r[1] * d[0], r[0] * d[0] + r[1] * d[1])
    return math.degrees(ang)


def path_deviation(measured, simulated):
    """Deviation of a simulated crack path from a measured one, over the measured extent: the distance of
    every measured point to the simulated polyline; returns mean, rms, max [in the paths' length unit]
    and the measured points' count. A simulated crack shorter than the measured one is penalised by the
    distance of the measured points beyond its end to its end point."""
    d = point_segment_distances(measured, simulated)
    return {"points": int(d.size), "mean": float(np.mean(d)), "rms": float(np.sqrt(np.mean(d * d))),
            "max": float(np.max(d))}


def crack_polyline(crack_points, start, link, smooth=5):
    """The main crack of a cloud of crack points (e.g. broken-bar midpoints) as a polyline from `start`
    (the notch tip): points closer than `link` are neighbours; the crack is the piece connected to the
    point nearest `start`, and its polyline the shortest path (through neighbours) from that point to the
    point geodesically farthest from it, smoothed by a centred moving average over `smooth` points (the
    chain zig-zags across the width of the band of broken bars). Returns an (m × 2) array starting at
    `start`; just [start] when no crack point lies within 2·link of it (no crack grew from the notch)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra
    from scipy.spatial import cKDTree
    p = np.asarray(crack_points, float).reshape(-1, 2)
    s0 = np.asarray(start, float)
    if len(p) == 0:
        return s0.reshape(1, 2)
    tree = cKDTree(p)
    d0, root = tree.query(s0)
    if d0 > 2 * link:
        return s0.reshape(1, 2)
    pairs = tree.query_pairs(link, output_type="ndarray")
    if len(pairs) == 0:
        return np.vstack([s0, p[root]])
    w = np.hypot(*(p[pairs[:, 0]] - p[pairs[:, 1]]).T)
    g = coo_matrix((w, (pairs[:, 0], pairs[:, 1])), shape=(len(p), len(p))).tocsr()
    dist, pred = dijkstra(g, directed=False, indices=root, return_predecessors=True)
    far = int(np.argmax(np.where(np.isfinite(dist), dist, -1.0)))
    chain = [far]
    while chain[-1] != root:
        chain.append(int(pred[chain[-1]]))
    q = p[chain[::-1]]
    if smooth > 1 and len(q) > smooth:
        k = smooth // 2
        sm = np.array([q[max(0, i - k):i + k + 1].mean(axis=0) for i in range(len(q))])
        sm[-1] = q[-1]
        q = sm
    return np.vstack([s0, q])


def notch_tip(notches, start) -> tuple:
    """(tip, unit direction) of the notch a measured path starts from: the notch end nearest the path's first point
    `start`, its direction from the notch's other end; (start, None) without notches."""
    if not notches:
        return np.asarray(start, float), None
    ends = [(np.array(n["to"]), np.array(n["from"])) for n in notches] + \
           [(np.array(n["from"]), np.array(n["to"])) for n in notches]
    tip, back = min(ends, key=lambda e: float(np.hypot(*(e[0] - start))))
    return tip, (tip - back) / np.linalg.norm(tip - back)


def compare_path(ds, name, path, c, g) -> dict:
    """The comparison of one measured path with the simulated curve c's crack (c.path) on geometry g: the main
    simulated crack from the notch tip nearest the path's start (metrics.crack_polyline), its deviation (mm) and
    initial kink angle (deg from the notch direction)."""
    spec = path.specimen or next(iter(ds.specimens))
    if c is None or c.path is None or g is None:
        return {"path": name, "specimen": spec, "predicted": False,
                "reason": "the builder of this kind does not read crack paths"}
    meas = np.column_stack([path.x, path.y])
    tip, direction = notch_tip(ds.specimens[spec].get("notches") or [], meas[0])
    sim = crack_polyline(c.path, tip, link=g.spacing)
    dev = path_deviation(meas * 1e3, sim * 1e3)
    length = max(2 * g.spacing, 0.1 * arc_length(meas)[-1])
    res = {"path": name, "specimen": spec, "predicted": True, "deviation_mm": dev,
           "measured_length_mm": float(arc_length(meas)[-1] * 1e3),
           "simulated_length_mm": float(arc_length(sim)[-1] * 1e3),
           "kink_chord_mm": float(length * 1e3), "broken_bars": int(len(c.path)),
           "_sim": sim, "_points": c.path, "_measured": meas}
    if direction is not None:
        res["kink_angle_measured_deg"] = initial_direction_angle(meas, direction, length)
        res["kink_angle_simulated_deg"] = initial_direction_angle(sim, direction, length)
    return res
