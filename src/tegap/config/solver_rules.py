"""Which solver a valid case runs on, the defaults that depend on it, and notes on valid input that may
not mean what it says (`case_notes`, printed by `tegap check` and kept in summary.json)."""

from __future__ import annotations

import dataclasses
import math

from tegap.config import density_notes
from tegap.config import schema as s
from tegap.config.profile_values import field_value
from tegap.config.raw import UNIFORM_GAP_ELEMENTS, UNIFORM_GAP_L
from tegap.errors import CaseError


def _uniform_value(value: float | s.Profile) -> float | None:
    """The number of a uniform initial value (a float or a `type: uniform` profile), else None."""
    if isinstance(value, s.Profile):
        return value.value if value.type == "uniform" else None
    return float(value)


def theta_zero_fixed_point(case: s.Case) -> bool:
    """T_m(0) = 0 (uniform, not a critical start) with the aging meso law, Eq. (41): θ = 0 is then a
    fixed point that shear makes unstable, ∂θ/∂t ≈ r_m f²γ̇²θ/T₁² for θ ≪ T₁²."""
    fc = case.flow_curve  # steady: steady states solved for; transient: starts from this state
    return (
        case.material.meso.T1 is not None
        and not case.initial.critical
        and (fc is None or fc.method == "transient")
        and _uniform_value(case.initial.T_m) == 0.0
    )


def theta_zero_refusal(path: str, value) -> CaseError:
    """The refusal of a stress-controlled start at T_m = 0 with Eq. (41) on the uniform core: given
    (`initial.T_m: 0`), or a critical start at rest (QA 11b: that one ran from the seed, γ̇(20) =
    3.3e-3, where the gap kept θ = 0 and crept at 3.5e-10)."""
    return CaseError(
        "T_m = 0 with material.meso.T1 (Eq. (41)) is a fixed point that shear makes unstable (θ "
        "grows at r_m f²γ̇²/T₁²); the uniform core solves for ln θ under stress control and would "
        "have to seed θ > 0, and the seed alone would decide whether the material fluidizes",
        path=path,
        value=value,
        has_value=True,
        allowed="T_m > 0 (the value decides when the material fluidizes), or solver: gap (θ "
        "stays exactly 0 there unless round-off perturbs it)",
    )


def discontinuous_theta(case: s.Case) -> bool:
    """Whether the gap's θ is discontinuous (`gap.theta_space`: ε's DG P0 at P1, DG P2 at P2). With
    D = 0 Eq. (8) is local: θ jumps where γ̇ does (a material contrast, a band edge), which a
    continuous θ cannot follow: it carries the heating into the next element across the jump, and
    the flow spreads 2–3 elements (QA 11a: a λ band under stress, wall velocity +8.5 / 4.3 / 2.1 % at 40 / 80 / 160 P1
    elements against a cell-centred reference that is mesh-independent; 19.42952 with the DG θ at all
    three). `auto`: discontinuous where D = 0, no wall T_m is given (a Dirichlet θ needs a node), ρ₂
    is frozen or absent (the mobile Q rows are built for a P_k θ), and `gap.theta_mass` is left at
    auto (a chosen P1 mass asks for the continuous θ it applies to). P1: a DG P0 θ, element by element
    the local ODE with a diagonal mass. P2: a DG P2 θ (`GapProblem.tbasis`) lumped by Simpson as the
    continuous P2 θ is: a diagonal positive mass (θ ≥ 0 at its nodes) and the heating collocated at
    the nodes, exact for P2's γ̇² (the budget closes). Measured: on eight smooth D = 0 flows it
    agrees with the continuous θ to 1e-7 (QA 12b's cases: the continuous θ is at ~3e-7 of an
    independent reference there, where a DG P1 θ with a trapezoid mass was only at h², 1e-4 at 40
    elements); across jumps it does not leak: a λ band V = 19.42952 on any mesh (the continuous θ
    20.98 / 20.44 / 19.94 at 10 / 20 / 40 elements, 59–135 s), the S1 band at D = 0 σ = 0.155208,
    d = 7.5 (continuous: 0.1278, 16.8), the narrow band the analytic 0.050125 (continuous:
    0.050128), the nonlocal step in 0.4 s (continuous: a stall at t = 3.6)"""
    g = case.gap
    choice = g.theta_space if g is not None else "auto"
    if choice != "auto":
        return choice == "discontinuous"
    m = case.material
    walls = m.meso.wall_T_m.lower is not None or m.meso.wall_T_m.upper is not None
    mobile = m.density is not None and m.density.mode == "mobile"
    mass_chosen = g is not None and g.theta_mass != "auto"
    return m.meso.D == 0.0 and not walls and not mobile and not mass_chosen


