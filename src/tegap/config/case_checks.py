"""Case-level rules of the schema: those that involve several sections (`check_case`, run once the
whole case is built; the per-object rules are `tegap.config.checks`)."""

from __future__ import annotations

import math
import re

from tegap.config import schema as s
from tegap.config.solver_rules import (
    LOCK_IN_MIN_SAMPLES,
    moduli_window_samples,
    runs_on_ode_core,
    theta_zero_fixed_point,
    theta_zero_refusal,
    uniform_blockers,
)
from tegap.errors import CaseError

MAX_NAME_BYTES = 200  # a folder name (255 on common file systems, less a sweep's point_NNN margin)
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+ -]*")


def check_case(case: s.Case) -> None:
    """Rules that involve several sections, in the order a user meets them."""
    _check_name(case)
    _check_momentum(case)
    _check_output_count(case)
    _check_nonnegative(case.initial.T_m, "initial.T_m", "the meso-temperature T_m")
    _check_theta_zero_on_ode_core(case)
    if case.material.density is not None:
        _check_density_range(case.material.density)
    _check_profiles_in_gap(case)
    _check_refinement(case)
    _check_mobile_needs_gap(case)
    _check_flow_curve(case)
    _check_output_window(case)
    _check_solver_choice(case)
    _check_analysis_needs(case)
    _check_theta_space(case)
    _check_mobile_area(case)


def _check_name(case: s.Case) -> None:
    """The name is the default output folder runs/<name>/."""
    if len(case.name.encode("utf-8")) > MAX_NAME_BYTES:
        raise CaseError(
            "the name is the default output folder runs/<name>/, and file systems allow "
            f"{MAX_NAME_BYTES} bytes per folder name",
            path="name",
            value=case.name,
            has_value=True,
            allowed=f"at most {MAX_NAME_BYTES} bytes",
        )
    if not _NAME.fullmatch(case.name) or case.name.endswith(" "):
        raise CaseError(
            "the name is the default output folder runs/<name>/: one folder name, no path",
            path="name",
            value=case.name,
            has_value=True,
            allowed="letters, digits, _ . + - and inner spaces, not starting with '.', '-' or ' '",
        )


def _check_momentum(case: s.Case) -> None:
    """Quasi-static momentum (ρ = 0) needs η > 0 to fix v; stress control needs η > 0 for γ̇."""
    m = case.material
    gap = case.gap
    if case.solver == "gap" or gap is not None:
        if m.rho == 0 and m.eta == 0:
            raise CaseError(
                "a gap run with rho = 0 (quasi-static momentum) needs eta > 0, otherwise v is "
                "undetermined",
                path="material.eta",
                value=m.eta,
                has_value=True,
                allowed="eta > 0, or rho > 0",
            )
    if case.drive.control == "stress" and m.eta == 0 and m.rho == 0:
        raise CaseError(
            "stress control needs eta > 0 (γ̇ = (Σ − σ^e)/η)",
            path="material.eta",
            value=m.eta,
            has_value=True,
            allowed="> 0",
        )


def _check_profiles_in_gap(case: s.Case) -> None:
    """Profiles in y need a gap, and their positions lie in it."""
    m = case.material
    L = case.gap.L if case.gap is not None else None
    profiles: list[tuple[str, s.Profile]] = []
    if m.density is not None:
        profiles.append(("material.density.profile", m.density.profile))
    for name in ("eps_e", "eps_d", "T_m"):
        val = getattr(case.initial, name)
        if isinstance(val, s.Profile):
            profiles.append((f"initial.{name}", val))
    for path, prof in profiles:
        if prof.type != "uniform" and L is None:
            raise CaseError(
                "a profile in y needs a gap: section (gap.L)", path=path, allowed="type: uniform"
            )
        if L is not None:
            for key, y in _profile_positions(prof):
                if not 0 <= y <= L:
                    raise CaseError(
                        "position outside the gap",
                        path=f"{path}.{key}",
                        value=y,
                        has_value=True,
                        allowed=f"0 ≤ y ≤ L = {L:g}",
                    )


def _check_refinement(case: s.Case) -> None:
    """Refinement centres lie in the gap, and the refined mesh stays below MAX_ELEMENTS."""
    gap = case.gap
    if gap is not None:
        estimate = float(gap.elements)
        for i, r in enumerate(gap.refine):
            if not 0 <= r.y <= gap.L:
                raise CaseError(
                    "refinement centre outside the gap",
                    path=f"gap.refine[{i}].y",
                    value=r.y,
                    has_value=True,
                    allowed=f"0 ≤ y ≤ {gap.L:g}",
                )
            # each window splits the elements it covers (about elements·width/L, compounding)
            estimate *= 1.0 + (r.factor - 1) * min(r.width, gap.L) / gap.L
            if estimate > s.MAX_ELEMENTS:
                raise CaseError(
                    f"with this refinement the mesh has about {estimate:.3g} elements (a run of "
                    "that size needs tens of GB)",
                    path=f"gap.refine[{i}].factor",
                    value=r.factor,
                    has_value=True,
                    allowed=f"elements after refinement ≤ {s.MAX_ELEMENTS:.0e}",
                )


