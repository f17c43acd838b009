"""Absolute tolerances of the gap's unknowns for IDA's error test (`tegap.gap.stepper`).

`time.atol` is in the units of ε (dimensionless) and θ; the velocities get it times a velocity scale
V_ref of the drive (`velocity_scale`), never below the velocity one round-off of the elastic stress
drives across a quasi-static gap (`velocity_roundoff`); the energy bookkeeping gets rtol of the gap's
energy scales (`energy_atol`), except the per-element accumulators of a mobile ρ₂, which keep
`time.atol` (their element's share of `energy_atol` took fewer steps on QA 14a's mobile cases but
let the energy residual grow to 12·rtol: −2.8e-6 → −1.2e-4 at rtol 1e-5).
"""

from __future__ import annotations

import math

import numpy as np

from tegap.config.solver_rules import profile_max, theta_scale
from tegap.gap.problem import GapProblem


def _stress_velocity(P: GapProblem, sigma: float) -> float:
    """The wall velocity a stress drives: L·σ/η, or σ/√(ρK) (the elastic wave's) without η."""
    m = P.model.material
    if m.eta > 0:
        return P.mesh.L * sigma / m.eta
    return sigma / math.sqrt(m.rho * P.model.K) if m.rho > 0 else 0.0


def velocity_scale(P: GapProblem) -> float:
    """V_ref: the drive's largest wall velocity (rate control) or the velocity its largest stress drives
    (stress control: L·Σ_max/η, Σ_max/√(ρK) without η); with no drive the velocity the initial stress
    K·max|ε(0)| drives (L·Kε/η); with nothing at all 1 (nothing moves then). (QA 9a: a stress taken for
    a velocity with η = 0 made the steps depend on the stress unit. With no drive the fixed 1 made v's
    atol depend on the velocity unit: a stopped gap relaxing a 1e-5 pre-strain took 2361 steps in s
    and 2841 in h. L·Kε/η then failed IDACalcIC in every unit; with v's round-off floor
    (`velocity_roundoff`) it runs, step for step alike in s, ms and h, at atol 1e-9 to 1e-16.)"""
    mag = P.drive.magnitude()
    v_ref = mag if P.control == "rate" else _stress_velocity(P, mag)
    if not (np.isfinite(v_ref) and v_ref > 0):  # no drive: the velocity the initial stress drives
        v_ref = _stress_velocity(P, P.model.K * profile_max(P.case.initial.eps_e))
    return v_ref if np.isfinite(v_ref) and v_ref > 0 else 1.0


ROUNDOFF_ULPS = 10.0  # v's tolerance floor in units of the velocity one ulp of stress drives


def velocity_roundoff(P: GapProblem, k_max: float) -> float:
    """The velocity a round-off of the elastic stress drives across a quasi-static gap (ρ = 0, v
    algebraic), times `ROUNDOFF_ULPS`: γ̇ = (σ − σ^e)/η, where σ and σ^e carry ε_mach·σ_ref, so
    v = 2∫γ̇ dy carries ~ 2L·ε_mach·σ_ref/η. σ_ref is the flow stress at the drive's apparent rate
    V_ref/(2L) (`tegap.model.steady.flow_stress`, at every point's K(ρ₂), λ(ρ₂)), but at most K·k_max
    (a strain of order 1: the low-rate branch of a thixotropic flow curve is far above what a band
    holds). A stiff small-strain material (K = 1e7 in the Fig. 1 flow curve, ε ~ 1e-6) has so far
    less round-off than K·ε_mach.

    Measured (the shipped narrow band with D = 0, K/η = 200, L = 40, V = 0.2, atol 1e-13): v's
    atol·V_ref = 2e-14 lies below its round-off (σ_ref = 0.1: 3.6e-12 with the factor 10); IDA's
    error test on v failed at t = 170 / 196 / 54 at 80 / 160 / 640 elements, and every mesh runs to
    t = 400 with the floor, σ = 0.050125000040 (analytic 0.050125). QA 12a: a cap of the floor at
    rtol·V_ref (this function's first form) left small-V and tight-rtol runs failing on v (K/η = 1e4,
    V = 1e-3, rtol 1e-10; a narrow band at rtol 1e-12). The floor is below atol·V_ref on every
    shipped case but the narrow band, and on the benchmark's whole ladder."""
    m = P.model.material
    sig_ref = stress_reference(P, k_max)
    return ROUNDOFF_ULPS * 2.0 * P.mesh.L * sig_ref * np.finfo(float).eps / m.eta