def material_jumps(case: s.Case) -> list[str]:
    """The moduli that jump with a frozen `step` or `band` density profile (K, lambda1), or []."""
    d = case.material.density
    if d is None or d.mode != "frozen" or d.profile.type not in ("step", "band"):
        return []
    return [
        name
        for name, law in (("K", d.K), ("lambda1", d.lambda1))
        if not (law.law in ("linear", "exponential") and law.slope == 0.0)
    ]


def case_notes(case: s.Case) -> list[str]:
    """Physics a valid case may not mean (printed by `tegap check`, logged and kept in
    summary.json `notes` by a run)."""
    notes = []
    m = case.material
    if m.rho > 0 and runs_on_ode_core(case) and case.gap is None:
        notes.append(
            f"material.rho = {m.rho:g} has no effect in uniform shear (homogeneous flow: ∂σ/∂y = 0, "
            "no inertia); give a gap: section to resolve inertia across a gap"
        )
    if m.rho > 0 and case.gap is None and not runs_on_ode_core(case):
        notes.append(
            f"material.rho = {m.rho:g} on the gap solver without a gap: section: inertia acts "
            f"across the uniform limit's L = {UNIFORM_GAP_L:g} (V = 2γ̇L), so the result depends "
            "on that L and differs from the uniform core's; give a gap: section to choose it"
        )
    if case.solver == "auto" and case.gap is None and case.flow_curve is None:
        blockers = uniform_blockers(case)
        if blockers:
            notes.append(
                "a uniform-form case (no gap: section) that varies in y runs on the gap solver "
                f"on L = {UNIFORM_GAP_L:g} with {UNIFORM_GAP_ELEMENTS} P1 elements, drive.value "
                f"as γ̇ (V = 2γ̇L), because of {', '.join(blockers)}; give a gap: section to choose "
                "the gap and its mesh"
            )
    d = case.drive
    at_rest = d.control == "rate" and d.value == 0 and d.protocol is None and not d.initial_value
    if theta_zero_fixed_point(case) and not (at_rest and d.oscillation is None):
        notes.append(
            "initial.T_m = 0 with material.meso.T1: θ = 0 is a fixed point of Eq. (41) that shear "
            "makes unstable (θ grows at r_m f²γ̇²/T₁²): θ stays 0 only as long as nothing perturbs "
            "it, and a perturbation below round-off would fluidize the material"
        )
        if m.corotational and m.relaxation.law != "constant" and not runs_on_ode_core(case):
            # QA 10a: 82 s, then IDA's step limit, with a message about θ's round-off
            notes.append(
                "with T_m ≡ 0 the relaxation rate 1/τ(T_m) is 0: a co-rotational elastic solid, "
                "σ = (K/2)·sin 2γ, which softens past γ = π/4; on the gap that softening has no "
                "length scale and localizes on the mesh, so expect a slow failure (IDA's step "
                "limit) soon after σ's peak; give T_m > 0 to let the material flow"
            )
    if case.initial.critical and d.initial_value is None and d.value is None:
        # QA 11b: a stress protocol started silently in the steady state of Σ = 0
        what = "a protocol" if d.protocol is not None else "an oscillation"
        rest = "rest (ε = 0, T_m = 0)"
        notes.append(
            f"initial.critical with {what} and no drive.initial_value starts in the steady state "
            f"of the drive before t = 0, which is 0 here: {rest}; give drive.initial_value for the "
            "steady state of another drive"
        )
    notes += _tolerance_notes(case)
    notes += density_notes.mobile(case)
    notes += density_notes.tables(case)
    notes += _eps_d_notes(case)
    notes += _theta_space_notes(case)
    notes += _local_theta_contrast_notes(case)
    notes += _wall_theta_jump_notes(case)
    notes += _moduli_sampling_notes(case)
    return notes