def _check_mobile_needs_gap(case: s.Case) -> None:
    """A mobile ρ₂ moves in y."""
    m = case.material
    gap = case.gap
    if m.density is not None and m.density.mode == "mobile" and gap is None:
        raise CaseError("a mobile density needs a gap: section", path="material.density.mode")


def _check_flow_curve(case: s.Case) -> None:
    """A flow curve is rate controlled, with a rate list it can hold."""
    if case.flow_curve is not None:
        if case.drive.control != "rate":
            raise CaseError(
                "a flow curve is rate controlled",
                path="drive.control",
                value=case.drive.control,
                has_value=True,
                allowed="rate",
            )
        fc = case.flow_curve
        if fc.rates.log is not None and fc.to is None:
            raise CaseError("a log-spaced flow curve needs 'to'", path="flow_curve.to")
        if fc.rates.every is not None:
            raise CaseError("rates take list, log or count", path="flow_curve.rates.every")
        n_rates = (
            fc.rates.count
            if fc.rates.count is not None
            else (fc.rates.log.count if fc.rates.log is not None else 0)
        )
        if n_rates > s.MAX_OUTPUT_TIMES:
            key = "count" if fc.rates.count is not None else "log.count"
            raise CaseError(
                "too many rates (one steady state or dwell each)",
                path=f"flow_curve.rates.{key}",
                value=n_rates,
                has_value=True,
                allowed=f"at most {s.MAX_OUTPUT_TIMES:.0e} rates",
            )
        if fc.method == "transient" and fc.dwell is None:
            raise CaseError(
                "a transient flow curve needs 'dwell', the time held at each rate",
                path="flow_curve.dwell",
                allowed="a time > 0 (several relaxation times τ at the slowest rate)",
            )


def _check_output_window(case: s.Case) -> None:
    """Output times lie in [0, t_end]."""
    if case.output.times.list is not None and case.output.times.list[-1] > case.time.t_end:
        raise CaseError(
            "output time after time.t_end",
            path="output.times.list",
            value=case.output.times.list[-1],
            has_value=True,
            allowed=f"≤ {case.time.t_end:g}",
        )
    if case.output.times.log is not None and case.output.times.log.from_ >= case.time.t_end:
        raise CaseError(
            "log output must start before time.t_end",
            path="output.times.log.from",
            value=case.output.times.log.from_,
            has_value=True,
            allowed=f"< time.t_end = {case.time.t_end:g}",
        )


def _check_solver_choice(case: s.Case) -> None:
    """`solver: uniform` only for a case that does not vary in y."""
    blockers = uniform_blockers(case)
    if case.solver == "uniform" and blockers:
        raise CaseError(
            "solver: uniform needs a case that does not vary in y; this one has "
            + ", ".join(blockers),
            path="solver",
            value=case.solver,
            has_value=True,
            allowed="auto | gap, or remove what varies in y",
        )


def _check_mobile_area(case: s.Case) -> None:
    """A mobile ρ₂ keeps A constant."""
    m = case.material
    if m.density is not None and m.density.mode == "mobile" and m.density.A_slope != 0.0:
        raise CaseError(
            "a mobile density with A(ρ₂) non-constant is not implemented: T_m = s_m/A would need "
            "its own θ equation (−2θA′∂_tρ₂/A, r_m and D depending on ρ₂)",
            path="material.density.A_slope",
            value=m.density.A_slope,
            has_value=True,
            allowed="0 with mode: mobile",
        )


def _profile_positions(p: s.Profile) -> list[tuple[str, float]]:
    out = []
    for key in ("y0", "y1", "y2"):
        if getattr(p, key) is not None:
            out.append((key, getattr(p, key)))
    if p.y is not None:
        out += [("y", p.y[0]), ("y", p.y[-1])]
    return out


def _check_nonnegative(value: float | s.Profile, path: str, what: str) -> None:
    if isinstance(value, s.Profile):
        pairs = [(f"{path}.{k}", v) for k, v in s.profile_levels(value)]
    else:
        pairs = [(path, value)]
    for where, v in pairs:
        if v < 0:
            raise CaseError(
                f"{what} must be ≥ 0", path=where, value=v, has_value=True, allowed="≥ 0"
            )