def stress_reference(P: GapProblem, k_max: float) -> float:
    """σ_ref: the flow stress at the drive's apparent rate V_ref/(2L) (`tegap.model.steady.flow_stress`,
    at every point's K(ρ₂), λ(ρ₂)), but at most K·k_max (a strain of order 1)."""
    from tegap.model import steady

    L = P.mesh.L
    K_s, lam_s = np.broadcast_arrays(np.asarray(P.sq.K, float), np.asarray(P.sq.lam, float))
    gd_ref = np.full(K_s.shape, velocity_scale(P) / (2.0 * L))
    with np.errstate(over="ignore", invalid="ignore"):
        flow = np.abs(np.asarray(steady.flow_stress(P.model, gd_ref, K_s, lam_s)))
    sig_ref = P.model.K * k_max
    if flow.size and np.all(np.isfinite(flow)):
        sig_ref = min(sig_ref, float(np.max(flow)))
    return sig_ref


MESO_ENERGY_TERMS = ("dissipated_meso", "flux_lower", "flux_upper")  # in units of C·θ


def energy_atol(P: GapProblem, k_max: float) -> tuple[float, float]:
    """The absolute tolerances of the energy bookkeeping (the accumulators of each dissipation term,
    wall work and wall heat; energy per unit wall area), rtol of the gap's energy scales:
    (mechanical, meso) = (rtol·L·σ_ref, rtol·L·C·θ_s) — an elastic state of strain ~1 at the flow
    stress σ_ref for the work and the mechanical dissipation, the meso-energy of θ's natural scale
    θ_s (`theta_scale`; C the θ capacity, `MaterialModel.capacity`) for the meso dissipation and the
    wall heat (`MESO_ENERGY_TERMS`).

    The accumulators were out of IDA's error test (as IDAS leaves out quadratures), on the view that
    they follow the fields' steps at the fields' order. They do not when the fields are easy: QA 14a
    HIGH-1, an elastic solid held at θ ≡ 0 (Eq. (41)) loading at a constant rate has ε linear in t,
    which BDF1 integrates exactly, so IDA stayed at order 1 with steps up to 0.3 while the wall work
    W = ∫Vσ dt, quadratic in t, took backward Euler's first-order error: work_in 0.3318 for 0.255 and
    an energy residual −0.23 (the fields exact); −0.081 and −0.0082 at max_step 0.1 and 0.01. Now
    0.25500000609 and −2.4e-8 at rtol 1e-6 (test).
    * Why rtol of a scale, not atol's worth (L·σ_ref·atol, a first form): that bound held the
      energy to rtol·|W| wherever W is not tiny, tighter than the fields need on banding transients
      — the bench's transient at 10³ elements, rtol 3e-4, took other steps with a probe error of
      1.5e-4 against 9.9e-5, and its calibration fell to rtol 1e-4 (10⁵ elements: 10.4 s against
      8.3 s). With rtol·L·σ_ref its steps and probe are those of the energy out of the test at every
      rung of the ladder (1e-3 … 1e-4).
    * Why two scales: one L·(σ_ref + C·θ_s) for all let a meso-energy of 2e4 (r_m = 1e-6, QA 14a)
      loosen the work's bound to 0.04: work_in 1.4e-3 off while the normalised residual read 2e-8.
    They are a handful of unknowns (one per term), so IDA's vector work does not grow."""
    rtol, L = P.case.time.rtol, P.mesh.L
    mech = rtol * L * stress_reference(P, k_max)
    meso = rtol * L * P.model.capacity * theta_scale(P.case)
    ok = [x for x in (mech, meso) if np.isfinite(x) and x > 0]
    floor = min(ok) if ok else P.case.time.atol  # η = 0 has no meso capacity (C ∝ η): the other
    return tuple(x if np.isfinite(x) and x > 0 else floor for x in (mech, meso))


