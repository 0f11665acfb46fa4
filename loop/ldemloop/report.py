"""report.json, report.md and the pictures (matplotlib, Agg)."""

from __future__ import annotations

import json
import math
import os

import numpy as np

from . import budget, metrics, selection
from .simulate import LOG_LCH_STEP


def fmt_theta(t: dict) -> str:
    return ", ".join(f"{k} = {v:.4g}" if isinstance(v, (int, float)) else f"{k}: {v}" for k, v in (t or {}).items())


def _clean(o):
    """JSON-safe copy: numpy scalars to floats, NaN/inf to None, private keys dropped."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items() if not str(k).startswith("_") and k not in ("y_model", "model_xy")}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (np.floating, float)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    return o


def _strip(ev):
    return None if ev is None else {k: v for k, v in ev.items() if k not in ("y_model", "model_xy")}


def _blocked(base_score, cands, sel):
    """The candidates that pass the score but are not selected, with why: blocked themselves
    (selection.blocks), or behind a better-scoring blocked candidate (selection.choose takes no next in line)."""
    passing = sorted((c for c in cands if selection.passes_score(base_score, c)), key=lambda c: c["score"])
    blocked = {c["name"]: (c["blocked_by"] if "blocked_by" in c else selection.blocks(c)) for c in passing}
    out = []
    for c in passing:
        if c["name"] == sel:
            continue
        why = blocked[c["name"]]
        if not why and blocked[passing[0]["name"]]:
            why = [f"the better-scoring {passing[0]['name']} is blocked, and the next in line is not the best "
                   "explanation of the data"]
        if why:
            out.append({"name": c["name"], "score": c["score"], "blocked_by": why})
    return out


def build(ds, obs, geoms, resolution, mp, start, initial, base, base_eval, base_score, score_part, cands, sel,
          after, after_eval, verdict, runner, wall, flags=None):
    part = "held_out" if score_part == "held_out" else "calibration"
    rep = {
        "dataset": ds.name,
        "kind": ds.kind,
        "metric": f"RMS of (model - measured) / measured peak on the {part.replace('_', '-')} points, "
                  "root of the mean over curves of the mean square",
        "error_initial": initial[f"rms_{part}"] if initial else None,
        "error_before": base_eval[f"rms_{part}"],
        "error_after": after_eval[f"rms_{part}"],
        "errors": {
            "base": {p: base_eval[f"rms_{p}"] for p in ("calibration", "held_out", "whole")},
            "selected": {p: after_eval[f"rms_{p}"] for p in ("calibration", "held_out", "whole")},
        },
        "selected_effects": [sel] if sel else [],
        "verdict": verdict,
        "selection_rule": {"score": f"rms_{part} * (1 + {selection.PARAMETER_PENALTY} * added parameters)",
                           "margin": f"selected only if score < (1 - {selection.SELECT_MARGIN}) * score(none)",
                           "structured": f"runs test z < {metrics.RUNS_Z_STRUCTURED} and lag-1 autocorrelation > "
                                         f"{metrics.LAG1_STRUCTURED} on some curve"},
        "base_score": base_score,
        "known": mp.fixed,
        "fit_parameters": [{"name": p.name, "bounds": [p.lo, p.hi], "start": p.start} for p in mp.free],
        "fitted_base": base["theta"],
        "fit_evaluations": base["evaluations"],
        "candidates": [{k: v for k, v in c.items() if not k.startswith("_")} for c in cands],
        "metrics_initial": _strip(initial),
        "metrics_before": _strip(base_eval),
        "metrics_after": _strip(after_eval),
        "lattice": {"resolution": resolution, "log10_lch_grid_step": LOG_LCH_STEP,
                    "specimens": {s: g.describe() for s, g in geoms.items()}},
        "observations": [{"name": o.name, "specimen": o.specimen, "x": o.x_quantity, "points": int(o.x.size),
                          "calibration_points": int(o.calibration.sum()), "held_out_points": int(o.held_out.sum()),
                          "reference": o.reference_kind, "band": o.has_band} for o in obs],
        "simulations": {"run": len(runner.log), "cache_hits": runner.cache_hits,
                        "infeasible": sum(1 for r in runner.log if r["status"] == "infeasible"),
                        "wall_s_sum": round(sum(r["wall_s"] for r in runner.log), 1),
                        "unconverged_steps_max": max([r.get("unconverged_steps", 0) for r in runner.log] or [0]),
                        "runs_with_unconverged_steps": sum(1 for r in runner.log if r.get("unconverged_steps", 0))},
        "wall_time_s": round(wall, 1),
        "warnings": ds.warnings,
        # what the loop found suspect (selection.annotate): parameters on a bound, an elastic branch the model
        # cannot reach, the lattice's resolution, unconverged runs; and the candidates that pass the score but
        # are not selected, with why
        "flags": flags or [],
        "blocked_candidates": _blocked(base_score, cands, sel),
    }
    if after:
        rep["fitted_after"] = {**after["base_parameters"], **after["raw_parameters"]}
    return _clean(rep)


def _plots(out_dir, obs, initial, before, after, sel):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []
    n = len(obs)
    fig, axes = plt.subplots(2, n, figsize=(5.2 * n, 7.2), squeeze=False)
    for i, o in enumerate(obs):
        ax, axr = axes[0, i], axes[1, i]
        xs = 1e3 * o.x
        if o.has_band:
            ax.fill_between(xs, o.y_lo / 1e3, o.y_hi / 1e3, color="0.85", label="measured band")
        ax.plot(xs, o.y / 1e3, "k.", ms=2, label=f"measured ({o.reference_kind})")
        cal = o.calibration
        if cal.any() and not cal.all():
            ax.plot(xs[cal], o.y[cal] / 1e3, ".", color="tab:orange", ms=2, label="calibration points")
        ax.plot(xs, before["y_model"][i] / 1e3, "-", color="tab:blue", label="model before (base fit)")
        if sel:
            ax.plot(xs, after["y_model"][i] / 1e3, "-", color="tab:red", label=f"model after ({sel})")
        ax.set_xlabel(f"{o.x_quantity} [mm]")
        ax.set_ylabel("load [kN]")
        ax.set_title(f"{o.name} ({o.specimen})", fontsize=9)
        ax.legend(fontsize=7)
        axr.axhline(0, color="0.5", lw=0.8)
        axr.plot(xs, (before["y_model"][i] - o.y) / o.peak, "-", color="tab:blue", label="before")
        if sel:
            axr.plot(xs, (after["y_model"][i] - o.y) / o.peak, "-", color="tab:red", label="after")
        axr.set_xlabel(f"{o.x_quantity} [mm]")
        axr.set_ylabel("residual / peak")
        axr.legend(fontsize=7)
    fig.tight_layout()
    p = os.path.join(out_dir, "curves.png")
    fig.savefig(p, dpi=90)
    plt.close(fig)
    files.append("curves.png")
    return files


def _path_plot(out_dir, paths, sel):
    """crack_path.png: measured path, the broken bars and main simulated crack of the base and chosen model."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    before, after = paths
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, (label, pr) in enumerate((("base", before), (f"with {sel}" if sel else None, after if sel else None))):
        if not label or not pr:
            continue
        for p in pr:
            if not p.get("predicted"):
                continue
            if i == 0:
                m = p["_measured"] * 1e3
                ax.plot(m[:, 0], m[:, 1], "r-", lw=2.5, label=f"measured {p['path']}")
                ax.plot(p["_points"][:, 0] * 1e3, p["_points"][:, 1] * 1e3, ".", color="0.6", ms=2,
                        label="broken bars (base)")
            s = p["_sim"] * 1e3
            ax.plot(s[:, 0], s[:, 1], "k-" if i == 0 else "b--", lw=1.5,
                    label=f"main simulated crack ({label}): mean deviation {p['deviation_mm']['mean']:.1f} mm")
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "crack_path.png"), dpi=120)
    plt.close(fig)
    return "crack_path.png"


