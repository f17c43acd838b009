"""Meso-temperature dynamics in θ = T_m² (MODEL.md §2.4; paper Eq. (6), (8), (41)).

    ∂_t θ = D ∂²_y θ − r_m h(θ) (θ − f² γ̇²),   h = 1 (Eq. (8)),  h = θ/(θ + T₁²) (aging, Eq. (41))

`local_rate` is the reaction part (all but the diffusion). A = 2β/r_m, β = 2η/f² (MODEL.md §2.7).
"""

from __future__ import annotations

import numpy as np

ArrayLike = np.ndarray | float


def local_rate(
    theta: ArrayLike,
    gamma_dot: ArrayLike,
    r_m: float,
    f: float = 1.0,
    T1: float | None = None,
    derivatives: bool = True,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(−r_m h (θ − f²γ̇²), its θ-derivative, its γ̇-derivative); the derivatives None when
    `derivatives` is False (a residual)."""
    theta = np.asarray(theta, dtype=float)
    gd = np.asarray(gamma_dot, dtype=float)
    drive = theta - f * f * gd * gd
    if T1 is None:
        val = -r_m * drive
        if not derivatives:
            return val, None, None
        return val, np.full(np.broadcast(theta, gd).shape, -r_m), 2.0 * r_m * f * f * gd + 0 * theta
    den = theta + T1 * T1
    h = theta / den
    val = -r_m * h * drive
    if not derivatives:
        return val, None, None
    dh = T1 * T1 / den**2
    return val, -r_m * (dh * drive + h), 2.0 * r_m * f * f * gd * h


def heating_weight(theta: ArrayLike, T1: float | None) -> np.ndarray:
    """h(θ): the fraction of the viscous heating that reaches θ (1 except for Eq. (41))."""
    theta = np.asarray(theta, dtype=float)
    if T1 is None:
        return np.ones_like(theta)
    return theta / (theta + T1 * T1)


def beta(eta: float, f: float) -> float:
    """β = 2η/f² so that the viscous heating 2ηγ̇² feeds ½Aθ exactly (MODEL.md §2.7)."""
    return 2.0 * eta / (f * f)


def capacity(eta: float, f: float, r_m: float) -> float:
    """A = 2β/r_m: the meso energy density is ½Aθ."""
    return 2.0 * beta(eta, f) / r_m


def jump_solution(t: ArrayLike, gd_initial: float, gd: float, r_m: float, f: float = 1.0):
    """T_m after a rate jump γ̇_i → γ̇ at t = 0, Eq. (9): (T_m/f)² = γ̇² + (γ̇_i² − γ̇²)e^{−r_m t}."""
    t = np.asarray(t, dtype=float)
    return f * np.sqrt(gd * gd + (gd_initial**2 - gd * gd) * np.exp(-r_m * t))


def aging_decay(t: ArrayLike, T_i: float, T1: float, r_m: float) -> np.ndarray:
    """T_m²/T_i² at γ̇ = 0 and T_m ≪ T₁ under Eq. (41): 1/(1 + r_m (T_i²/T₁²) t)."""
    return 1.0 / (1.0 + r_m * (T_i**2 / T1**2) * np.asarray(t, dtype=float))
