"""Elastic strain dynamics with the co-rotational derivative (MODEL.md §2.2; paper Eq. (2), (12), (3a)).

    ∂_t ε   = γ̇ (1 − 2ε_d) − g ε          (co-rotational, Eq. (12))
    ∂_t ε_d = 2 γ̇ ε − g ε_d
    ∂_t ε   = γ̇ − g ε                      (small strain, Eq. (3a); ε_d ≡ 0)

with g = 1/τ and γ̇ = ½∂_y v. All functions are vectorised.
"""

from __future__ import annotations

import numpy as np

ArrayLike = np.ndarray | float


def rates(
    eps: ArrayLike, eps_d: ArrayLike, gamma_dot: ArrayLike, g: ArrayLike, corotational: bool
) -> tuple[np.ndarray, np.ndarray]:
    """(∂_t ε, ∂_t ε_d)."""
    eps = np.asarray(eps, dtype=float)
    if corotational:
        return gamma_dot * (1.0 - 2.0 * eps_d) - g * eps, 2.0 * gamma_dot * eps - g * eps_d
    return gamma_dot - g * eps, np.zeros_like(np.asarray(eps_d, dtype=float) + eps)


def jacobian(
    eps: ArrayLike, eps_d: ArrayLike, gamma_dot: ArrayLike, g: ArrayLike, corotational: bool
) -> dict[str, np.ndarray]:
    """Partials of `rates`: keys 'e_e', 'e_d', 'e_gd', 'e_g' (of ∂_tε) and 'd_e', 'd_d', 'd_gd',
    'd_g' (of ∂_tε_d) with respect to ε, ε_d, γ̇ and g."""
    eps = np.asarray(eps, dtype=float)
    eps_d = np.asarray(eps_d, dtype=float)
    shape = np.broadcast(eps, eps_d, gamma_dot, g).shape
    z = np.zeros(shape)
    one = np.ones(shape)
    g = np.broadcast_to(np.asarray(g, dtype=float), shape)
    gd = np.broadcast_to(np.asarray(gamma_dot, dtype=float), shape)
    if corotational:
        return {
            "e_e": -g.copy(),
            "e_d": -2.0 * gd,
            "e_gd": 1.0 - 2.0 * eps_d + z,
            "e_g": -eps + z,
            "d_e": 2.0 * gd,
            "d_d": -g.copy(),
            "d_gd": 2.0 * eps + z,
            "d_g": -eps_d + z,
        }
    return {
        "e_e": -g.copy(),
        "e_d": z.copy(),
        "e_gd": one,
        "e_g": -eps + z,
        "d_e": z.copy(),
        "d_d": z.copy(),
        "d_gd": z.copy(),
        "d_g": z.copy(),
    }


def critical_state(x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Steady co-rotational state for γ̇τ = x, Eq. (5): ε^c = x/(1+4x²), ε_d^c = 2x²/(1+4x²)."""
    x = np.asarray(x, dtype=float)
    den = 1.0 + 4.0 * x * x
    return x / den, 2.0 * x * x / den


ROTATION_HINT_GTAU = 10.0  # γ̇τ above which the co-rotational rotation is named as the step limit


def rotation_note(gamma_dot: ArrayLike, g: ArrayLike) -> str:
    """Why a co-rotational run may take many steps, or "" (γ̇τ ≤ ROTATION_HINT_GTAU everywhere).

    `rates` rotate (ε, ε_d) at 2γ̇ and relax them at g = 1/τ: eigenvalues ≈ −g ± 2iγ̇. At γ̇τ ≫ 1
    that rotation is lightly damped, the integrator's own local errors keep it ringing at the
    tolerance, and the steps resolve it, about 0.5/(2γ̇) each whatever rtol (QA 14a MED-4, γ̇τ = 76,
    2γ̇ = 3476 /s, uniform core: 32 070 steps to t = 5 at rtol 1e-3, 37 591 at 1e-5, 44 835 at 1e-7;
    max_order 1–3 took more). Takes the point of largest γ̇τ."""
    gd = np.abs(np.atleast_1d(np.asarray(gamma_dot, dtype=float)))
    g = np.broadcast_to(np.atleast_1d(np.asarray(g, dtype=float)), gd.shape)
    ratio = np.where(g > 0, gd / np.where(g > 0, g, 1.0), np.where(gd > 0, np.inf, 0.0))
    i = int(np.argmax(ratio))
    if not ratio[i] > ROTATION_HINT_GTAU:
        return ""
    gt = f"{ratio[i]:.3g}" if np.isfinite(ratio[i]) else "∞"
    return (
        f"; ε and ε_d rotate at 2γ̇ = {2 * gd[i]:.4g} /s with γ̇τ = {gt} (co-rotational, Eq. (12)): "
        "that rotation is lightly damped and the steps resolve it, about 0.5/(2γ̇) each whatever "
        f"rtol, so this run needs ~{4 * gd[i]:.3g} steps per unit time"
    )