def _lattice_error_md(rep) -> list:
    """report.md's "Lattice error" section (run._lattice_error; the budget helper's part), empty without one."""
    le = (rep.get("lattice") or {}).get("error")
    if not le:
        return []
    res = rep["lattice"]["resolution"]
    if le.get("lattice_error") is None:
        return ["## Lattice error", "", f"not estimated: {'; '.join(t['reason'] for t in le.get('tried') or [])}; no "
                "candidate is selected without it.", ""]
    L = ["## Lattice error", "",
         f"{le['lattice_error']:.4f} of the peak on the {le['part'].replace('_', '-')} points ({le['method']}, against "
         f"{le['other_resolution']}); a candidate is selected only if its gain exceeds it.", "",
         f"| base property | {res} | {le['other_resolution']} (l_ch held) | change |", "|---|---|---|---|"]
    for k, v in le["base_properties"].items():
        ch = v.get("relative_change")
        L.append(f"| {k} | {v[res]:.4g} | {'–' if v[le['other_resolution']] is None else format(v[le['other_resolution']], '.4g')} "
                 f"| {'–' if ch is None else format(100 * ch, '+.1f') + ' %'} |")
    return L + [""]


def write(out_dir, rep, obs, initial, before, after, sel, paths=None):
    with open(os.path.join(out_dir, "report.json"), "w") as f:
        json.dump(rep, f, indent=1)
    pics = _plots(out_dir, obs, initial, before, after, sel)
    if paths and paths[0]:
        pics.append(_path_plot(out_dir, paths, sel))
    L = [f"# Loop report: {rep['dataset']} ({rep['kind']})", "",
         f"**Verdict: {rep['verdict']}.** Selected effects: {', '.join(rep['selected_effects']) or 'none'}.", "",
         f"Metric: {rep['metric']}.", ""]
    if rep.get("blocked_candidates") or rep.get("flags"):
        L += ["## Flags", ""]
        for b in rep.get("blocked_candidates") or []:
            L.append(f"- **{b['name']} passes the score ({b['score']:.4f}) but is not selected**: "
                     + "; ".join(b["blocked_by"]) + ".")
        for f in rep.get("flags") or []:
            L.append(f"- {f['message']}.")
        L.append("")
    L += budget.not_finished_md(rep) + _lattice_error_md(rep)
    L += [
         "| | calibration | held-out | whole |", "|---|---|---|---|"]
    for label, key in (("base model (before)", "base"), ("with selected effect (after)", "selected")):
        e = rep["errors"][key]
        L.append(f"| {label} | " + " | ".join("–" if e[p] is None else f"{e[p]:.4f}"
                                              for p in ("calibration", "held_out", "whole")) + " |")
    L += ["", f"error at the dataset's starting values: {rep['error_initial']}", "",
          "## Fitted base parameters", "", f"known: {fmt_theta(rep['known'])}", "",
          f"fitted: {fmt_theta(rep['fitted_base'])} ({rep['fit_evaluations']} objective evaluations)", "",
          "## Candidates", "",
          "| effect | available | parameters | score | held-out RMS | structured | identified by the calibration part "
          "| fitted parameters on a bound |",
          "|---|---|---|---|---|---|---|---|",
          f"| none | yes | – | {rep['base_score']:.4f} | {rep['errors']['base']['held_out']} | "
          f"{rep['metrics_before']['structured']} | | |"]
    for c in rep["candidates"]:
        if c.get("score") is None:
            L.append(f"| {c['name']} | no: {c.get('reason', '')} | | | | | | |")
        else:
            ident = selection.calibration_note(c)
            bounds = "; ".join(f"{f['name']} on its {f['bound']} bound ({'physical: ' if f['physical'] else ''}"
                               f"{f['meaning']})" for f in c.get("bound_flags") or [])
            L.append(f"| {c['name']} | yes | {fmt_theta(c['parameters']) if isinstance(c['parameters'], dict) else c['parameters']} "
                     f"| {c['score']:.4f} | {c['rms_held_out']} | {c['structured']} | {ident} | {bounds} |")
    L += ["", "## Residual structure (base model)", ""]
    for p in rep["metrics_before"]["observations"]:
        s = p["structure"]
        L.append(f"- {p['observation']}: mean {s['mean']:+.4f}, runs {s['runs']} (expected {s['runs_expected']}, "
                 f"z = {s['runs_z']}), lag-1 autocorrelation {s['lag1_autocorrelation']:.3f}, correlation with x "
                 f"{s['correlation_with_x']:+.3f}; " + ", ".join(
                     f"{k}: mean {v['mean']:+.4f}" for k, v in s["where"].items() if v["mean"] is not None))
    if rep.get("paths"):
        L += ["", "## Crack paths (held out)", "", "| model | path | mean deviation [mm] | max [mm] | kink simulated [deg] "
              "| kink measured [deg] | simulated length [mm] | measured length [mm] |", "|---|---|---|---|---|---|---|---|"]
        for label, key in (("base", "base"), ("selected", "selected")):
            for p in rep["paths"][key] or []:
                if p.get("predicted"):
                    L.append(f"| {label} | {p['path']} | {p['deviation_mm']['mean']:.2f} | {p['deviation_mm']['max']:.2f} "
                             f"| {p.get('kink_angle_simulated_deg', float('nan')):.1f} | {p.get('kink_angle_measured_deg', float('nan')):.1f} "
                             f"| {p['simulated_length_mm']:.1f} | {p['measured_length_mm']:.1f} |")
                else:
                    L.append(f"| {label} | {p['path']} | not predicted: {p['reason']} | | | | | |")
        L += ["", f"Kink angle: chord over the first {rep['paths']['base'][0].get('kink_chord_mm', 0):.1f} mm of each "
              "path from the notch direction, counter-clockwise positive. " + rep["paths"]["note"] + "."]
    L += ["", "## Pictures", ""] + [f"![{p}]({p})" for p in pics]
    L += ["", "## Lattice and runs", "", f"resolution {rep['lattice']['resolution']}: " + "; ".join(
        f"{s}: Lc = {g['Lc']:.4g} m, modules {g['modules']}"
        + (f", CMOD gauge {g['cmod_gauge_length']:.4g} m" if g.get("cmod_gauge_length") else "")
        + (f" ({'; '.join(g['notes'])})" if g["notes"] else "") for s, g in rep["lattice"]["specimens"].items()),
          "", f"simulations: {rep['simulations']}; wall time {rep['wall_time_s']} s", ""]
    for s, g in rep["lattice"]["specimens"].items():
        sized = (g.get("run_control") or {}).get("sized_from_fit")
        if sized:   # (run._resize_ramps)
            rc = g["run_control"]
            L += [f"{s}: the load ramp sized from the base fit ({rc['steps']} increments to a normalised control of "
                  f"{rc['final_cmod_normalised']:.4g}): on the ramp sized at the starting values ({sized['starting_steps']} "
                  f"increments to {sized['starting_final_cmod_normalised']:.4g}) the base fit's model peaked at increment "
                  f"{sized['fitted_peak_increment_on_starting_ramp']}, and that fit ("
                  + ", ".join(f"{k} = {v:.4g}" for k, v in sized["fit_on_starting_ramp"].items())
                  + ") was redone on the new ramp.", ""]
    choice = rep["lattice"].get("choice") or {}
    if choice.get("mode") == "auto":
        est = choice["estimated_loop_min"].get(choice["chosen"])
        L += [budget.describe(choice) + f"; measured: {rep['wall_time_s'] / 60.0:.1f} min against the estimated "
              f"{est:g} min.", ""]
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(L))


