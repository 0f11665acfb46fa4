"""Running ldem, the cache of normalised runs, and the exact scaling in E and f_t.

The quasi-static solver is small-strain (reference geometry), so a run scales exactly: at a fixed
brittleness (characteristic length l_ch = E·G_f/f_t²) and fixed shape parameters (softening kink, grading,
heterogeneity cv, lattice Poisson ratio), multiplying E by a and f_t/E by b multiplies every force by a·b
and every displacement by b (the bar law is homogeneous: F = EA·g(ε/ε_p), k_r depends only on l_ch/Lc).
So only the shape parameters need a simulation. Each run is made with the reference material E0, ε0 and
G_f0 = l_ch·E0·ε0², and `Model.curve` scales it to the wanted E and f_t.

The cache is a grid: l_ch on a logarithmic grid (LOG_LCH_STEP per node), each other shape parameter on its
own grid (given by the effect). A model at arbitrary shape parameters is the multilinear interpolation of
the neighbouring grid runs, point by point at equal control (all runs of a specimen share the same control
ramp), so the objective is continuous in every parameter. Runs are keyed by the hash of their case text and
kept in OUT_DIR/runs/<hash>/ (reactions.npz once read), so a rerun of the loop reuses them. Several processes may
share one OUT_DIR (the self-test's planted cases run as separate tests on one cache): a lock file per run makes
one of them simulate a run while the others wait for its curve, and the curve file appears whole or not at all.
"""

from __future__ import annotations

import fcntl
import hashlib
import itertools
import json
import math
import os
import shutil
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import executor as executor_mod
from .kind import SimCurve

E_REF = 1.0e10       # reference modulus of every run [Pa]
EPS_REF = 1.0e-4     # reference peak strain (f_t0 = 1 MPa)
# Grid step of log10(l_ch): 0.1 = 26 % per node. Between neighbours the load changes by a few percent at
# most, so the linear interpolation error is well below the 1 % noise of the self-test.
LOG_LCH_STEP = 0.1
# Largest admissible brittleness: the lattice refuses bars with k_r < 1; k_r = 0.695·l_ch/Lc for the
# longitudinal bars at ν = 0.25 (docs/theory.md §2), so l_ch/Lc < 1.44 is snap-back. The loop treats such
# points as infeasible (a large objective), never as a crash.


class SimulationError(Exception):
    """ldem failed for a reason other than an infeasible (snap-back) parameter set: exit status 1."""


class FeatureMissing(Exception):
    """This ldem binary does not know a key the run needs (an effect whose C++ feature is not built yet)."""


class Infeasible(Exception):
    """ldem refused the parameter set (k_r < 1, snap-back): the optimiser sees a large penalty."""


def material_toml(l_ch: float, shape: dict, geometry, density: float) -> str:
    """The [material] table of a reference run at brittleness l_ch and the given shape parameters.

    shape keys (all optional): nu_lattice, softening_psi, weibull_cv (+ weibull_seed, correlation_length),
    gf_grading_ratio (top/bottom ratio of G_f through the depth, mean kept), compressive_inverse_ratio (1/c of
    the bars' compressive failure; 0 = none), diagonal_strength_ratio (s_d of the diagonals' peak strain; 1 = none)."""
    g0 = l_ch * E_REF * EPS_REF ** 2
    lines = ["[material]", f"young_modulus = {E_REF!r}", f"density = {density!r}"]
    nu = shape.get("nu_lattice", 0.25)
    lines.append(f"poisson_ratio = {nu!r}")
    ratio = shape.get("gf_grading_ratio", 1.0)
    if abs(ratio - 1.0) > 1e-12:
        depth = geometry.modules[1] * geometry.spacing
        bottom = 2 * g0 / (1 + ratio)          # linear from bottom to top, mean over the depth = g0
        lines.append(f'fracture_energy = {{ kind = "linear", axis = "y", from = {bottom!r}, to = {ratio * bottom!r}, '
                     f"start = 0.0, end = {depth!r} }}")
    else:
        lines.append(f"fracture_energy = {g0!r}")
    cv = shape.get("weibull_cv", 0.0)
    if cv > 0:
        lines.append(f'peak_strain = {{ kind = "weibull", mean = {EPS_REF!r}, cv = {cv!r}, '
                     f'correlation_length = {shape["correlation_length"]!r}, seed = {int(shape.get("weibull_seed", 0))} }}')
    else:
        lines.append(f"peak_strain = {EPS_REF!r}")
    q = shape.get("compressive_inverse_ratio", 0.0)
    if q > 0:   # the mohr_coulomb effect: bars crush at −ε_p/q, crushing energy (1/q)² × the tensile one
        lines.append(f"compressive_strength_ratio = {1.0 / q!r}")
        lines.append(f"compressive_fracture_energy_ratio = {1.0 / q ** 2!r}")
    sd = shape.get("diagonal_strength_ratio", 1.0)
    if abs(sd - 1.0) > 1e-12:   # the mixed_mode effect: the diagonals' (the lattice's shear) strength s_d·ε_p
        lines.append(f"diagonal_strength_ratio = {sd!r}")
    psi = shape.get("softening_psi")
    if psi is not None:
        lines.append('softening = "bilinear"')
        lines.append(f"kink_stress_ratio = {psi!r}")
        lines.append(f"kink_strain_fraction = {shape.get('softening_r', 2.0 / 9.0)!r}")
    return "\n".join(lines)


