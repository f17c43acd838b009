"""Elastic energy w_el(ε, ε_d), stress σ^e and normal stress (MODEL.md §2.3; paper Eq. (19), (40)).

Components: ε ≡ ε^e_12 (`eps`), ε_d ≡ ε^e_11 = −ε^e_22 (`eps_d`), s ≡ ε² + ε_d².
σ^e_12 = ½∂w/∂ε and σ^e_11 = ½∂w/∂ε_d (each tensor component appears twice in ε_ij ε_ij).
"""

from __future__ import annotations

import numpy as np

ArrayLike = np.ndarray | float


def linear_energy(eps: ArrayLike, eps_d: ArrayLike, K: ArrayLike) -> np.ndarray:
    """w_el = ½K ε_ij ε_ij = K(ε² + ε_d²)."""
    return K * (np.square(eps) + np.square(eps_d))


def quartic_energy(eps: ArrayLike, eps_d: ArrayLike, K1: ArrayLike, K2: float) -> np.ndarray:
    """w_el = K₁s − ½K₂s², s = ε² + ε_d² (Eq. (19) in the 1D gap)."""
    s = np.square(eps) + np.square(eps_d)
    return K1 * s - 0.5 * K2 * s * s


def stress(
    eps: ArrayLike, eps_d: ArrayLike, K: ArrayLike, K2: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Elastic shear and normal stress with their strain derivatives.

    linear (K2 None): σ^e = Kε, σ^e_11 = Kε_d. quartic: σ^e = [K₁ − K₂s]ε, σ^e_11 = [K₁ − K₂s]ε_d.
    Returns (sig, sig_d, dsig_deps, dsig_depsd, dsigd_depsd); dsigd_deps = dsig_depsd (symmetric).
    """
    eps = np.asarray(eps, dtype=float)
    eps_d = np.asarray(eps_d, dtype=float)
    if K2 is None:
        k = np.broadcast_to(np.asarray(K, dtype=float), np.broadcast(eps, eps_d).shape)
        zero = np.zeros_like(k)
        return k * eps, k * eps_d, k.copy(), zero, k.copy()
    s = eps * eps + eps_d * eps_d
    keff = K - K2 * s
    return (
        keff * eps,
        keff * eps_d,
        keff - 2 * K2 * eps * eps,
        -2 * K2 * eps * eps_d,
        keff - 2 * K2 * eps_d * eps_d,
    )


def stress_values(
    eps: ArrayLike, eps_d: ArrayLike, K: ArrayLike, K2: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(σ^e, σ^e_11) of `stress` without the derivatives."""
    eps = np.asarray(eps, dtype=float)
    eps_d = np.asarray(eps_d, dtype=float)
    if K2 is None:
        return K * eps, K * eps_d
    keff = K - K2 * (eps * eps + eps_d * eps_d)
    return keff * eps, keff * eps_d


def shear_strain(
    sig: float, eps_d: float, K: float, K2: float | None = None
) -> tuple[float, float]:
    """(ε, ∂σ^e/∂ε) with σ^e(ε, ε_d) = sig on the branch through ε = 0 where ∂σ^e/∂ε > 0.

    Linear: sig/K. Quartic (Eq. (19)): σ^e = k ε − K₂ε³, k = K₁ − K₂ε_d², increasing for
    3ε² < k/K₂; Newton from sig/k is monotone there (the cubic is concave for ε > 0, convex for ε < 0,
    so each iterate stays on the root's side of zero and short of it). Beyond the branch's peak
    |sig| > (2k/3)√(k/(3K₂)) no ε exists: the peak strain is returned, with slope 0."""
    if K2 is None:
        return sig / K, K
    k = K - K2 * eps_d * eps_d
    if k <= 0.0:
        return 0.0, k
    peak = np.sqrt(k / (3.0 * K2))
    a = abs(sig)
    x = a / k
    if a >= k * peak - K2 * peak**3:
        return float(np.copysign(peak, sig)), 0.0
    for _ in range(60):
        slope = k - 3.0 * K2 * x * x
        step = (k * x - K2 * x**3 - a) / slope
        x = min(x - step, peak)
        if abs(step) <= 1e-16 * max(x, 1e-300):
            break
    return float(np.copysign(x, sig)), float(k - 3.0 * K2 * x * x)


def normal_stress_difference(sig_d: ArrayLike) -> np.ndarray:
    """N₁ = σ^e_11 − σ^e_22 = 2σ^e_11 (= 2Kε_d for linear elasticity)."""
    return 2.0 * np.asarray(sig_d)


def aging_modulus(
    theta: ArrayLike, K0: ArrayLike, Delta: float, alpha: float, T1: float
) -> tuple[np.ndarray, np.ndarray]:
    """K = K₀[1 + Δ exp(−αT_m²/T₁²)], Eq. (40); returns (K, dK/dθ) with θ = T_m²."""
    th = np.asarray(theta, dtype=float)  # smooth through θ = 0 (no clipping: see relaxation.rate)
    e = np.exp(-alpha * th / T1**2)
    return K0 * (1.0 + Delta * e), -K0 * Delta * alpha / T1**2 * e


def yield_radius_sq(K1: float, K2: float) -> float:
    """Static yield circle ε² + ε_d² < K₁/(3K₂), Eq. (18): the inflection of the quartic energy."""
    return K1 / (3.0 * K2)


def yield_margin(eps: ArrayLike, eps_d: ArrayLike, K1: float, K2: float) -> np.ndarray:
    """1 − s/s_Y: positive inside the yield circle, zero on it, negative outside (Eq. (18))."""
    s = np.square(eps) + np.square(eps_d)
    return 1.0 - s / yield_radius_sq(K1, K2)