def write_materials(out_dir, ds, reps: dict, wall: float) -> dict:
    """The report of a dataset of several materials, each run through the loop on its own (run._per_material):
    OUT_DIR/report.json (each material's verdict, selected effects, errors, fitted parameters and the path of its
    own report) and report.md (one row per material). Returns the report dict."""
    rep = {"dataset": ds.name, "kind": ds.kind, "per_material": True,
           "note": "the materials share no parameter: the loop was run on each material's data alone, each with its "
                   "own fit, candidates and verdict (OUT_DIR/<material>/report.json)",
           "materials": {m: {"report": f"{m}/report.json", "verdict": r.get("verdict"),
                             "selected_effects": r.get("selected_effects"), "error_before": r.get("error_before"),
                             "error_after": r.get("error_after"), "fitted_base": r.get("fitted_base"),
                             "flags": [f.get("message") for f in r.get("flags") or []]} for m, r in reps.items()},
           "wall_time_s": round(wall, 1), "warnings": ds.warnings}
    rep = _clean(rep)
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "report.json"), "w") as f:
        json.dump(rep, f, indent=1)

    def e(v):
        return "–" if v is None else f"{v:.4f}"
    L = [f"# Loop report: {ds.name} ({ds.kind}), {len(reps)} materials", "", rep["note"] + ".", "",
         "| material | verdict | selected | error before | error after | fitted base parameters | flags |",
         "|---|---|---|---|---|---|---|"]
    for m, r in rep["materials"].items():
        L.append(f"| [{m}]({m}/report.md) | {r['verdict']} | {', '.join(r['selected_effects'] or []) or 'none'} | "
                 f"{e(r['error_before'])} | {e(r['error_after'])} | {fmt_theta(r['fitted_base'])} | {len(r['flags'])} |")
    L += ["", f"wall time {rep['wall_time_s']} s", ""]
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(L))
    return rep
