"""Scoring the candidate effects and choosing one, none, or "unexplained structured residual".

Score (cross-validation on the split the dataset states up front, penalised per added parameter):
    score(e) = RMS_held(e) · (1 + PARAMETER_PENALTY · k_e)
with RMS_held the peak-normalised RMS residual on the held-out points of the fit made on the calibration
points, and k_e the number of parameters the effect adds. Cross-validation rather than an information
criterion because the residuals of measured curves are strongly autocorrelated (digitised or averaged
records, lag-1 autocorrelation > 0.9): an AIC/BIC counting every point as independent would reward any
parameter. When the dataset has no held-out points the calibration RMS is used (stated in the report).

An effect is selected if its score beats the base model's by the margin: score(e) < (1 − SELECT_MARGIN)·
score(none), the best such effect. A real missing effect reduces the held-out error by a factor of several
(its signature is systematic); an effect that only bends the fit towards noise or towards another effect's
signature gains a few percent. Then, if the residual of the chosen model is still structured
(metrics.structure: runs test and lag-1 autocorrelation), the report says "unexplained structured residual"
(with no effect selected) or "structured residual remains" (with one).
"""

from __future__ import annotations

PARAMETER_PENALTY = 0.1   # an added parameter must buy back 10 % of the held-out error
SELECT_MARGIN = 0.2       # and the effect must beat the base model by 20 % more


def score(rms_held: float, k: int) -> float:
    return rms_held * (1.0 + PARAMETER_PENALTY * k)


def choose(base_score: float, candidates: list):
    """candidates: list of dicts with 'name', 'score' (None if not available/failed).
    Returns the selected name or None."""
    best = None
    for c in candidates:
        s = c.get("score")
        if s is None:
            continue
        if s < (1.0 - SELECT_MARGIN) * base_score and (best is None or s < best["score"]):
            best = c
    return best["name"] if best else None


def verdict(selected, structured: bool) -> str:
    if selected is None:
        return "unexplained structured residual" if structured else "no effect needed"
    return f"{selected} selected; structured residual remains" if structured else f"{selected} selected"