def _check_density_range(d: s.Density) -> None:
    """ρ₂ ≥ 0 and K(ρ₂), λ(ρ₂) > 0 over the profile's range (MODEL.md §2.6; a law is linear,
    exponential or piecewise linear, so its extremes on [min ρ₂, max ρ₂] are at the ends or the knots)."""
    path = "material.density.profile"
    _check_nonnegative(d.profile, path, "the structure density ρ₂")
    levels = [v for _, v in s.profile_levels(d.profile)]
    lo, hi = min(levels), max(levels)
    for name, law in (("K", d.K), ("lambda1", d.lambda1)):
        lpath = f"material.density.{name}"
        if law.law == "linear":  # tables are > 0 by the schema, exponentials always
            for rho2 in (lo, hi):
                scale = 1.0 + law.slope * (rho2 - 1.0)
                if not scale > 0:
                    raise CaseError(
                        f"{name}(ρ₂) = {name}·(1 + slope·(ρ₂ − 1)) must be > 0; at ρ₂ = {rho2:g} "
                        f"(a level of {path}) the factor is {scale:g}",
                        path=f"{lpath}.slope",
                        value=law.slope,
                        has_value=True,
                        allowed=f"1 + slope·(ρ₂ − 1) > 0 for ρ₂ in [{lo:g}, {hi:g}]",
                    )


def _check_theta_space(case: s.Case) -> None:
    """`gap.theta_space: discontinuous` is the local θ of D = 0 (no diffusion form between elements,
    no node for a wall T_m, and the mobile ρ₂ rows are built for a continuous θ)."""
    if case.gap is None or case.gap.theta_space != "discontinuous":
        return
    m = case.material
    why = None
    if m.meso.D != 0.0:
        why = f"material.meso.D = {m.meso.D:g} couples θ between elements"
    elif m.meso.wall_T_m.lower is not None or m.meso.wall_T_m.upper is not None:
        why = "material.meso.wall_T_m sets θ at a wall node"
    elif m.density is not None and m.density.mode == "mobile":
        why = "a mobile density is built for a continuous θ"
    elif case.gap.theta_mass != "auto":
        why = f"gap.theta_mass = {case.gap.theta_mass} is the mass of a continuous θ"
    if why is not None:
        raise CaseError(
            f"a discontinuous θ is the local θ of D = 0; {why}",
            path="gap.theta_space",
            value="discontinuous",
            has_value=True,
            allowed="auto | continuous here",
        )


def _check_output_count(case: s.Case) -> None:
    """At most MAX_OUTPUT_TIMES frames (fuzzing: every: 1e-300 or count: 1e11 passed `check` and
    then failed in the run with "Maximum allowed size exceeded" / a 745 GiB allocation)."""
    o = case.output.times
    if o.every is not None:
        key, n = "every", case.time.t_end / o.every
    elif o.count is not None:
        key, n = "count", float(o.count)
    elif o.log is not None:
        key, n = "log.count", float(o.log.count)
    else:
        return
    if n > s.MAX_OUTPUT_TIMES:
        value = o.every if key == "every" else int(n)
        raise CaseError(
            f"{n:.3g} output times (each one a history row, and on the gap a VTU file)",
            path=f"output.times.{key}",
            value=value,
            has_value=True,
            allowed=f"at most {s.MAX_OUTPUT_TIMES:.0e} output times"
            + (
                f" (every ≥ t_end/{s.MAX_OUTPUT_TIMES:.0e} = {case.time.t_end / s.MAX_OUTPUT_TIMES:.3g})"
                if key == "every"
                else ""
            ),
        )


def _check_theta_zero_on_ode_core(case: s.Case) -> None:
    """The ODE core solves for ln θ under stress control (MODEL.md §6), so it cannot start at θ = 0:
    without T₁ it starts at the θ a 1e-8 fraction of the initial rate heats (harmless: the source
    f²γ̇² fills θ at once), but at the unstable fixed point of Eq. (41) that seed alone decides
    whether the material fluidizes (QA 7: Σ = 1 on an aging material fluidized to γ̇ = 0.87 where
    the exact solution keeps T_m = 0 and flows at 0.476). Refused rather than answered by the seed."""
    if case.drive.control != "stress" or not theta_zero_fixed_point(case):
        return
    if not runs_on_ode_core(case):
        return
    raise theta_zero_refusal("initial.T_m", 0.0)


