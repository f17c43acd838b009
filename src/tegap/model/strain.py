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
