"""Relaxation rate g = 1/τ as a function of θ = T_m² (MODEL.md §2.5; paper Eq. (9a), (11)).

All functions are vectorised over θ and return `(g, dg_dtheta)`. `scale` multiplies the prefactor
(λ, λ₁ or 1/τ₀): it carries a density dependence λ(ρ₂)/λ (MODEL.md §2.6) and may be an array.
θ slightly below zero (round-off) is read as 0; the solvers report θ < 0 beyond round-off themselves.
"""

from __future__ import annotations

import numpy as np

ArrayLike = np.ndarray | float


def _pos(theta: ArrayLike) -> np.ndarray:
    return np.maximum(np.asarray(theta, dtype=float), 0.0)


def constant(theta: ArrayLike, tau: float, scale: ArrayLike = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """1/τ = scale/τ₀ (polymers, Eq. (9a) first form)."""
    th = _pos(theta)
    g = np.broadcast_to(np.asarray(scale, dtype=float) / tau, th.shape).copy()
    return g, np.zeros_like(th)


def _smooth_power(th: np.ndarray, p: float, reg: float) -> tuple[np.ndarray, np.ndarray]:
    """θ^p = T_m^{2p} for p < 1 with a finite slope at θ = 0: θ·(θ + θ_reg)^{p−1}, and its θ-derivative
    (θ + θ_reg)^{p−2}·(pθ + θ_reg) (> 0: monotone; = θ_reg^{p−1} at θ = 0).

    The relative error is (1 − p)·θ_reg/θ: it vanishes wherever θ ≫ θ_reg, for every p. The former
    (θ + θ_reg)^p − θ_reg^p was off by θ_reg^p in absolute terms — 10^(−12n) for T_mⁿ at the default
    θ_reg = 1e-24: 6 % of 1/τ at T_m = 1 for n = 0.1 (σ off by 4.9 %, measured by black-box QA
    against an independent integration), 0.3 % for n = 0.2."""
    if reg == 0.0 or p >= 1.0:
        val = th**p
        der = p * th ** (p - 1.0) if p >= 1.0 else p * np.where(th > 0, th, np.inf) ** (p - 1.0)
        return val, der
    base = th + reg
    return th * base ** (p - 1.0), base ** (p - 2.0) * (p * th + reg)


def power(
    theta: ArrayLike, n: float, lam: float, scale: ArrayLike = 1.0, theta_reg: float = 1e-24
) -> tuple[np.ndarray, np.ndarray]:
    """1/τ = λ_n T_mⁿ, Eq. (9a): with T_mⁿ = θ^{n/2} smoothed as θ·(θ+θ_reg)^{n/2−1} (`_smooth_power`)."""
    th = _pos(theta)
    val, der = _smooth_power(th, 0.5 * n, theta_reg)
    pref = lam * np.asarray(scale, dtype=float)
    return pref * val, pref * der


def hybrid(
    theta: ArrayLike, lambda1: float, T0: float, scale: ArrayLike = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """1/τ = λ₁T_m²/(T₀ + T_m), Eq. (11): → λ₁T_m for T_m ≫ T₀ and λ₂T_m², λ₂ = λ₁/T₀, for T_m ≪ T₀.

    In θ: g = λ₁θ/(T₀ + √θ), dg/dθ = λ₁(T₀ + √θ/2)/(T₀ + √θ)², finite at θ = 0 (= λ₁/T₀).
    """
    th = _pos(theta)
    tm = np.sqrt(th)
    den = T0 + tm
    pref = lambda1 * np.asarray(scale, dtype=float)
    return hybrid_rate(th, lambda1, T0, scale), pref * (T0 + 0.5 * tm) / den**2


def hybrid_rate(theta: ArrayLike, lambda1: float, T0: float, scale: ArrayLike = 1.0) -> np.ndarray:
    """1/τ of `hybrid` alone, Eq. (11) in θ: λ₁θ/(T₀ + √θ) (θ clipped at 0; `rate` continues it
    below), in place where it can: a residual evaluates it at every quadrature point."""
    th = _pos(theta)
    den = np.sqrt(th)
    den += T0
    out = np.multiply(th, lambda1 * np.asarray(scale, dtype=float))
    out /= den
    return out


def herschel_bulkley(
    theta: ArrayLike,
    lambda1: float,
    T0: float,
    n: float,
    scale: ArrayLike = 1.0,
    theta_reg: float = 1e-24,
) -> tuple[np.ndarray, np.ndarray]:
    """1/τ = λ₁T_m[1 + (T_m/T₀)ⁿ] (Sec. "Hybrid Flow Rules"), T_m^p smoothed as in `power`."""
    th = _pos(theta)
    v1, d1 = _smooth_power(th, 0.5, theta_reg)
    v2, d2 = _smooth_power(th, 0.5 * (n + 1.0), theta_reg)
    pref = lambda1 * np.asarray(scale, dtype=float)
    return pref * (v1 + v2 / T0**n), pref * (d1 + d2 / T0**n)


def rate(
    theta: ArrayLike, relax, scale: ArrayLike = 1.0, derivative: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Dispatch on a `tegap.config.Relaxation` value: returns (1/τ, d(1/τ)/dθ), the derivative
    None when `derivative` is False (the hybrid law then skips it; a residual needs 1/τ only).

    For θ < 0 (round-off below the physical bound) the hybrid law is continued linearly, g(0) + g′(0⁺)θ,
    so g is C¹ across θ = 0: clipping θ at 0 would leave a kink in the residual there that Newton's iteration
    (with a difference-quotient Jacobian) trips over where θ hovers at round-off around 0 (a solid).
    """
    th = np.asarray(theta, dtype=float)
    if derivative or relax.law != "hybrid":
        g, dg = _rate(th, relax, scale)
    else:
        g, dg = hybrid_rate(th, relax.lambda1, relax.T0, scale), None
    neg = th < 0
    # Only where g′(0) is a property of the law (hybrid: λ₁/T₀); the smoothed power laws have a slope
    # ~θ_reg^(p−1) at 0 that would turn round-off θ < 0 into a large negative 1/τ: those stay clipped.
    if relax.law == "hybrid" and np.any(neg):
        g0, dg0 = _rate(np.zeros_like(th), relax, scale)
        g = np.where(neg, g0 + dg0 * th, g)
        if dg is not None:
            dg = np.where(neg, dg0, dg)
    return g, (dg if derivative else None)


def _rate(theta: ArrayLike, relax, scale: ArrayLike = 1.0) -> tuple[np.ndarray, np.ndarray]:
    law = relax.law
    if law == "constant":
        return constant(theta, relax.tau, scale)
    if law == "power":
        return power(theta, relax.n, relax.lambda_, scale, relax.theta_reg)
    if law == "hybrid":
        return hybrid(theta, relax.lambda1, relax.T0, scale)
    if law == "herschel_bulkley":
        return herschel_bulkley(theta, relax.lambda1, relax.T0, relax.n, scale, relax.theta_reg)
    raise ValueError(f"unknown relaxation law {law!r}")


def prefactor(relax) -> float:
    """The law's rate prefactor (λ, λ₁ or 1/τ₀): the quantity a density law λ(ρ₂) replaces."""
    return {
        "constant": lambda r: 1.0 / r.tau,
        "power": lambda r: r.lambda_,
        "hybrid": lambda r: r.lambda1,
        "herschel_bulkley": lambda r: r.lambda1,
    }[relax.law](relax)