def atol_vector(P: GapProblem) -> np.ndarray:
    """Absolute tolerances per unknown: `time.atol` is in the units of ε (dimensionless) and θ; the
    velocities get `atol`·V_ref, V_ref the drive's largest wall velocity (rate control) or L·Σ_max/η
    (stress control).

    Measured (S1 band, 400 P1 elements, V = 40, rtol 1e-6, atol 1e-9): with the same absolute atol on v
    as on ε, IDA's error test on the algebraic velocities of the solid (v is set by ε through
    γ̇ = (σ − Kε)/η, so δv ~ (LK/η)·δε ≫ atol) failed step after step: 11 828 steps, 22 285 Jacobians,
    176 s; with atol·V on v: 743 steps, 45 Jacobians, 0.7 s, the same wall stress to 5e-9 relative and
    an energy residual of 3.6e-8.

    Stress control with quasi-static momentum (ρ = 0, v algebraic): v also gets at least the error that
    the tolerance of ε already allows it, δv = 2L·δσ^e/η with δσ^e = rtol·Σ_max + K·atol. Asking v for
    more made IDA's steps collapse (its error estimate of an algebraic unknown at a thousandth of its
    amplified scale; SUNDIALS' IDASetSuppressAlg, which scikit-sundae does not expose, exists for
    this) and made the consistent initial values fail. Measured: `static-yield.yaml` with solver: gap
    (K/η = 100) at rtol 1e-7: 16 779 steps, 30 704 Jacobians, 18 s → 887, 38, 0.25 s; at its own
    rtol 1e-10: > 5 min → 1.3 s, yield at t = 27.40650748 (uniform core 27.40650744); a stress
    protocol on the gap that failed at t = 0 (IDACalcIC) for some t_end now runs; creep-banding's V
    moved by 9e-11. Not under rate control: there v's test is what keeps γ̇ in a band accurate (the
    wall T_m of the bench transient at rtol 3e-4: probe error 9.9e-5 with it, 4.9e-4 without; with
    rtol·V_ref as v's atol, as the peer has it, the quick bench's P2 transient needed rtol 3e-5 for
    the probe target instead of 1e-4). Without inertia v's atol is never below its round-off
    (`velocity_roundoff`): the narrow band at η = 0.00125 (K/η = 800, rtol 1e-7, atol 1e-13), which
    failed on v at t = 49, now runs.

    The energy bookkeeping (one accumulator per term, wall work and heat: `field == "energy"`) gets
    `energy_atol`: out of the error test it took first-order errors where the fields were easy.
    """
    tm = P.case.time
    a = np.full(P.layout.n, tm.atol)
    if tm.atol_theta is not None:  # θ's own scale (README "Solvers and numerics", QA 8a)
        a[P.layout.field == "theta"] = tm.atol_theta
    m = P.model.material
    mag = P.drive.magnitude()
    v_ref = velocity_scale(P)
    is_v = P.layout.field == "v"
    a[is_v] *= v_ref
    k_max = float(np.max(P.sq.K)) if P.sq.K.size else 1.0
    if m.rho == 0 and m.eta > 0:
        a[is_v] = np.maximum(a[is_v], velocity_roundoff(P, k_max))
    if m.rho == 0 and m.eta > 0 and P.control == "stress":
        implied = 2.0 * P.mesh.L * (tm.rtol * mag + P.model.K * k_max * tm.atol) / m.eta
        if np.isfinite(implied) and implied > 0:
            a[is_v] = np.maximum(a[is_v], implied)
    if not P.layout.acc_per_element:
        lay = P.layout
        mech, meso = energy_atol(P, k_max)
        a[lay.field == "energy"] = mech
        for name in MESO_ENERGY_TERMS:
            idx = lay.acc.get(name, lay.glob.get(name))
            if idx is not None:
                a[idx] = meso
    return a