LOCK_IN_MIN_SAMPLES = 4  # the projection on {1, cos ωt, sin ωt} needs one sample more than 3
HARMONIC_SAMPLES_PER_PERIOD = 7  # the 3rd harmonic (I3/I1) needs more than 6 per period


def moduli_window_samples(case: s.Case) -> tuple[int, float, float, bool]:
    """(output times in `analysis.moduli`'s lock-in window, the whole periods it spans, output times
    per period there, whether they resolve the first harmonic): the window `tegap.analysis.moduli`
    takes — the last `periods` periods, at most the record, floored to whole periods (half-open:
    (t_end − span, t_end]); resolved: {1, cos ωt, sin ωt} at those times has full rank (two samples
    per period, at 0 and π, do not)."""
    import numpy as np

    from tegap.drive import output_times

    t_end = case.time.t_end
    period = 2.0 * math.pi / case.drive.oscillation.omega
    t = output_times(case.output.times, t_end)
    want = min(case.analysis.moduli.periods, (t_end - float(t[0])) / period)
    used = float(math.floor(want + 1e-9)) if want >= 1.0 - 1e-9 else want
    tw = t[t > t_end - used * period * (1.0 - 1e-9)]
    phase = 2.0 * math.pi * tw / period
    basis = np.stack([np.ones_like(tw), np.cos(phase), np.sin(phase)], axis=1)
    resolved = tw.size >= 3 and np.linalg.matrix_rank(basis) == 3
    return int(tw.size), used, tw.size / used, bool(resolved)


def _moduli_sampling_notes(case: s.Case) -> list[str]:
    if case.analysis.moduli is None or case.drive.oscillation is None:
        return []
    inside, used, per_period, resolved = moduli_window_samples(case)
    if inside < LOCK_IN_MIN_SAMPLES or not resolved or per_period >= HARMONIC_SAMPLES_PER_PERIOD:
        return []
    return [
        f"output.times gives {per_period:.3g} output times per period in analysis.moduli's window "
        f"({inside} over {used:g} periods): G′ and G″ come from them, a nonlinear response's "
        f"higher harmonics alias into them, and I3/I1 is aliased below {HARMONIC_SAMPLES_PER_PERIOD} "
        "per period; 20 or more per period resolve the cycle"
    ]


def wall_theta_jumps(case: s.Case) -> list[tuple[str, float, float]]:
    """(wall, wall T_m, initial T_m there) for each wall whose `material.meso.wall_T_m` differs from
    the initial T_m at that wall (beyond 1e-9 relative): θ jumps there at t = 0."""
    g = case.gap
    L = g.L if g is not None else UNIFORM_GAP_L
    out = []
    for wall, y in (("lower", 0.0), ("upper", L)):
        t_w = getattr(case.material.meso.wall_T_m, wall)
        if t_w is None:
            continue
        t_0 = float(field_value(case.initial.T_m, [y])[0])
        if abs(t_0 - t_w) > 1e-9 * max(abs(t_0), abs(t_w)):
            out.append((wall, float(t_w), t_0))
    return out


def initial_theta_jumps(case: s.Case) -> bool:
    """The initial T_m jumps somewhere: a step or band profile with unequal levels, or a wall T_m
    unlike the initial T_m at its wall (`wall_theta_jumps`)."""
    p = case.initial.T_m
    if getattr(p, "type", None) == "step" and p.left != p.right:
        return True
    if getattr(p, "type", None) == "band" and p.inside != p.outside:
        return True
    return bool(wall_theta_jumps(case))


def _wall_theta_jump_notes(case: s.Case) -> list[str]:
    """A wall T_m unlike the initial T_m at that wall: θ jumps there at t = 0 (QA 14a MED-2)."""
    if runs_on_ode_core(case):
        return []
    D = case.material.meso.D
    notes = []
    for wall, t_w, t_0 in wall_theta_jumps(case):
        carry = (
            "with D = 0 nothing carries it into the gap (θ is local): the wall node alone holds it"
            if D == 0
            else f"only the θ diffusion (D = {D:g}) carries it in, through a layer √(D·t) thinner "
            "than an element at first"
        )
        notes.append(
            f"material.meso.wall_T_m.{wall} = {t_w:g} but initial.T_m there is {t_0:g}: θ jumps at "
            f"the {wall} wall at t = 0 and {carry}; P1 lumps θ's mass then (`gap.theta_mass: auto`: "
            "the consistent mass went below 0 or took 10× the steps), and P2 may crawl (QA 14a: "
            "D ≤ 0.01, 100 000 steps); an initial T_m that meets the wall value (e.g. a tanh "
            "profile) starts smoothly"
        )
    return notes