def _check_moduli_samples(case: s.Case, period: float) -> None:
    """The lock-in projection of `analysis.moduli` needs LOCK_IN_MIN_SAMPLES output times in its window
    (QA 14a MED-1: 6 output times over 4 periods ran, then left `need at least 4 samples`)."""
    inside, used, _, resolved = moduli_window_samples(case)
    if inside >= LOCK_IN_MIN_SAMPLES and resolved:
        return
    every = period / 20.0
    why = (
        f"only {inside} fall there: it needs at least {LOCK_IN_MIN_SAMPLES}"
        if inside < LOCK_IN_MIN_SAMPLES
        else f"the {inside} there sit at the same two phases, which cannot tell cos ωt from sin ωt"
    )
    raise CaseError(
        f"analysis.moduli projects the last {used:g} periods of the drive (2π/ω = {period:g}) on "
        f"the first harmonic from the output times, but {why}",
        path="output.times",
        allowed=f"output times every ≤ {used * period / LOCK_IN_MIN_SAMPLES:.4g} in the last "
        f"periods; 20 per period resolve the cycle (every: {every:.4g})",
    )


def _check_analysis_needs(case: s.Case) -> None:
    """Analyses that cannot work on this case are bad input, not a run with an error inside."""
    an = case.analysis
    for name in ("wave", "moduli"):
        if getattr(an, name) is not None and case.drive.oscillation is None:
            raise CaseError(
                f"analysis.{name} measures the response at the drive's frequency, but the drive "
                "has no oscillation",
                path=f"analysis.{name}",
                allowed="drive.oscillation: {amplitude, omega, ...}, or no " + f"analysis.{name}",
            )
    m = case.material
    if an.wave is not None and m.rho == 0 and m.strain_diffusion == 0:
        raise CaseError(
            "analysis.wave fits a travelling shear wave, but with rho = 0 (quasi-static momentum, "
            "σ uniform across the gap) and no strain diffusion nothing travels: v(y) follows the "
            "wall at once (QA 7c: a 'phase speed' of 1.5e15 was reported)",
            path="analysis.wave",
            allowed="material.rho > 0 (S4, Eq. (62)), or no analysis.wave",
        )
    osc = case.drive.oscillation
    if osc is not None and (an.wave is not None or an.moduli is not None):
        period = 2.0 * math.pi / osc.omega
        if case.time.t_end < period:
            raise CaseError(
                f"the run (t_end = {case.time.t_end:g}) is shorter than one period 2π/ω = "
                f"{period:g} of the drive: no response at ω to measure",
                path="time.t_end",
                value=case.time.t_end,
                has_value=True,
                allowed=f"≥ {period:g} (the analysis uses the last periods of the run)",
            )
        if an.moduli is not None:
            _check_moduli_samples(case, period)
    if an.wave is not None and an.wave.window is not None and case.gap is not None:
        a, b = an.wave.window
        if not 0.0 <= a < b <= case.gap.L:
            raise CaseError(
                "the wave fit window must lie in the gap, start before it ends",
                path="analysis.wave.window",
                value=list(an.wave.window),
                has_value=True,
                allowed=f"[start, end] with 0 ≤ start < end ≤ L = {case.gap.L:g}",
            )
    dl = an.decay_length
    if dl is None or case.gap is None:
        return
    # an interface on a wall is a decay from a wall source (meso.wall_T_m into a resting gap: QA 16
    # L4, refused before although the analysis measures it), into the gap
    if dl.interface is not None and not 0.0 <= dl.interface <= case.gap.L:
        raise CaseError(
            "the interface must lie in the gap (on a wall: the decay from a wall source)",
            path="analysis.decay_length.interface",
            value=dl.interface,
            has_value=True,
            allowed=f"0 ≤ interface ≤ L = {case.gap.L:g}",
        )
    outward = {0.0: "lower", float(case.gap.L): "upper"}.get(dl.interface)
    if outward is not None and dl.side == outward:
        raise CaseError(
            f"an interface on the {outward} wall has no {outward} side: the decay runs into the gap",
            path="analysis.decay_length.side",
            value=dl.side,
            has_value=True,
            allowed=f"{'upper' if outward == 'lower' else 'lower'} or auto",
        )
    if dl.window is None:
        return
    y_i = dl.interface
    if y_i is None and case.material.density is not None:
        steps = [y for key, y in _profile_positions(case.material.density.profile) if key == "y0"]
        if case.material.density.profile.type in ("step", "tanh") and steps:
            y_i = steps[0]
    if y_i is None:
        return  # the interface is found in the solution (a γ̇ band edge): checked by the analysis
    L = case.gap.L
    extent = {"lower": y_i, "upper": L - y_i}
    reach = extent[dl.side] if dl.side in extent else max(extent.values())
    if dl.window[1] > reach:
        where = f"the {dl.side} side" if dl.side in extent else "either side"
        raise CaseError(
            f"the fit window reaches {dl.window[1]:g} from the interface at y = {y_i:g}, but "
            f"{where} of it is only {reach:g} long (gap.L = {L:g})",
            path="analysis.decay_length.window",
            value=list(dl.window),
            has_value=True,
            allowed=f"[start, end] with end ≤ {reach:g}",
        )
