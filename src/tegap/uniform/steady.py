"""Steady (critical) states of the uniform equations and the initial state of a run.

The critical state at rate γ̇ (Eq. (5)): θ = f²γ̇² (Eq. (8) at rest), x = γ̇τ(θ) with 1/τ from the material's
law, and (co-rotational) ε = x/(1+4x²), ε_d = 2x²/(1+4x²) — or ε = x in small strain (Eq. (3a)).
`steady_state` polishes it by Newton on F(y) = 0 with the analytic Jacobian of `UniformSystem`
(rate control), accepting a step only while the scaled residual decreases (the closed form is usually
already at round-off). Stress control takes the steady state Σ holds from `tegap.model.steady.stress_start`
(the largest rising root of σ(γ̇) = σ^e(ε^c(γ̇)) + ηγ̇ = Σ inside the yield circle, else rest), as the gap.
"""

from __future__ import annotations

import numpy as np

from tegap.config.solver_rules import theta_zero_refusal
from tegap.model import steady as model_steady
from tegap.model import strain as strain_law
from tegap.model.material import MaterialModel

# stress control solves for ln θ: T_m = 0 with γ̇(0⁺) = 0 starts at T_m = 1e-15 of the drive's rate
# scale f·max|Σ|/η (θ = 1e-30 in the case's units, whatever they were, before QA 8a), else at 1e-15
THETA_FLOOR = 1e-30


def _num(v) -> float:
    """A uniform initial value (number or `Profile(type='uniform')`)."""
    if isinstance(v, (int, float)):
        return float(v)
    return float(v.value if v.value is not None else 0.0)


def critical_strains(mm: MaterialModel, gamma_dot: float) -> tuple[float, float, float, float]:
    """(ε^c, ε_d^c, θ, ½ − ε_d^c) of the steady state at rate γ̇ (Eq. (5), θ = f²γ̇²); the complement
    is 1/(2(1 + 4x²)), free of cancellation."""
    f = mm.material.meso.f
    theta = (f * gamma_dot) ** 2
    if gamma_dot == 0.0:
        return 0.0, 0.0, 0.0, 0.5
    g = float(mm.inv_tau(theta)[0])
    x = gamma_dot / g
    if mm.corotational:
        e, ed = strain_law.critical_state(x)
        return float(e), float(ed), theta, 0.5 / (1.0 + 4.0 * x * x)
    return x, 0.0, theta, 0.5


def steady_state(system, gamma_dot: float, iters: int = 6) -> tuple[np.ndarray, float]:
    """Rate-control steady state as a fixed point: closed form + Newton (state block only).

    Returns (y, relative residual max_i|F_i| / (g·max_j|y_j|), g = 1/τ): the floor is round-off of the
    largest terms (the c-equation of a γ̇τ ≫ 1 state cancels terms of size g/2 by construction).
    """
    mm = system.mm
    e, ed, th, comp = critical_strains(mm, gamma_dot)
    y = system.pack(e, ed, th, None, comp)
    if gamma_dot == 0.0:
        return y, 0.0
    ns = system.lay.n_state
    g = float(mm.inv_tau(th)[0])

    def resid(v: np.ndarray) -> float:
        scale = max(float(np.max(np.abs(v[:ns]))), 1e-300)
        return float(np.max(np.abs(system.rhs(0.0, v)[:ns])) / (g * scale))

    r = resid(y)
    for _ in range(iters):
        F = system.rhs(0.0, y)[:ns]
        J = system.jac(0.0, y)[:ns, :ns]
        try:
            step = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            break
        y_new = y.copy()
        y_new[:ns] += step
        r_new = resid(y_new)
        if not r_new < r:
            break
        y, r = y_new, r_new
    return y, r


def initial_state(case, system) -> np.ndarray:
    """y(0): `initial.critical` → the steady state of the drive before t = 0 (Eq. (5), θ = f²γ̇²);
    otherwise the given ε, ε_d, T_m. Stress control: γ̇ is set by the caller from Σ(0⁺)."""
    mm = system.mm
    ini = case.initial
    if ini.critical:
        before = float(system.drive.before)
        start = model_steady.stress_start(mm, before) if system.lay.stress else None
        gd = float(start.gamma_dot) if start is not None else before
        e, ed, th, comp = critical_strains(mm, gd)
        if start is not None and bool(start.at_rest) and before != 0.0:
            e, ed, th, comp = float(start.eps_rest), 0.0, 0.0, None
    else:
        e, ed, tm = _num(ini.eps_e), _num(ini.eps_d), _num(ini.T_m)
        th = tm * tm
        gd, comp = 0.0, None
    if not mm.corotational:
        ed = 0.0
    if system.lay.stress:
        # ln θ and q = γ̇/T_m need θ > 0: a start from T_m = 0 under a stress Σ begins at the meso-
        # temperature a 1e-8 fraction of the initial rate (Σ − σ^e)/η would heat (T_m = 1e-8 f|γ̇₀|),
        # so q starts at 1e8 rather than 1e15 (which overflowed CVODE's trial steps).
        f = mm.material.meso.f
        sig_e = float(mm.stress(e, ed, th)["sig"])
        gd0 = (float(system.drive.value(0.0)) - sig_e) / mm.eta if mm.eta > 0 else 0.0
        top = f * system.drive.magnitude() / mm.eta if mm.eta > 0 else 0.0
        floor = THETA_FLOOR * top * top if top > 0 else THETA_FLOOR
        floor = max(floor, 1e-300)  # ln θ needs θ > 0: a Σ of 1e-185 underflowed it to 0
        if (
            not th > 0
        ):  # only a start from T_m = 0 is seeded: a given T_m > 0 is kept (QA 9b: the seed
            # replaced T_m = 1e-12 by 1e-7 and, with Eq. (41), fluidized a material that stays at rest)
            if ini.critical and mm.material.meso.T1 is not None:  # (given T_m = 0: config refuses)
                raise theta_zero_refusal("initial.critical", True)
            th = max(floor, (1e-8 * f * gd0) ** 2)
    return system.pack(e, ed, th, gd, comp)
