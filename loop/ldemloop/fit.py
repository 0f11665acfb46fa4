"""The fit: only the properties the dataset marks `fit`, within their bounds, on the calibration part.

Parameters are mapped to the unit cube (log for the material properties, as stated per parameter) and
minimised with scipy's bounded Nelder–Mead from the dataset's starting values (the geometric middle of the
bounds where none is given). The objective is the mean over observations of the mean squared residual
normalised by that observation's peak (each measured curve counts equally, whatever its point count).
Infeasible parameter sets (ldem refuses snap-back bars) get a large objective, never a crash.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from . import metrics
from .effects import Param
from .simulate import Infeasible

# Default search ranges of a `fit` property given without bounds: a factor 3 around its value (a reported
# model or literature value is rarely off by more), else a wide physical range of quasi-brittle solids.
DEFAULT_RANGES = {"young_modulus": (1e9, 1e11), "tensile_strength": (3e5, 3e7), "fracture_energy": (10.0, 3000.0)}
INFEASIBLE = 1e3
# Nelder–Mead stops when the simplex's objective values agree to FATOL (the objective is a squared error
# normalised by the peak: 1e-7 is (0.03 %)², far below the 1 % noise of the self-test) or after MAXFEV.
FATOL = 1e-7
MAXFEV = 220


class ParameterError(Exception):
    pass


@dataclass
class MaterialParams:
    """E, f_t, G_f of one material: each fixed (known) or a fit parameter."""
    fixed: dict
    free: list          # Params, name = property


def material_params(material: dict, name: str) -> MaterialParams:
    fixed, free = {}, []
    for prop in ("young_modulus", "tensile_strength", "fracture_energy"):
        p = material.get(prop)
        if p is not None and p.status == "known":
            fixed[prop] = p.value
            continue
        if p is not None and p.bounds:
            lo, hi = p.bounds
        elif p is not None and p.value:
            lo, hi = p.value / 3, p.value * 3
        else:
            lo, hi = DEFAULT_RANGES[prop]
        start = p.value if (p is not None and p.value and lo < p.value < hi) else math.sqrt(lo * hi)
        free.append(Param(prop, "SI", lo, hi, log=True, start=start))
    return MaterialParams(fixed, free)


class Problem:
    """Observations + one simulated model per specimen + the parameters of the base model and an effect."""

    def __init__(self, observations, models: dict, material: MaterialParams, ctx):
        self.obs = observations
        self.models = models
        self.material = material
        self.ctx = ctx
        self.evaluations = 0

    def parameters(self, effect) -> list:
        return list(self.material.free) + (effect.params(self.ctx) if effect else [])

    def split(self, theta_phys: dict, effect):
        mat = dict(self.material.fixed)
        mat.update({p.name: theta_phys[p.name] for p in self.material.free})
        eff = {p.name: theta_phys[p.name] for p in (effect.params(self.ctx) if effect else [])}
        return mat, eff

    def predict(self, theta_phys: dict, effect):
        """Model ordinate at every observation's points, and the model curves (for plots), or Infeasible."""
        mat, eff = self.split(theta_phys, effect)
        E, ft, gf = mat["young_modulus"], mat["tensile_strength"], mat["fracture_energy"]
        l_ch = E * gf / ft ** 2
        shape = effect.shape(eff, self.ctx) if effect else {}
        seeds = effect.seeds if effect else (None,)
        curves = {}
        for spec, model in self.models.items():
            c = model.curve(E, ft, l_ch, shape, seeds)
            if isinstance(c, Infeasible):
                return c
            curves[spec] = c
        ys, model_xy = [], []
        for o in self.obs:
            c = curves[o.specimen]
            xm, lm = c.channels[o.x_quantity], c.load
            if effect:
                xm, lm = effect.post(o, xm, lm, eff)
            ys.append(metrics.model_at(o.x, xm, lm))
            model_xy.append((xm, lm))
        return ys, model_xy

    def objective_from(self, ys, part: str) -> float:
        tot, n = 0.0, 0
        for o, y in zip(self.obs, ys):
            m = o.calibration if part == "calibration" else (o.held_out if part == "held_out" else np.ones_like(o.calibration))
            if not m.any():
                continue
            tot += float(np.mean(((y[m] - o.y[m]) / o.peak) ** 2))
            n += 1
        return tot / n if n else float("nan")

    def fit(self, effect=None, log=None):
        """Minimise the calibration objective; returns dict(theta, objective, evaluations, converged)."""
        params = self.parameters(effect)
        start = np.array([p.to_unit(p.start if p.start is not None else 0.5 * (p.lo + p.hi)) for p in params])
        start = np.clip(start, 0.02, 0.98)
        evals = [0]
        best = [math.inf, None]

        def phys(u):
            return {p.name: p.from_unit(ui) for p, ui in zip(params, u)}

        def f(u):
            evals[0] += 1
            th = phys(u)
            r = self.predict(th, effect)
            if isinstance(r, Infeasible):
                val = INFEASIBLE
            else:
                val = self.objective_from(r[0], "calibration")
            if val < best[0]:
                best[0], best[1] = val, th
            return val

        # initial simplex: 0.15 of the unit range along each axis (about a factor 2 for a log range of a
        # decade or more): wide enough to leave a poor start, small enough to stay in the feasible region
        simplex = [start]
        for i in range(len(start)):
            s = start.copy()
            s[i] = s[i] + 0.15 if s[i] < 0.5 else s[i] - 0.15
            simplex.append(s)
        res = minimize(f, start, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(start),
                       options={"initial_simplex": np.array(simplex), "fatol": FATOL, "xatol": 1e-3,
                                "maxfev": MAXFEV})
        self.evaluations += evals[0]
        return {"theta": best[1], "objective": best[0], "evaluations": evals[0], "converged": bool(res.success),
                "message": str(res.message)}
