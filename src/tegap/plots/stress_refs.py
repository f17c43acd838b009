"""Reference rates drawn on stress-controlled uniform figures, from the run's own material.

* the steady state the final stress Σ_f holds (MODEL.md U8, viscosity bifurcation): the flowing root of
  the flow curve σ(γ̇) = σ^e(ε^c(γ̇)) + ηγ̇ = Σ_f (Eq. (5), `tegap.model.steady.stress_start`), or rest;
* for one stress jump Σ_i → Σ_f from a critical start (`initial.critical` with `drive.initial_value`,
  MODEL.md U9, Sec. "Stress Jumps"): the rate before the jump γ̇_i; the rate right after it,
  γ̇_i + (Σ_f − Σ_i)/η (ε and T_m continuous, MODEL.md §6); and the end of the fast stage, Eq. (39):
  with T_m still at T_i, ε̇ = 0 in Eq. (49) gives γ̇₂ = Σ_f/(η + Kτ(T_i)), which for 1/τ = λ₁T_m is
  the paper's γ̇₂ = γ̇_i Σ_f/Σ_i (small strain, linear elasticity only).

The case dict is the run's resolved case.yaml; a case this cannot read gets no lines (logged).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

KINDS = ("steady", "before", "after", "fast")


def _model(case: Mapping[str, Any]):
    from tegap.config import case_from_dict
    from tegap.model.material import MaterialModel, uniform_density_material

    typed = case_from_dict(dict(case))
    return typed, MaterialModel(uniform_density_material(typed.material))


def steady_rate(mm, sigma: float) -> float:
    """|γ̇| of the steady state the stress Σ holds (0 at rest, NaN outside the yield circle)."""
    from tegap.model import steady

    start = steady.stress_start(mm, sigma)
    if np.isfinite(float(start.outer_radius)):
        return float("nan")
    return abs(float(start.gamma_dot))


def stress_references(case: Mapping[str, Any] | None) -> list[tuple[str, float, str]]:
    """(kind, γ̇, label) of each reference line of a uniform stress-controlled run, kind one of
    `KINDS` (see the module docstring); [] for any other run."""
    if not case:
        return []
    try:
        typed, mm = _model(case)
        return _lines(typed, mm)
    except Exception as exc:  # a figure never fails a run: no lines, and why
        log.info("no reference rates on the stress figure: %s", exc)
        return []


def _lines(typed, mm) -> list[tuple[str, float, str]]:
    d = typed.drive
    if d.control != "stress" or d.protocol is not None or d.oscillation is not None:
        return []
    sig_f = float(d.value)
    out = []
    gd_f = steady_rate(mm, sig_f)
    if gd_f > 0:
        out.append(("steady", gd_f, f"steady state at Σ = {sig_f:g} (flow curve): γ̇ = {gd_f:.5g}"))
    sig_i = d.initial_value
    if not typed.initial.critical or sig_i is None or float(sig_i) == sig_f:
        return out
    sig_i = float(sig_i)
    gd_i = steady_rate(mm, sig_i)
    if not gd_i > 0:
        return out
    out.append(("before", gd_i, f"before the jump (Σᵢ = {sig_i:g}): γ̇ᵢ = {gd_i:.5g}"))
    if mm.eta > 0:
        gd_0 = gd_i + (sig_f - sig_i) / mm.eta
        out.append(("after", gd_0, f"right after it, γ̇ᵢ + ΔΣ/η = {gd_0:.5g}"))
    linear = typed.material.elasticity.law == "linear"
    if linear and not mm.corotational:
        theta_i = (mm.material.meso.f * gd_i) ** 2
        inv_tau = float(np.asarray(mm.inv_tau(theta_i, derivative=False)[0]))
        gd_2 = sig_f / (mm.eta + mm.K / inv_tau)
        out.append(("fast", gd_2, f"end of the fast stage, Eq. (39): γ̇₂ = {gd_2:.5g}"))
    return out
