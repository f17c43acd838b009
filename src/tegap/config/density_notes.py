"""`tegap check` notes on a structure density's laws (valid input that may not mean what it says)."""

from __future__ import annotations

from tegap.config import schema as s


def mobile(case: s.Case) -> list[str]:
    """A linear law p(ρ₂) = p·(1 + slope·(ρ₂ − 1)) is checked > 0 over the initial profile's levels
    (`checks._check_density_range`); a mobile ρ₂ moves (Onsager diffusion, MODEL.md §2.6), and where
    its factor's zero ρ₂* = 1 − 1/slope lies at ρ₂ ≥ 0 outside those levels, a run that takes ρ₂
    there has K ≤ 0 or λ ≤ 0 (λ tables are clamped and exponentials positive: no zero), and stops
    there (a root, `tegap.gap.density.law_zeros`). A K table is read as a C¹ cubic for a mobile ρ₂
    (`tegap.gap.density.smooth_table_scale`): said, with its linear extension beyond the table."""
    d = case.material.density
    if d is None or d.mode != "mobile":
        return []
    levels = [v for _, v in s.profile_levels(d.profile)]
    lo, hi = min(levels), max(levels)
    out = []
    for name, law in (("K", d.K), ("lambda1", d.lambda1)):
        if law.law != "linear" or law.slope == 0.0:
            continue
        zero = 1.0 - 1.0 / law.slope
        if zero >= 0.0 and not lo <= zero <= hi:  # a zero at 0 too: ρ₂ dips to it (QA 18 LOW-3)
            side = "below" if zero < lo else "above"
            out.append(
                f"material.density.{name}: the factor 1 + slope·(ρ₂ − 1) (slope {law.slope:g}) is 0 "
                f"at ρ₂ = {zero:.4g}, {side} the initial levels [{lo:g}, {hi:g}] but within a mobile "
                f"ρ₂'s reach: beyond it {name}(ρ₂) ≤ 0, outside the model, and a run that takes ρ₂ "
                "there stops at it (exit 3)"
            )
    if d.K.law == "table":
        xs = [a for a, _ in d.K.table]
        out.append(
            "material.density.K: a mobile ρ₂ reads the table as the monotone C¹ cubic through its "
            f"points (PCHIP), extended linearly with its end slopes below {min(xs):g} and above "
            f"{max(xs):g}; μ₂ takes K′(ρ₂), which the piecewise-linear reading of a frozen ρ₂ makes "
            "jump at every knot (a ρ₂ that reaches one is held there and the run crawls, QA 15); a run "
            "whose ρ₂ takes the extension to 0 stops there (exit 3)"
        )
    return out


def tables(case: s.Case) -> list[str]:
    """A K or λ table gives the modulus or prefactor itself, unlike the linear and exponential laws,
    which multiply material.K or the relaxation's prefactor (QA 17 F8: K = 1 and K = 2 gave identical
    runs, and check said nothing); a frozen ρ₂ (and every λ table) holds the end values beyond the
    table, a mobile ρ₂'s K table extends linearly (`mobile`)."""
    d = case.material.density
    if d is None:
        return []
    out = []
    base = {"K": ("material.K", case.material.K), "lambda1": ("the relaxation's prefactor", None)}
    for name, law in (("K", d.K), ("lambda1", d.lambda1)):
        if law.law != "table":
            continue
        what, value = base[name]
        given = f" = {value:g}" if value is not None else ""
        beyond = (
            ""
            if name == "K" and d.mode == "mobile"
            else f"; beyond [{min(a for a, _ in law.table):g}, {max(a for a, _ in law.table):g}] "
            "the end values hold (clamped)"
        )
        out.append(
            f"material.density.{name}: a table gives {name}(ρ₂) itself, not a factor: {what}{given} "
            f"does not scale it (the linear and exponential laws multiply it){beyond}"
        )
    return out
