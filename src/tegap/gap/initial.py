"""Initial state of the gap problem (`initial:` section; MODEL.md §2, §4 U1).

ε, ε_d and T_m: numbers or profiles, interpolated at their dof locations (θ = T_m²). `critical: true`
starts each point in the steady state of the drive before t = 0 (`drive.initial_value`, else the
constant value; as the uniform core): rate control γ̇₀ = V(0⁻)/(2L), T_m = f|γ̇₀|,
ε from Eq. (5) (co-rotational) or ε = γ̇₀τ (small strain); stress control takes the largest γ̇₀ with
K(ρ₂)ε^c(γ̇₀) + ηγ̇₀ = Σ(0⁻) (the fluid branch). `perturbation` adds seeded uniform noise in
[−a, a] (× the value when relative) to T_m, ε or v (np.random.default_rng(seed): reproducible).
v starts homogeneous, v = 2γ̇ᵢy, with γ̇ᵢ from the drive *before* t = 0 (`drive.initial_value`, else
the constant value): a wall that starts from rest needs a protocol or `initial_value: 0`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tegap.errors import CaseError
from tegap.gap import density, profiles
from tegap.gap.problem import GapProblem
from tegap.model import relaxation, strain


def _dof_positions(P: GapProblem, basis, owner_inward: bool) -> np.ndarray:
    y = basis.doflocs[0].copy()
    if owner_inward:
        mid = P.mesh.midpoints
        for i in range(basis.element_dofs.shape[0]):
            d = basis.element_dofs[i]
            y[d] = y[d] + 1e-9 * (mid - y[d])
    return y


def _scales_at(P: GapProblem, y: np.ndarray):
    from tegap.gap.problem import _scales

    return _scales(P.model.material, y)


def _critical(P: GapProblem, y: np.ndarray, gd0: float | None, sigma0: float | None):
    """(ε, ε_d, θ, γ̇) of the critical state at positions y."""
    m = P.model
    f = m.material.meso.f
    sc = _scales_at(P, y)

    # the law without the gap's θ_reg smoothing: below θ ≈ θ_reg it acts like n = 2 and makes a
    # spurious low-rate flowing branch (Σ = 9.5 < Kε^c = 10 "flowed" at γ̇ ~ 1e-9 with ε ~ 1e16)
    exact = dataclasses.replace(m.material.relaxation, theta_reg=1e-100)  # derivative finite

    def state(gd):
        th = (f * gd) ** 2
        g, _ = relaxation.rate(th, exact, sc.lam, derivative=False)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.where(g > 0, gd / np.where(g > 0, g, 1.0), 0.0)
        if m.corotational:
            e, ed = strain.critical_state(x)
        else:
            e, ed = x, np.zeros_like(x)
        return e, ed, th

    if gd0 is not None:
        gd = np.full(y.shape, gd0)
    else:
        gd = _stress_rate(P, sc, sigma0, state)
    e, ed, th = state(gd)
    if sigma0 is not None and sigma0 != 0.0:
        # no flowing root (Σ below the flow curve's minimum there): the state at rest holding Σ
        rest = gd == 0.0
        if np.any(rest):
            e_rest = m.resting_strain(sigma0, sc.K)
            e_rest = np.broadcast_to(e_rest, e.shape)
            if not np.all(np.isfinite(e_rest[rest])):
                raise CaseError(
                    f"initial.critical under a stress {sigma0:g}: no flowing steady state, and no "
                    "state at rest holds it (above the static yield stress, Eq. (18))",
                    path="initial.critical",
                    value=True,
                    has_value=True,
                    allowed="a drive before t = 0 (drive.initial_value) a steady state exists for",
                )
            e = np.where(rest, e_rest, e)
            ed = np.where(rest, 0.0, ed)
    return e, ed, th, gd


def _stress_rate(P, sc, sigma0, state) -> np.ndarray:
    """Largest γ̇ ≥ 0 with Kε^c(γ̇) + ηγ̇ = Σ at every point (grid scan, then bisection)."""
    m = P.model
    if sigma0 == 0.0:  # no stress before t = 0: the critical state is rest (ε = 0, T_m = 0)
        return np.zeros(sc.K.shape)
    # 24 decades below the bound |Σ|/η (σ^e ≥ 0 on the flow curve), as the uniform core's
    # `critical_rate` (10 decades missed a creep 12 decades below it, QA 9a); without η (ρ > 0) no bound:
    # 24 decades either side of the meso rate r_m (Σ/K·1e3 was a strain taken for a rate: in hours the
    # flowing state was missed, QA 9a)
    if m.eta > 0:
        top = abs(sigma0) / m.eta
        grid = np.geomspace(top * 1e-24, top, 481)
    else:
        r_m = float(m.material.meso.r_m)
        grid = np.geomspace(r_m * 1e-12, r_m * 1e12, 481)
    # positive rates only: at γ̇ = 0 the state is at rest (any Σ below Kε^c holds), and F's jump there
    # is no root — without one the point has no flowing branch and stays at rest (γ̇ = 0)

    def F(gd):
        e, ed, th = state(gd)
        return m.stress(e, ed, th, sc.K)["sig"] + m.eta * gd - abs(sigma0)

    vals = np.array([F(np.full(sc.K.shape, gv)) for gv in grid])  # (ngrid, npts)
    sgn = np.sign(vals)
    change = (sgn[:-1] <= 0) & (sgn[1:] > 0)
    idx = np.where(change.any(axis=0), change.shape[0] - 1 - np.argmax(change[::-1], axis=0), 0)
    lo, hi = grid[idx], grid[idx + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        neg = F(mid) <= 0
        lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
    gd = np.where(change.any(axis=0), 0.5 * (lo + hi), 0.0)
    return np.sign(sigma0) * gd


def initial_state(P: GapProblem) -> np.ndarray:
    """y(0) (accumulators 0, E0 filled by the caller)."""
    case = P.case
    ini = case.initial
    lay = P.layout
    m = P.model
    y = np.zeros(lay.n)
    yc = _dof_positions(P, P.cbasis, False)
    yd = _dof_positions(P, P.dbasis, True)
    L = P.L

    V0 = float(P.drive.value(0.0))
    before = float(P.drive.before)  # the drive for t < 0: `initial_value`, else the constant value
    if ini.critical:  # the steady state of the drive before t = 0, as the uniform core starts
        if P.control == "rate":
            e, ed, _, _ = _critical(P, yd, before / (2 * L), None)
            _, _, th, _ = _critical(P, yc, before / (2 * L), None)
            gdi = before / (2 * L)
        else:
            e, ed, _, gdd = _critical(P, yd, None, before)
            _, _, th, gdc = _critical(P, yc, None, before)
            gdi = float(np.mean(gdc))
    else:
        e = profiles.field_value(ini.eps_e, yd)
        ed = profiles.field_value(ini.eps_d, yd)
        tm = profiles.field_value(ini.T_m, yc)
        th = tm * tm
        if P.control == "rate":
            gdi = before / (2 * L)
        else:
            sig_e = float(np.mean(m.stress(e, ed, 0.0, 1.0)["sig"])) if len(e) else 0.0
            gdi = (before - sig_e) / m.eta if m.eta > 0 else 0.0
    if P.rho == 0.0 and before != V0:
        # v is algebraic: y(0) only guesses IDA's consistent values, which follow the drive after
        # t = 0 at once. A jump guessed from the pre-jump profile (v = 0 inside, V at the wall) left
        # one element with all of the shear, and IDACalcIC failed at atol 1e-13 (QA 10a, P2)
        if P.control == "rate":
            gdi = V0 / (2 * L)
        elif m.eta > 0:
            gdi += (V0 - before) / m.eta
    v = 2.0 * gdi * yc

    pert = ini.perturbation
    if pert is not None and pert.amplitude > 0:
        rng = np.random.default_rng(pert.seed)
        if pert.field == "T_m":
            tm = np.sqrt(th)
            noise = rng.uniform(-1.0, 1.0, tm.shape) * pert.amplitude
            tm = np.abs(tm + (noise * tm if pert.relative else noise))
            th = tm * tm
        elif pert.field == "eps_e":
            noise = rng.uniform(-1.0, 1.0, e.shape) * pert.amplitude
            e = e + (noise * e if pert.relative else noise)
        else:
            noise = rng.uniform(-1.0, 1.0, v.shape) * pert.amplitude
            v = v + (noise * v if pert.relative else noise)

    y[lay.v] = v
    y[lay.theta] = th
    y[lay.eps] = e
    if len(lay.eps_d):
        y[lay.eps_d] = ed
    y[lay.v_lower] = 0.0
    if P.control == "rate":
        y[lay.v_upper] = V0
    for k, tw in enumerate(P.theta_wall):
        if tw is not None:
            y[lay.theta_nodes[0 if k == 0 else -1]] = tw * tw
    if P.mobile:  # cumulative mass of the initial ρ₂ profile (tegap.gap.density)
        y[lay.Q] = density.initial_Q(P)
    return y