def _local_theta_contrast_notes(case: s.Case) -> list[str]:
    """D = 0 makes θ local (Eq. (8) at each point), so it jumps where a material contrast makes γ̇
    jump. A continuous θ (P2, or chosen: `gap.theta_space`, `theta_mass`, a wall T_m) carries the
    heating across the contrast: the next element on the other side fluidizes and the flow spreads
    2–3 elements into it, first order in h (`discontinuous_theta`)."""
    m = case.material
    d = m.density
    if m.meso.D != 0.0 or d is None or d.mode != "frozen" or runs_on_ode_core(case):
        return []
    if discontinuous_theta(case):  # θ jumps with the material: no leak
        return []
    varies = material_jumps(case)
    if not varies:
        return []
    g = case.gap
    if m.meso.wall_T_m.lower is not None or m.meso.wall_T_m.upper is not None:
        remedy = "a wall T_m needs the continuous θ: refine at the jumps and check by refinement"
    elif g is not None and g.theta_mass != "auto":
        remedy = "drop gap.theta_mass (auto) for the local θ, the default at D = 0"
    else:  # an explicit continuous θ
        remedy = "gap.theta_space: auto gives the local θ (a DG θ) at D = 0"
    return [
        f"material.meso.D = 0 with a {d.profile.type} density profile ({' and '.join(varies)} "
        "jump with ρ₂): θ is local and jumps with the flow there, but this θ is continuous, so "
        "the flow spreads 2–3 elements across each jump — a first-order mesh error (a λ band: "
        f"wall velocity +8.5 / 4.3 / 2.1 % at 40 / 80 / 160 P1 elements); {remedy}"
    ]


def _theta_space_notes(case: s.Case) -> list[str]:
    """A decay length is a diffusion length, which D = 0 does not have (QA 11c)."""
    out = []
    if case.analysis.decay_length is not None and case.material.meso.D == 0.0:
        out.append(
            "analysis.decay_length measures the nonlocal length √(D/r_m) of θ's decay away from a "
            "band; with material.meso.D = 0 θ is local and has none: expect a null length (θ "
            "'does not decay', or 'no interface' when no band or ρ₂ step is there to measure from)"
        )
    return out


def _eps_d_notes(case: s.Case) -> list[str]:
    """Co-rotational ε_d ≥ ½ at t = 0: the factor 1 − 2ε_d of Eq. (12) is then ≤ 0, so shear lowers ε
    (every steady state has ε_d = 2x²/(1+4x²) < ½, Eq. (5)); valid input, but outside the regime the
    second-order expansion of the paper describes."""
    m = case.material
    if not m.corotational or case.initial.critical:
        return []
    v = case.initial.eps_d
    levels = [b for _, b in s.profile_levels(v)] if isinstance(v, s.Profile) else [float(v)]
    top = max(levels)
    if not top >= 0.5:
        return []
    return [
        f"initial.eps_d reaches {top:g} ≥ ½: the factor 1 − 2ε_d of Eq. (12) is ≤ 0 there, so shear "
        "lowers ε (every steady state has ε_d < ½, Eq. (5)); the co-rotational expansion is taken "
        "beyond its range"
    ]