class Runner:
    """Runs ldem cases (at most `jobs` at once) into out_dir/runs/<hash>/ and keeps a log of every run.

    Every ldem process is a task of `executor` (executor.py; default: executor.default(), local processes
    unless the command line chose a Dask cluster, which then needs out_dir on a file system its workers
    share); with a Dask executor, as many runs at once as it has worker threads."""

    def __init__(self, ldem: str, out_dir: str, jobs: int = 2, executor=None):
        self.ldem = os.path.abspath(ldem)
        self.root = os.path.join(out_dir, "runs")
        os.makedirs(self.root, exist_ok=True)
        self.jobs = max(1, min(int(jobs), 2))   # the machine has 2 cores shared with others
        self.executor = executor or executor_mod.default(self.jobs)
        self.log = []            # one dict per run actually simulated (not cache hits)
        # one dict per distinct run this runner used, simulated or read from the cache directory, in the order
        # first used, with the run's cost as measured when it was simulated (cpu_s: ldem's user + system time):
        # what a decision on the cost of runs reads, so that it does not depend on what was already cached
        self.used = []
        self._used_keys = set()
        self.cache_hits = 0
        # at most `jobs` ldem processes at once (a Dask cluster: its worker threads), whatever the number of
        # threads asking (candidate fits run in parallel threads); one lock per run so that two threads never
        # simulate the same case
        self._slots = threading.Semaphore(self.jobs if isinstance(self.executor, executor_mod.LocalProcesses)
                                          else self.executor.workers)
        self._locks = {}
        self._guard = threading.Lock()
        self._memo = {}          # run key -> SimCurve or Infeasible, once read or simulated

    def run_many(self, cases: list) -> list:
        """cases: list of (case_text, reader). Returns list of SimCurve or Infeasible instances."""
        # an objective evaluation asks for a few runs that are nearly always cached: answer from memory
        # (the same arrays the run directory's curve.npz holds) without a thread pool or a file read
        keys = [hashlib.sha1(text.encode()).hexdigest()[:16] for text, _ in cases]
        with self._guard:
            hits = [self._memo.get(k) for k in keys]
            if all(h is not None for h in hits):
                self.cache_hits += len(hits)
                return hits
        if len(cases) == 1:
            return [self._run_one(*cases[0])]
        with ThreadPoolExecutor(max_workers=len(cases)) as pool:
            return list(pool.map(lambda c: self._run_one(*c), cases))

    def _run_one(self, text: str, reader):
        key = hashlib.sha1(text.encode()).hexdigest()[:16]
        with self._guard:
            lock = self._locks.setdefault(key, threading.Lock())
        with lock:
            r = self._run_locked(key, text, reader)
        with self._guard:
            self._memo[key] = r
        return r

    def _run_locked(self, key: str, text: str, reader):
        # the lock of this run across processes sharing the directory (held while simulating it)
        with open(os.path.join(self.root, key + ".lock"), "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            return self._run_cached(key, text, reader)

    @staticmethod
    def _cost(d: str):
        try:
            with open(os.path.join(d, "cost.json")) as f:
                return json.load(f)
        except (OSError, ValueError):
            return {}      # a run cached before costs were kept: no cost known

    def _run_cached(self, key: str, text: str, reader):
        d = os.path.join(self.root, key)
        npz = os.path.join(d, "curve.npz")
        bad = os.path.join(d, "infeasible.txt")
        if os.path.exists(npz):
            self.cache_hits += 1
            self._note_used({"run": key, "status": "ok", **self._cost(d)})
            with np.load(npz) as a:
                return SimCurve.from_arrays(a)
        if os.path.exists(bad):
            self.cache_hits += 1
            self._note_used({"run": key, "status": "infeasible"})
            return Infeasible(open(bad).read())
        os.makedirs(d, exist_ok=True)
        case = os.path.join(d, "case.toml")
        with open(case, "w") as f:
            f.write(text)
        res = os.path.join(d, "result")
        # (on top of the executing machine's) one thread; and the two variables ldem would otherwise set for
        # itself by executing itself once more (app/main.cpp), which is half of a run's start-up (16 of 35 ms,
        # of a ~150 ms run on the test lattice); a GLIBC_TUNABLES of the user's is kept
        env = {"OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": "passive",
               "GLIBC_TUNABLES": os.environ.get("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1")}
        with self._slots:
            t0 = time.time()
            for attempt in range(30):
                try:
                    p = self.executor.map([executor_mod.Command(
                        (self.ldem, "run", case, "--out", res, "--no-plots", "--quiet", "--threads", "1"),
                        env)])[0]
                    cpu = p.cpu_s
                    break
                except OSError as e:   # the binary is being rebuilt (text file busy / replaced): wait
                    if attempt == 29:
                        raise SimulationError(f"cannot start {self.ldem}: {e}")
                    time.sleep(2)
            wall = time.time() - t0
        if p.returncode != 0:
            err = (p.stderr or p.stdout).strip()
            if "snap-back" in err or "k_r" in err or "admissible" in err:
                with open(bad, "w") as f:
                    f.write(err)
                self.log.append({"run": key, "wall_s": round(wall, 2), "status": "infeasible"})
                self._note_used({"run": key, "status": "infeasible"})
                return Infeasible(err)
            if "is not a known key" in err:
                # e.g. material.softening on a binary without bilinear softening: the effect is not available
                line = next((l for l in err.splitlines() if "is not a known key" in l), err)
                raise FeatureMissing(line.split(": ", 2)[-1][:200])
            tail = "\n".join(err.splitlines()[-15:])
            raise SimulationError(f"ldem run {case} failed (exit {p.returncode}):\n{tail}")
        curve = reader(res)
        cost = {"wall_s": round(wall, 2), "cpu_s": round(cpu, 3)}
        with open(os.path.join(d, "cost.json"), "w") as f:
            json.dump(cost, f)
        # written whole, then renamed: a process reading the cache never sees half a curve file
        with tempfile.NamedTemporaryFile(dir=d, suffix=".npz", delete=False) as tmp:
            np.savez(tmp, **curve.to_arrays())
        os.replace(tmp.name, npz)
        # keep the small files, drop the HDF5 of every cached run (the cache needs only the curve)
        for f in ("results.h5", "results.xdmf"):
            try:
                os.remove(os.path.join(res, f))
            except OSError:
                pass
        self.log.append({"run": key, "wall_s": round(wall, 2), "status": "ok", "steps": int(len(curve.load) - 1),
                         "unconverged_steps": curve.unconverged})
        self._note_used({"run": key, "status": "ok", **cost})
        return curve

    def _note_used(self, entry: dict):
        # (one thread at a time per run key: the key's lock is held)
        if entry["run"] not in self._used_keys:
            self._used_keys.add(entry["run"])
            self.used.append(entry)


# Event steps (ldem_loop.py --event-steps): every quasi-static run splits its steps at the bars' peaks
# (quasi_static.event_bars = 1) and converges to EVENT_TOLERANCE, so that a coarse lattice's curve does not
# depend on the increment (validation/quasi_static/event_steps: 1.3 % against 12 % on an L-panel, at 10–30x
# the run time).
EVENT_TOLERANCE = 1e-6


def with_event_steps(text: str) -> str:
    """A builder's case text with event steps: event_bars = 1 and tolerance = EVENT_TOLERANCE in its
    [quasi_static] table (replacing the builder's tolerance)."""
    out, table = [], None
    for line in text.split("\n"):
        head = line.strip()
        if head.startswith("["):
            table = head
        if table == "[quasi_static]" and head.startswith("tolerance") and "=" in head:
            continue
        out.append(line)
        if head == "[quasi_static]":
            out += ["event_bars = 1", f"tolerance = {EVENT_TOLERANCE!r}"]
    if "[quasi_static]" not in (l.strip() for l in out):
        raise ValueError("event steps: the builder's case has no [quasi_static] table")
    return "\n".join(out)


def geometry_variant(g, shape: dict):
    """The built geometry under the shape keys that change it (effects.GEOMETRY_KEYS: a ratio to the declared
    value of a geometry attribute, e.g. the bearing strips' width), a copy; g itself when there are none. A ratio
    of 1 is the geometry as declared (the same case text, the same cached run)."""
    from .effects import GEOMETRY_KEYS, GEOMETRY_VALUES
    edits = {attr: shape[key] for key, attr in GEOMETRY_KEYS.items() if key in shape and shape[key] != 1.0}
    # a value (not a ratio), 0 being the geometry as declared (the notch slot's width in modules)
    values = {attr: shape[key] for key, attr in GEOMETRY_VALUES.items() if key in shape and shape[key] != 0}
    if not edits and not values:
        return g
    import copy
    out = copy.copy(g)
    for attr, ratio in edits.items():
        setattr(out, attr, getattr(g, attr) * ratio)
    for attr, value in values.items():
        setattr(out, attr, value)
    return out


class SpecimenModel:
    """The simulated test of one specimen on a grid of shape parameters, scaled to any E and f_t."""

    def __init__(self, name, builder, geometry, runner: Runner, final_control: float, steps: int,
                 density: float, event_steps: bool = False):
        self.name, self.builder, self.g, self.runner = name, builder, geometry, runner
        self.final_control, self.steps, self.density = final_control, steps, density
        self.event_steps = event_steps

    def _case(self, l_ch: float, shape: dict) -> tuple:
        # a builder's base shape (e.g. the bars' crushing in a compression test) under the effect's own values
        shape = {**self.builder.base_shape, **shape}
        g = geometry_variant(self.g, shape)
        mat = material_toml(l_ch, shape, g, self.density)
        text = self.builder.case_toml(g, f"loop_{self.name}", mat, self.final_control, self.steps)
        if self.event_steps:
            text = with_event_steps(text)
        return text, (lambda d: self.builder.read(d, g))

    def runs_for(self, l_ch: float, shape_grid: dict) -> list:
        """The grid corners around (l_ch, shape) as [(weight, l_ch_node, shape_node)]."""
        x = math.log10(l_ch) / LOG_LCH_STEP
        i0 = math.floor(x)
        axes = [[(1 - (x - i0), ("l_ch", 10 ** (i0 * LOG_LCH_STEP))),
                 (x - i0, ("l_ch", 10 ** ((i0 + 1) * LOG_LCH_STEP)))]]
        fixed = {}
        for key, (value, nodes) in shape_grid.items():
            if nodes is None:             # not interpolated (e.g. a seed, a correlation length)
                fixed[key] = value
                continue
            nodes = np.asarray(nodes, float)
            v = float(np.clip(value, nodes[0], nodes[-1]))
            j = int(np.clip(np.searchsorted(nodes, v) - 1, 0, len(nodes) - 2))
            t = (v - nodes[j]) / (nodes[j + 1] - nodes[j])
            axes.append([(1 - t, (key, float(nodes[j]))), (t, (key, float(nodes[j + 1])))])
        corners = []
        for combo in itertools.product(*axes):
            w = float(np.prod([c[0] for c in combo]))
            if w < 1e-12:
                continue
            shape = dict(fixed)
            lch = None
            for _, (k, v) in combo:
                if k == "l_ch":
                    lch = v
                else:
                    shape[k] = v
            corners.append((w, lch, shape))
        return corners

    def normalised(self, l_ch: float, shape_grid: dict, seeds=(None,)) -> SimCurve | Infeasible:
        """The reference-material curve at l_ch and shape (interpolated; averaged over seeds if given)."""
        corners = []
        for s in seeds:
            for w, lch, shape in self.runs_for(l_ch, shape_grid):
                if s is not None:
                    shape = dict(shape, weibull_seed=s)
                corners.append((w / len(seeds), lch, shape))
        results = self.runner.run_many([self._case(lch, sh) for _, lch, sh in corners])
        for r in results:
            if isinstance(r, Infeasible):
                return r
        load = sum(w * r.load for (w, _, _), r in zip(corners, results))
        ch = {k: sum(w * r.channels[k] for (w, _, _), r in zip(corners, results)) for k in results[0].channels}
        it = np.max([r.iterations for r in results], axis=0)
        # a crack path cannot be interpolated: the path of the corner with the largest weight (first seed)
        path = results[int(np.argmax([w for w, _, _ in corners]))].path
        return SimCurve(load, ch, it, max(r.unconverged for r in results), path)

    def direct(self, E: float, f_t: float, G_f: float, shape: dict, seeds=(None,)):
        """One exact run (no grid, no interpolation) at E, f_t, G_f and plain shape values, averaged over the
        seeds, scaled: what the self-test uses to make synthetic measurements off the cache's grid."""
        l_ch = E * G_f / f_t ** 2
        cases = []
        for s in seeds:
            sh = dict(shape) if s is None else dict(shape, weibull_seed=s)
            cases.append(self._case(l_ch, sh))
        rs = self.runner.run_many(cases)
        for r in rs:
            if isinstance(r, Infeasible):
                return r
        n = SimCurve(sum(r.load for r in rs) / len(rs),
                     {k: sum(r.channels[k] for r in rs) / len(rs) for k in rs[0].channels}, rs[0].iterations,
                     path=rs[0].path)
        b = (f_t / E) / EPS_REF
        return n.scaled((E / E_REF) * b, b)

    def curve(self, E: float, f_t: float, l_ch: float, shape_grid: dict, seeds=(None,), anchor=None,
              base_shape=None):
        """The test at modulus E, tensile strength f_t, brittleness l_ch: scaled from the reference runs.

        anchor: with an effect (a non-empty shape_grid), the brittleness l_ch0 of the base fit. The effect then
        enters as an increment computed there, base(l_ch) + [effect(l_ch0) − base(l_ch0)] (normalised, at equal
        control), so a candidate's refit of all base parameters needs new runs only along the effect's own
        grid at l_ch0, not on the product grid. First order in the change of l_ch the refit makes (the effects
        change the curve's shape, l_ch its scale of brittleness); the report gives the refit's l_ch/l_ch0.
        base_shape: fitted shape parameters of the base model itself (grid entries as shape_grid), part of the
        base curve and under the effect's increment."""
        base_shape = base_shape or {}
        if anchor is not None and shape_grid:
            # the anchor on its nearest grid node: the effect's runs are then exact runs, not interpolated
            # across l_ch (coarse-lattice curves have snap-through drops whose position moves with l_ch)
            anchor = 10 ** (round(math.log10(anchor) / LOG_LCH_STEP) * LOG_LCH_STEP)
            base = self.normalised(l_ch, base_shape)
            eff0 = self.normalised(anchor, {**base_shape, **shape_grid}, seeds)
            base0 = self.normalised(anchor, base_shape)
            for r in (base, eff0, base0):
                if isinstance(r, Infeasible):
                    return r
            n = SimCurve(base.load + eff0.load - base0.load,
                         {k: base.channels[k] + eff0.channels[k] - base0.channels[k] for k in base.channels},
                         np.maximum(base.iterations, eff0.iterations), max(base.unconverged, eff0.unconverged),
                         eff0.path)   # the effect's own crack path (at the anchor's brittleness)
        else:
            n = self.normalised(l_ch, {**base_shape, **shape_grid}, seeds)
        if isinstance(n, Infeasible):
            return n
        a = E / E_REF
        b = (f_t / E) / EPS_REF
        return n.scaled(a * b, b)
