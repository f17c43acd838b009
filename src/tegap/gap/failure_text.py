"""What a failed gap run's message adds about the state it failed in (`tegap.gap.stepper`): the
rotation a co-rotational run must resolve, a mobile ρ₂ gone below 0, a density law at its zero."""

from __future__ import annotations

import numpy as np

from tegap.gap import density
from tegap.gap.residual import point_fields
from tegap.model import strain


def rotation(P, y) -> str:
    """`tegap.model.strain.rotation_note` over the quadrature points ("" without co-rotation)."""
    if not P.model.material.corotational or y is None or not np.all(np.isfinite(y)):
        return ""
    f = point_fields(P, P.quad, P.scales(P.quad, np.asarray(y, dtype=float)), y)
    return strain.rotation_note(f["gd"], f["g"])


def negative_density(P, y) -> str:
    """A mobile ρ₂ = ∂_yQ below 0 at the failing state ("" otherwise): QA 14a cases3/040, a
    uniform ρ₂ = 1.08 under a rate ramp demixed within 0.014 s to ρ₂ = −0.63 at γ̇ = 1160, and
    IDA said only that its convergence tests failed, naming T_m."""
    if not P.mobile or y is None or not np.all(np.isfinite(y)):
        return ""
    rho2 = P.quad.dQ @ np.asarray(y, dtype=float)
    i = int(np.argmin(rho2))
    if not rho2[i] < 0.0:
        return ""
    return (
        f"; the structure density ρ₂ = ∂_yQ is {rho2[i]:.3g} at y = {P.quad.y[i]:.4g} (< 0, "
        "outside the model): the mobile ρ₂ demixed faster than the steps could follow"
    )


def law_zero(P, zeros: tuple, y: np.ndarray) -> tuple[str, float]:
    """(the reason, where in the gap) for a mobile ρ₂ that took K(ρ₂) or λ(ρ₂) to 0, the nearest of
    `zeros` (`tegap.gap.density.law_zeros`). Measured: the S1 density band with K slope 1.8 (zero at
    ρ₂* = 0.444) and a well at ρ₂ = 0.2 demixed to ρ₂ = 0.14, and without the root ran on to t_end as
    "ok" with E_el < 0, the elastic dissipation −56 and a negative wall stress at a positive V."""
    _, z, y_at, rho2 = density.law_margin(P, zeros, y)
    name, beyond = {
        "K": ("the modulus K(ρ₂)", "the elastic energy and its dissipation are negative"),
        "lambda1": ("the relaxation prefactor λ(ρ₂)", "the relaxation rate 1/τ is negative"),
    }[z.law]
    if z.rho2 < 0.0:  # ρ₂ = ∂_yQ < 0 came first (QA 14a cases3/040's runaway demixing)
        reason = (
            "the structure density ρ₂ = ∂_yQ went below 0 (outside the model), on to "
            f"ρ₂ = {rho2:.4g}, where {name} reached 0 ({z.how} ρ₂* = {z.rho2:.4g}): the mobile "
            "ρ₂ demixed faster than its diffusion could hold it"
        )
    else:
        reason = (
            f"{name} reached 0 (outside the model: beyond it {beyond}) where the mobile "
            f"structure density ρ₂ = {rho2:.4g} reached {z.how} ρ₂* = {z.rho2:.4g}; "
            f"material.density.{z.law} must stay > 0 over the ρ₂ the run reaches (an "
            "exponential law, or a w0 whose wells lie where the law is positive)"
        )
    return reason, y_at
