"""Initial state of the gap problem (`initial:` section; MODEL.md §2, §4 U1).

ε, ε_d and T_m: numbers or profiles, interpolated at their dof locations (θ = T_m²). `critical: true`
starts each point in the steady state of the drive before t = 0 (`drive.initial_value`, else the
constant value; as the uniform core): rate control γ̇₀ = V(0⁻)/(2L), T_m = f|γ̇₀|,
ε from Eq. (5) (co-rotational) or ε = γ̇₀τ (small strain); stress control takes the largest γ̇₀ with
K(ρ₂)ε^c(γ̇₀) + ηγ̇₀ = Σ(0⁻) rising through Σ inside the yield circle (the fluid branch), else rest. `perturbation` adds seeded uniform noise in
[−a, a] (× the value when relative) to T_m, ε or v (np.random.default_rng(seed): reproducible).
v starts homogeneous, v = 2γ̇ᵢy, with γ̇ᵢ from the drive *before* t = 0 (`drive.initial_value`, else
the constant value): a wall that starts from rest needs a protocol or `initial_value: 0`.
"""

from __future__ import annotations

import numpy as np

from tegap.gap import density, profiles
from tegap.gap.problem import GapProblem
from tegap.gap.residual import point_fields
from tegap.model import elasticity
from tegap.model import steady as model_steady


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
    """(ε, ε_d, θ, γ̇) of the critical state at positions y: at the rate γ̇₀, or the state the stress
    Σ₀ holds (`tegap.model.steady.stress_start`, as the uniform core: the largest rising root inside
    the yield circle, else rest). The law without the gap's θ_reg smoothing (`exact_relaxation`)."""
    m = P.model
    sc = _scales_at(P, y)
    if gd0 is not None:
        gd = np.full(y.shape, gd0)
        e, ed, th = model_steady.critical_strains(m, gd, sc.lam)
        return e, ed, th, gd
    start = model_steady.stress_start(m, sigma0, sc.K, sc.lam)
    gd = np.broadcast_to(start.gamma_dot, y.shape)
    e, ed, th = model_steady.critical_strains(m, gd, sc.lam)
    rest = np.broadcast_to(start.at_rest, y.shape)
    e = np.where(rest, np.broadcast_to(start.eps_rest, y.shape), e)
    ed = np.where(rest, 0.0, ed)
    return e, ed, th, gd


def initial_state(P: GapProblem) -> np.ndarray:
    """y(0) (accumulators 0, E0 filled by the caller)."""
    case = P.case
    ini = case.initial
    lay = P.layout
    m = P.model
    y = np.zeros(lay.n)
    yc = _dof_positions(P, P.cbasis, False)
    yd = _dof_positions(P, P.dbasis, True)
    yt = yd if lay.theta_dg else yc  # θ's dofs: P_k, or ε's DG ones (a local θ, D = 0)
    if P.tbasis is not None:  # a DG P2 θ: its own dofs
        yt = _dof_positions(P, P.tbasis, True)
    L = P.L

    V0 = float(P.drive.value(0.0))
    before = float(P.drive.before)  # the drive for t < 0: `initial_value`, else the constant value
    if ini.critical:  # the steady state of the drive before t = 0, as the uniform core starts
        rate, sigma = (before / (2 * L), None) if P.control == "rate" else (None, before)
        at_eps = _critical(P, yd, rate, sigma)
        # θ at its own dofs: the same points for a discontinuous θ (one scan, not two)
        e, ed = at_eps[:2]
        same = lay.theta_dg and P.tbasis is None
        _, _, th, gdc = at_eps if same else _critical(P, yt, rate, sigma)
        gdi = rate if rate is not None else float(np.mean(gdc))
    else:
        e = profiles.field_value(ini.eps_e, yd)
        ed = profiles.field_value(ini.eps_d, yd)
        tm = profiles.field_value(ini.T_m, yt)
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


def yield_point(P: GapProblem, y: np.ndarray) -> tuple:
    """(lowest yield margin 1 − (ε² + ε_d²)/(K₁/3K₂) (Eq. (18)), its point set, fields there, index)
    over the quadrature points and, at P2, the element ends: a DG P1 strain is largest at an element's
    end, which no Gauss point sees (QA 10b: 51 P2 elements passed the yield circle by 1.1 % at the wall
    without the static-yield stop; 102 stopped). P1's strain is constant in an element."""
    best = None
    order = getattr(P.case.gap, "order", 1)
    for ps in (P.quad,) if order == 1 else (P.quad, P.ends):
        sq = P.scales(ps, y)
        f = point_fields(P, ps, sq, y)
        m = elasticity.yield_margin(f["e"], f["ed"], P.model.K * sq.K, P.model.quartic_K2)
        i = int(np.argmin(m))
        if best is None or m[i] < best[0]:
            best = (float(m[i]), ps, f, i)
    return best