def held_theta_floor(case: s.Case) -> float:
    """The least θ a gap holds with T_m prescribed at both walls: θ_w/cosh(L/2ℓ), ℓ = √(D/r_m), the
    middle of D∂²θ = r_m θ between walls at θ_w = min T_w² (heating only adds to it); 0 otherwise.
    QA 13a: T_m held at 0.5 by both walls with D = 100 got the note that T_m is resolved only to 0.24
    of (f·γ̇_ref)² = 1.7e-7, where θ ≈ 0.25 everywhere."""
    m, g = case.material, case.gap
    lo, hi = m.meso.wall_T_m.lower, m.meso.wall_T_m.upper
    if g is None or lo is None or hi is None or not m.meso.D > 0 or not m.meso.r_m > 0:
        return 0.0
    half = 0.5 * g.L / math.sqrt(m.meso.D / m.meso.r_m)
    return min(lo, hi) ** 2 / math.cosh(half) if half < 700.0 else 0.0


def _tolerance_notes(case: s.Case) -> list[str]:
    """`time.atol` is one number for ε (dimensionless) and θ = T_m² (units of θ): in units where θ is
    small it resolves θ only to a large fraction of its scale (QA 8a: the shear-wave case's T_m_mean
    was 4e-4 off at rtol 1e-6, 5.5e-5 with T_m in other units)."""
    tm = case.time
    if case.drive.control == "stress" and runs_on_ode_core(case):
        return []  # the ODE core carries ln θ there (dimensionless): atol_theta has no effect (QA 9a)
    a_theta = tm.atol_theta if tm.atol_theta is not None else tm.atol
    held, drive_scale = held_theta_floor(case), theta_scale(case)
    scale = max(drive_scale, held)
    what = "the walls' θ_w/cosh(L/2ℓ)" if held > drive_scale else "(f·γ̇_ref)²"
    # above rtol·θ_s the absolute tolerance, not rtol, sets θ's accuracy at its own scale (QA 9a: a
    # threshold of 1e-4·θ_s missed 300× rtol effects; rtol·θ_s is silent on every shipped case)
    if a_theta <= tm.rtol * scale:
        return []
    key = "time.atol_theta" if tm.atol_theta is not None else "time.atol"
    return [
        f"{key} = {a_theta:g} is θ = T_m²'s absolute tolerance, and θ's scale here is "
        f"{what} = {scale:.3g}: T_m is resolved only to ~{math.sqrt(a_theta / scale):.2g} of its "
        f"scale where θ is small; give time.atol_theta (e.g. {1e-8 * scale:.3g}) to resolve it "
        "(time.atol stays the tolerance of ε)"
    ]


def uniform_blockers(case: s.Case) -> list[str]:
    """What makes a case vary in y (empty: the ODE core can run it, MODEL.md §3), each as the key
    path that does it."""
    m = case.material
    out = []
    if m.rho > 0 and case.gap is not None:
        out.append("material.rho > 0 (inertia across the gap)")
    if m.density is not None and m.density.mode == "mobile":
        out.append("material.density.mode: mobile")
    elif m.density is not None and m.density.profile.type != "uniform":
        out.append(f"material.density.profile.type: {m.density.profile.type}")
    for wall in ("lower", "upper"):
        if getattr(m.meso.wall_T_m, wall) is not None:
            out.append(f"material.meso.wall_T_m.{wall}")
    if case.initial.perturbation is not None:
        out.append("initial.perturbation")
    for k in ("eps_e", "eps_d", "T_m"):
        val = getattr(case.initial, k)
        if isinstance(val, s.Profile) and val.type != "uniform":
            out.append(f"initial.{k}.type: {val.type}")
    if case.drive.control == "stress" and case.drive.wall_mass > 0:
        out.append("drive.wall_mass > 0")
    for name in ("band_width", "decay_length", "wave"):
        if getattr(case.analysis, name) is not None:
            out.append(f"analysis.{name} (a profile analysis)")
    return out


