#!/usr/bin/python3
"""Records of the kinds that are physical up to their first drop only (the Brazilian disc and the splitting cube:
without crushing bars the split lattice's halves carry a rising load after the split) are compared, and their runs
driven, up to observe.PAST_FIRST_DROP times the abscissa of the first drop (observe.up_to_first_drop), not over
the whole stroke of the machine. No simulation (< 1 s).

    /usr/bin/python3 tests/loop/test_first_drop.py

Checked on constructed disc records (loop/ldemloop/synthetic.py writes them in the documented format):
  - a record over the whole stroke (rise, split, reloading to 5x the split's displacement) is cut just past its
    drop, the report's warnings say so (data key, where, how many points), and the runs' ramp
    (run._final_control) shrinks with it;
  - records that end at 1.1x and 2x their drop, as the self-tests' synthetic records do (test_kinds.py,
    test_selftest_disc.py), are kept whole, without warning;
  - a noisy record without a drop is kept whole (1 % noise is not a drop);
  - only the disc and the splitting cube are cut.
"""

import os
import sys
import tempfile

import numpy as np

from checks import check, summary
from ldemloop import observe, run, synthetic
from ldemloop.dataset import load_dataset
from ldemloop.kinds import get as kind_of

X_DROP = 1.0e-4     # platen displacement at the split [m]
PEAK = 3.0e6        # splitting stress at the split [Pa]


def record(end, noise=0.0, drop=True, points=200):
    """A disc record to platen displacement `end`: linear to the split at X_DROP, down to 40 % of it within 5 %
    of X_DROP, then reloading (the lattice's halves pressed by the strips), with white noise of `noise` x PEAK."""
    x = np.linspace(end / points, end, points)
    y = PEAK * x / X_DROP
    if drop:
        after = x > X_DROP
        y = np.where(after, PEAK * (0.4 + 0.6 * np.clip(1 - (x - X_DROP) / (0.05 * X_DROP), 0, 1)
                                    + 0.3 * np.maximum(x - 1.05 * X_DROP, 0) / X_DROP), y)
    return x, y + np.random.default_rng(3).normal(0.0, noise * PEAK, points)


def observations_of(folder, kind, xs, ys):
    split = 'calibration = [{ data = "curve" }]\nheld_out = []'
    synthetic.write_dataset(folder, kind, xs, ys, "tests/loop/test_first_drop.py", (0.7, 1.4), split)
    ds = load_dataset(folder)
    b = kind_of(kind)
    return ds, b, observe.observations(ds, b)


def ramp(ds, b, obs):
    g = b.geometry(ds.specimens[obs[0].specimen], ds.loading_for(obs[0].specimen), "test")
    f_over_E = synthetic.F_T_TRUE / synthetic.E_TRUE
    return run._final_control(obs, g, f_over_E, 0.7 * f_over_E, b)


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="ldem_first_drop_") as work:
        ds, b, obs = observations_of(os.path.join(work, "stroke"), "brazilian_disc", *record(5 * X_DROP, 0.01))
        o = obs[0]
        x_end = float(o.x.max())
        check("a record over the whole stroke is cut just past its first drop",
              X_DROP < x_end <= observe.PAST_FIRST_DROP * 1.06 * X_DROP, f"ends at {x_end:.4g} m")
        warn = [w for w in ds.warnings if w.startswith("data.curve: compared up to")]
        check("the report's warnings say where and how many points are left out",
              len(warn) == 1 and "points past it are not compared" in warn[0], f"{ds.warnings}")
        # the same record, not cut: the runs' ramp of the whole stroke
        whole = observe.Observation(o.name, o.specimen, o.material, o.x_quantity, o.y_quantity,
                                    *record(5 * X_DROP, 0.01), None, None, np.ones(200, bool), np.zeros(200, bool))
        final_cut, _ = ramp(ds, b, obs)
        final_whole, _ = ramp(ds, b, [whole])
        check("the runs' final control shrinks with the record (to its end over the whole stroke's)",
              abs(final_cut / final_whole - x_end / (5 * X_DROP)) < 1e-9, f"{final_cut / final_whole:.4f}")

        for end in (1.1, 2.0):
            xs, ys = record(end * X_DROP, 0.01)
            ds, b, obs = observations_of(os.path.join(work, f"short{end}"), "brazilian_disc", xs, ys)
            check(f"a record ending at {end} x its drop (a self-test's synthetic record) is kept whole",
                  len(obs[0].x) == len(xs) and np.allclose(obs[0].x, xs, rtol=1e-8, atol=0)
                  and not any("compared up to" in w for w in ds.warnings), f"{len(obs[0].x)} of {len(xs)}")

        xs, ys = record(X_DROP, 0.01, drop=False)
        ds, b, obs = observations_of(os.path.join(work, "rising"), "brazilian_disc", xs, ys)
        check("a noisy record without a drop is kept whole", len(obs[0].x) == len(xs), f"{len(obs[0].x)}")

        xs, ys = record(5 * X_DROP, 0.01)
        ds, b, obs = observations_of(os.path.join(work, "cube"), "splitting_cube", xs, ys)
        check("the splitting cube's record is cut as the disc's",
              float(obs[0].x.max()) <= observe.PAST_FIRST_DROP * 1.06 * X_DROP, f"{obs[0].x.max():.4g}")
    for kind, cut in (("brazilian_disc", True), ("splitting_cube", True), ("three_point_bending", False),
                      ("wedge_splitting", False), ("uniaxial_compression", False)):
        check(f"{kind}: physical up to its first drop only = {cut}",
              bool(getattr(kind_of(kind), "PHYSICAL_UP_TO_FIRST_DROP", False)) == cut)
    return summary()


if __name__ == "__main__":
    sys.exit(main())