# θ_reg of the power-law smoothing (relative error (1 − n/2)θ_reg/θ, slope θ_reg^{n/2−1} at θ = 0).
# ODE core: 1e-60 is exact to round-off for θ > 1e-44, and CVODE takes the same steps on every shipped
# uniform case (black-box QA: 1e-16 put a power-law flow curve +29 % off at γ̇ = 1e-8 and −90 % at 1e-10,
# and kept a state at rest that Eq. (51) fluidizes from T_m = 1e-9). Gap: the solid's θ → 0 makes the
# slope matter — 1e-24 took 4.3x the steps of 1e-16 on the nonlocal-fluidization case at P2.
# The gap's is relative to θ's scale in the case's units, `theta_scale` (QA 8a: an absolute 1e-16 put a
# slow power-law flow +0.75 % off written in ms and +65 % with another T_m unit), and 1e-20 of it: under
# stress control θ_s = (fΣ/η)² bounds θ from above, and a creep at x·Σ/η is off by ~(1 − n/2)·1e-20/x²
# in 1/τ (QA 9a: x = 1e-8 decayed ×0.02 in 10 s at 1e-16·θ_s; 1.5e-4 now). Steps of nonlocal-
# fluidization at P2: 1319 (1e-16·θ_s), 1408 (1e-20), 3812 (1e-24), 2217 (1e-30); at P1 1217 → 1247.
THETA_REG_UNIFORM = 1e-60
THETA_REG_GAP = 1e-20


def _drive_magnitude(drive: s.Drive) -> float:
    """max |drive| over the protocol (`tegap.drive.DriveSignal.magnitude` from the config)."""
    vals = [drive.value, drive.initial_value]
    for seg in drive.protocol or ():
        vals += [seg.value, seg.ramp_to]
    if drive.oscillation is not None:
        vals.append(abs(drive.oscillation.mean) + abs(drive.oscillation.amplitude))
    return max((abs(float(v)) for v in vals if v is not None), default=0.0)


def profile_max(p) -> float:
    """max |value| of a number or a `Profile` (its levels; 0 for an empty table)."""
    if isinstance(p, (int, float)):
        return abs(float(p))
    vals = [getattr(p, k, None) for k in ("value", "left", "right", "inside", "outside")]
    nums = [abs(float(v)) for v in vals if isinstance(v, (int, float))]
    nums += [abs(float(v)) for v in (vals[0] if isinstance(vals[0], (list, tuple)) else ())]
    return max(nums, default=0.0)


def theta_scale(case: s.Case) -> float:
    """θ = T_m²'s natural scale in the case's units: (f·γ̇_ref)², γ̇_ref the drive's rate scale —
    max|V|/(2L) under rate control with a gap section, max|γ̇| without one, max|Σ|/η under stress
    control (the `tegap.gap.problem.rate_scale` of the run) —; without a drive K·max|ε(0)|/η, else the
    largest initial T_m²; else 1. A default that is a number of θ must be a multiple of this to mean the same in any units."""
    mag = _drive_magnitude(case.drive)
    eta = float(case.material.eta)
    if case.drive.control == "stress":
        rate = mag / eta if eta > 0 else 0.0
    else:
        rate = mag / (2.0 * case.gap.L) if case.gap is not None else mag
    if not (rate > 0 and math.isfinite(rate)) and eta > 0:
        # no drive: the rate at which the initial elastic stress K·max|ε| relaxes through η (QA 9a:
        # a stopped gap relaxing a pre-strain got an absolute θ_reg, +1.2 % in σ written in ms)
        rate = float(case.material.K) * profile_max(case.initial.eps_e) / eta
    fr = float(case.material.meso.f) * rate
    theta = fr * fr  # (a product overflows to inf where ** raised: Σ = 1e300)
    if not (theta > 0 and math.isfinite(theta)):
        tm = profile_max(case.initial.T_m)
        theta = tm * tm
    return theta if theta > 0 and math.isfinite(theta) else 1.0


def runs_on_ode_core(case: s.Case) -> bool:
    """The case runs on the uniform ODE core (the rule of `tegap.run.choose_solver`)."""
    if case.flow_curve is not None or case.solver == "uniform":
        return True
    return case.solver == "auto" and case.gap is None and is_uniform(case)


def resolve_defaults(case: s.Case) -> s.Case:
    """Defaults that depend on the solver the case runs on (shown resolved by `tegap check`)."""
    r = case.material.relaxation
    if r.theta_reg is not None:
        return case
    reg = THETA_REG_UNIFORM if runs_on_ode_core(case) else THETA_REG_GAP * theta_scale(case)
    mat = dataclasses.replace(case.material, relaxation=dataclasses.replace(r, theta_reg=reg))
    return dataclasses.replace(case, material=mat)


def is_uniform(case: s.Case) -> bool:
    """True when nothing varies in y: the ODE core can run it (MODEL.md §3)."""
    return not uniform_blockers(case)
