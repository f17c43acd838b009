"""Closed-form and quadrature references for the gap cases S1–S4 (MODEL.md §4), independent of any solver.

Conventions (MODEL.md §1): γ̇ ≡ ½∂v/∂y, so a homogeneous gap has V = 2γ̇L; θ ≡ T_m²; the meso equation is
Eq. (6) written exactly in θ (MODEL.md §2.4),

    ∂_t θ = D ∂²_y θ − r_m (θ − f² γ̇²),     ℓ ≡ sqrt(D/r_m)  (the natural healing length).

Everything here is small strain (`corotational: false`, Eq. (3a)) with linear elasticity unless a function says
otherwise, and uses the hybrid law of Eq. (11), 1/τ = λ₁T_m²/(T₀ + T_m), or its T_m ≫ T₀ limit λ₁T_m.

* S1 (shear band, paper Sec. "Shear Band", Fig. 7): `hybrid_flow_curve`, `hybrid_fluid_rate`,
  `equal_area_stress`, `band_width`, `gamma_dot_min`, `healing_length`, `shear_band` (all at once).
* S2 (nonlocal fluidization, Eq. (cr1)): `nonlocal_decay`.
* S3 (narrow band, Eq. (cr2)): `narrow_band_stress`, `narrow_band_residual`, `narrow_band_xi_hat`.
* S4 (damped elastic shear wave, Eq. (62)): `telegraph_wavenumber`, `shear_wave`.

Pure numpy/scipy; nothing here imports a solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

ArrayLike = np.ndarray | float


# ============================================================================================== S1
def hybrid_flow_curve(
    gd: ArrayLike,
    K: float,
    eta: float,
    lambda1: float,
    T0: float,
    f: float = 1.0,
    corotational: bool = False,
) -> np.ndarray:
    """Steady homogeneous stress σ(γ̇) with the hybrid law, T_m = f|γ̇| (Eq. (8) steady, Eq. (11)).

    Small strain (Eq. (3a) steady, ε = γ̇τ):

        σ = (Kτ + η)γ̇ = K/(fλ₁) + KT₀/(λ₁f²γ̇) + ηγ̇,

    non-monotone: it diverges as γ̇ → 0⁺ and has its minimum at `gamma_dot_min`. Co-rotational (Eq. (5),
    MODEL.md U1): ε = γ̇τ/(1 + (2γ̇τ)²), which vanishes as γ̇ → 0 (γ̇τ → ∞), giving a local maximum and a
    local minimum. Odd in γ̇. γ̇ = 0 returns nan (small strain: the solid holds any σ) or 0
    (co-rotational).
    """
    gd = np.asarray(gd, dtype=float)
    a = np.abs(gd)
    pos = a > 0
    safe = np.where(pos, a, 1.0)
    gtau = safe * (T0 + f * safe) / (lambda1 * (f * safe) ** 2)  # γ̇τ at T_m = fγ̇, Eq. (11)
    eps = gtau / (1.0 + (2.0 * gtau) ** 2) if corotational else gtau
    sig = np.sign(gd) * K * eps + eta * gd
    return np.where(pos, sig, 0.0 if corotational else np.nan)


def local_rate(
    sigma: ArrayLike, theta: ArrayLike, K: float, eta: float, lambda1: float, T0: float
) -> np.ndarray:
    """Local steady rate at given σ and θ (MODEL.md S1): γ̇(σ, θ) = σ/(Kτ(T_m) + η), T_m = √θ.

    Written without the singular τ: γ̇ = σλ₁T_m²/(K(T₀ + T_m) + ηλ₁T_m²) (finite, → 0 at θ = 0).
    """
    T = np.sqrt(np.maximum(np.asarray(theta, dtype=float), 0.0))
    return np.asarray(sigma, dtype=float) * lambda1 * T**2 / (K * (T0 + T) + eta * lambda1 * T**2)


def hybrid_fluid_rate(
    sigma: float, K: float, eta: float, lambda1: float, T0: float, f: float = 1.0
) -> tuple[float, float] | None:
    """The two homogeneous fluid branches at stress σ: (γ̇₋, γ̇_F), the roots of σ = hybrid_flow_curve(γ̇).

    In T = fγ̇ (the fixed points θ = f²γ̇(σ, θ)² of the θ equation) the roots solve

        ηλ₁T² − (fσλ₁ − K)T + KT₀ = 0,       γ̇ = T/f,

    which for f = 1 is MODEL.md S1's ηλ₁T² − (σλ₁ − K)T + KT₀ = 0 with T = γ̇. γ̇_F (larger root) is the
    stable fluid, γ̇₋ the unstable middle branch. Returns None when σ is below the flow curve's minimum
    (no real roots) or when σ ≤ K/(fλ₁) (no positive roots).
    """
    a = eta * lambda1
    b = f * sigma * lambda1 - K
    c = K * T0
    if b <= 0:
        return None
    disc = b * b - 4.0 * a * c
    if disc < 0:
        return None
    if a == 0.0:  # η = 0: a single root T = KT₀/b
        return (c / b) / f, math.inf
    s = math.sqrt(disc)
    T_hi = (b + s) / (2.0 * a)
    T_lo = c / (a * T_hi)  # Vieta: no cancellation
    return T_lo / f, T_hi / f


def gamma_dot_min(K: float, eta: float, lambda1: float, T0: float, f: float = 1.0) -> float:
    """Minimum of the small-strain flow curve: γ̇_min = sqrt(KT₀/(λ₁η))/f (MODEL.md S1, f = 1 form there).

    From dσ/dγ̇ = −KT₀/(λ₁f²γ̇²) + η = 0. Start-up from rest localizes only for V < 2γ̇_min L.
    """
    return math.sqrt(K * T0 / (lambda1 * eta)) / f


def sigma_min(K: float, eta: float, lambda1: float, T0: float, f: float = 1.0) -> float:
    """σ at γ̇_min: K/(fλ₁) + 2 sqrt(KT₀η/λ₁)/f (the discriminant of `hybrid_fluid_rate` vanishes)."""
    return K / (f * lambda1) + 2.0 * math.sqrt(K * T0 * eta / lambda1) / f


def equal_area_residual(
    sigma: float, K: float, eta: float, lambda1: float, T0: float, f: float = 1.0
) -> float:
    """R(σ) = ∫₀^{θ_F} [θ − f²γ̇(σ, θ)²] dθ, θ_F = f²γ̇_F(σ)² (MODEL.md S1).

    A stationary front θ(y) from the solid (θ = 0) to the fluid (θ = θ_F) of D θ'' = r_m F(θ),
    F = θ − f²γ̇(σ,θ)², exists iff R(σ) = 0 (multiply by θ' and integrate: ½Dθ'² = r_m∫F dθ vanishes at both
    ends). Evaluated in T = √θ (dθ = 2T dT), where the integrand is smooth; the unstable root T₋ is passed
    to quad as a break point. R decreases strictly with σ (∂F/∂σ < 0 and F(θ_F) = 0).
    """
    roots = hybrid_fluid_rate(sigma, K, eta, lambda1, T0, f)
    if roots is None:
        raise ValueError(f"σ = {sigma} has no fluid branch (below σ_min or K/(fλ₁))")
    T_lo, T_F = f * roots[0], f * roots[1]

    def integrand(T: float) -> float:
        g = f * float(local_rate(sigma, T * T, K, eta, lambda1, T0))
        return 2.0 * T * (T * T - g * g)

    val1, _ = quad(integrand, 0.0, T_lo, epsabs=0.0, epsrel=1e-12, limit=200)
    val2, _ = quad(integrand, T_lo, T_F, epsabs=0.0, epsrel=1e-12, limit=200)
    return val1 + val2


def equal_area_stress(
    K: float, eta: float, lambda1: float, T0: float, f: float = 1.0, rtol: float = 1e-12
) -> tuple[float, float]:
    """The selected band stress σ* and in-band rate γ̇_F of MODEL.md S1: (sigma_star, gd_F).

    Solves `equal_area_residual(σ*) = 0` by brentq on [σ_min, σ_hi]: at σ_min (double root) F ≥ 0 so R > 0;
    σ_hi doubles the distance above σ_min until R < 0. Requires η > 0 (for η = 0 the fluid rate is unbounded).
    """
    if eta <= 0:
        raise ValueError("equal_area_stress needs eta > 0")
    s_lo = sigma_min(K, eta, lambda1, T0, f)
    s_lo_eval = s_lo * (1.0 + 1e-12)
    step = max(s_lo, 1e-300) * 1e-3
    s_hi = s_lo + step
    for _ in range(200):
        if equal_area_residual(s_hi, K, eta, lambda1, T0, f) < 0:
            break
        s_lo_eval = s_hi
        step *= 2.0
        s_hi = s_lo + step
    else:  # pragma: no cover - R(σ) → −∞ for σ → ∞
        raise RuntimeError("equal-area bracket not found")
    sig = brentq(
        equal_area_residual,
        s_lo_eval,
        s_hi,
        args=(K, eta, lambda1, T0, f),
        xtol=1e-300,
        rtol=max(rtol, 4 * np.finfo(float).eps),
        maxiter=200,
    )
    roots = hybrid_fluid_rate(sig, K, eta, lambda1, T0, f)
    assert roots is not None
    return float(sig), float(roots[1])


def band_width(V: float, gd_F: float) -> float:
    """S1 band width d = V/(2γ̇_F) (from ∫γ̇ dy = V/2 with γ̇ = γ̇_F in the band and 0 in the solid).

    The paper's "γ̇ = v/d" (Sec. "Shear Band", Eq. (26b)) is the engineering rate, 2γ̇ = v/d here (MODEL.md §1).
    Valid until d reaches the gap L; the measured width carries an O(ℓ) interface offset.
    """
    return abs(V) / (2.0 * gd_F)


def healing_length(
    sigma: float,
    gd_F: float,
    K: float,
    eta: float,
    lambda1: float,
    T0: float,
    D: float,
    r_m: float,
    f: float = 1.0,
) -> tuple[float, float]:
    """Healing length of θ about the fluid state, (exact ℓ_F, MODEL.md's approximation sqrt(σ/(ηT_F))·ℓ).

    Linearising D θ'' = r_m F(θ) about θ_F gives ℓ_F = ℓ/sqrt(F′(θ_F)); with the quadratic of
    `hybrid_fluid_rate`, F′(θ_F) = (ηλ₁T_F² − KT₀)/(fλ₁σT_F) exactly, T_F = fγ̇_F, so

        ℓ_F = ℓ sqrt(fλ₁σT_F/(ηλ₁T_F² − KT₀))  ≈  ℓ sqrt(fσ/(ηT_F))   for T_F ≫ T_min.

    MODEL.md states the approximation for f = 1. A band narrower than a few ℓ_F does not reach γ̇_F.
    """
    ell = math.sqrt(D / r_m)
    T_F = f * gd_F
    den = eta * lambda1 * T_F**2 - K * T0
    exact = ell * math.sqrt(f * lambda1 * sigma * T_F / den) if den > 0 else math.inf
    approx = ell * math.sqrt(f * sigma / (eta * T_F))
    return exact, approx


def shear_band(
    V: float,
    K: float,
    eta: float,
    lambda1: float,
    T0: float,
    D: float,
    r_m: float,
    f: float = 1.0,
    L: float | None = None,
) -> dict[str, float]:
    """All S1 numbers for one wall velocity V (MODEL.md S1): {"sigma_star", "gamma_dot_F",
    "gamma_dot_min", "sigma_min", "d" = V/(2γ̇_F) (capped at L when given), "ell", "ell_F",
    "ell_F_approx", "V_localize" = 2γ̇_min L (start-up from rest localizes only below it; needs L)}."""
    sig, gdF = equal_area_stress(K, eta, lambda1, T0, f)
    ell_F, ell_F_approx = healing_length(sig, gdF, K, eta, lambda1, T0, D, r_m, f)
    gmin = gamma_dot_min(K, eta, lambda1, T0, f)
    d = band_width(V, gdF)
    out = {
        "sigma_star": sig,
        "gamma_dot_F": gdF,
        "gamma_dot_min": gmin,
        "sigma_min": sigma_min(K, eta, lambda1, T0, f),
        "d": d if L is None else min(d, L),
        "ell": math.sqrt(D / r_m),
        "ell_F": ell_F,
        "ell_F_approx": ell_F_approx,
    }
    if L is not None:
        out["V_localize"] = 2.0 * gmin * L
    return out


# ============================================================================================== S2
@dataclass(frozen=True)
class NonlocalDecay:
    """S2 result. Lengths in the gap's units.

    r: the solid's ratio r = fλ_Sε_S (ε/ε^c, since ε^c = 1/(fλ) in small strain);
    ell_theta: decay length of θ, sqrt(D/(r_m(1 − r²)));  ell_T: decay length of T_m = √θ, 2ℓ_θ;
    xi_m: the paper's Eq. (cr1) length, sqrt((κ/β)/(1 − r²)) with κ/β = 2D/r_m, so ξ_m = √2 ℓ_θ and
    ell_T = √2 ξ_m (the paper drops (∂T_m)² and is 29% short).
    """

    r: float
    ell_theta: float
    ell_T: float
    xi_m: float


def nonlocal_decay(
    sigma: float,
    K_S: float,
    lambda_S: float,
    D: float,
    r_m: float,
    f: float = 1.0,
    T0: float | None = None,
    T_m: float = 0.0,
) -> NonlocalDecay:
    """Decay of θ = T_m² into a solid next to a fluid band, MODEL.md S2, paper Eq. (cr1).

    In the stationary solid ε_S = σ/K_S (η γ̇ neglected), Eq. (3a) steady gives γ̇ = ε_S/τ, and the θ
    equation becomes D θ'' = r_m(θ − f²ε_S²/τ²). With the pure law 1/τ = λ_S T_m this is linear,

        D θ'' = r_m (1 − r²) θ,   r = fλ_Sε_S   ⇒   θ ∝ exp(−y/ℓ_θ),  ℓ_θ = sqrt(D/(r_m(1 − r²))),

    and T_m = √θ decays with 2ℓ_θ. Hybrid law (T0 given): f²ε²/τ² = θ·[fελ_S T_m/(T₀ + T_m)]², so the
    *local* ratio is r(T_m) = fλ_Sε_S T_m/(T₀ + T_m) — use `T_m` for the level at which the decay is read
    (T_m ≫ T₀ recovers the pure law; the far tail T_m → 0 has r → 0 and decays with ℓ = sqrt(D/r_m)).
    Raises ValueError for r ≥ 1 (no solid: the decay length diverges, end of Sec. "Nonlocal Fluidization").
    """
    eps_S = sigma / K_S
    r = f * lambda_S * eps_S
    if T0 is not None:
        r *= T_m / (T0 + T_m) if T_m > 0 else 0.0
    if not abs(r) < 1.0:
        raise ValueError(f"r = {r} ≥ 1: the solid is fluidized, no decay length")
    ell_theta = math.sqrt(D / (r_m * (1.0 - r * r)))
    kappa_over_beta = 2.0 * D / r_m  # κ/β = D·A/β, r_m = 2β/A
    xi_m = math.sqrt(kappa_over_beta / (1.0 - r * r))
    return NonlocalDecay(r=r, ell_theta=ell_theta, ell_T=2.0 * ell_theta, xi_m=xi_m)


# ============================================================================================== S3
def _narrow_kq(
    sigma: float, K_F: float, lambda_F: float, K_S: float, lambda_S: float, ell: float, f: float
) -> tuple[float, float]:
    r_F = f * lambda_F * sigma / K_F
    r_S = f * lambda_S * sigma / K_S
    k = math.sqrt(max(r_F * r_F - 1.0, 0.0)) / ell
    q = math.sqrt(max(1.0 - r_S * r_S, 0.0)) / ell
    return k, q


def narrow_band_residual(
    sigma: float,
    W: float,
    K_F: float,
    lambda_F: float,
    K_S: float,
    lambda_S: float,
    D: float,
    r_m: float,
    f: float = 1.0,
) -> float:
    """k sin(kW/2) − q cos(kW/2): zero iff k tan(kW/2) = q (MODEL.md S3), without the tan pole.

    Band |x| < W/2: D θ'' = r_m(1 − r_F²)θ ⇒ θ = A cos(kx), k = sqrt(r_F² − 1)/ℓ; solid: θ = B e^{−q(|x|−W/2)},
    q = sqrt(1 − r_S²)/ℓ, ℓ = sqrt(D/r_m), r = fλσ/K per region (pure λT_m law, η → 0, small amplitude);
    continuity of θ and Dθ′ at x = W/2 gives k tan(kW/2) = q. Increasing in σ on the fundamental branch.
    """
    ell = math.sqrt(D / r_m)
    k, q = _narrow_kq(sigma, K_F, lambda_F, K_S, lambda_S, ell, f)
    return k * math.sin(0.5 * k * W) - q * math.cos(0.5 * k * W)


def narrow_band_stress(
    W: float,
    K_F: float,
    lambda_F: float,
    K_S: float,
    lambda_S: float,
    D: float,
    r_m: float,
    f: float = 1.0,
) -> float:
    """The stress σ of a stationary narrow band of width W (MODEL.md S3), fundamental (nodeless) mode.

    σ lies in (K_F/(fλ_F), min(K_S/(fλ_S), σ_π)): above the band's critical stress (r_F > 1), below the
    solid's (r_S < 1), and with kW/2 < π/2 (σ_π where kW = π). Raises ValueError without such a window
    (need K_F/λ_F < K_S/λ_S).
    """
    s_F = K_F / (f * lambda_F)  # r_F = 1
    s_S = K_S / (f * lambda_S)  # r_S = 1
    if not s_F < s_S:
        raise ValueError("narrow band needs (K/λ)_band < (K/λ)_solid")
    ell = math.sqrt(D / r_m)
    # kW = π ⇔ r_F² = 1 + (πℓ/W)²
    s_pi = s_F * math.sqrt(1.0 + (math.pi * ell / W) ** 2)
    s_hi = min(s_S, s_pi)
    args = (W, K_F, lambda_F, K_S, lambda_S, D, r_m, f)
    return float(brentq(narrow_band_residual, s_F, s_hi, args=args, xtol=1e-300, rtol=1e-14))


def narrow_band_xi_hat(
    sigma: float, K_F: float, lambda_F: float, D: float, r_m: float, f: float = 1.0
) -> dict[str, float]:
    """The paper's narrow-band length, Eq. (cr2): ξ̂_m² = (κ/β)/[(ε/ε^c)² − 1], κ/β = 2D/r_m.

    Returns {"xi_hat", "pi_xi_hat" (the paper's layer thickness), "pi_over_k" (zero-to-zero width of the
    exact θ = A cos(kx) with no solid leakage = πξ̂_m/√2)}. Neither is the band width W of MODEL.md S3,
    which is smaller than π/k whenever the solid admits θ (q finite).
    """
    r_F = f * lambda_F * sigma / K_F
    if not r_F > 1.0:
        raise ValueError(f"r_F = {r_F} ≤ 1: no oscillatory θ in the band")
    xi_hat = math.sqrt(2.0 * D / r_m / (r_F * r_F - 1.0))
    k = math.sqrt(r_F * r_F - 1.0) / math.sqrt(D / r_m)
    return {"xi_hat": xi_hat, "pi_xi_hat": math.pi * xi_hat, "pi_over_k": math.pi / k}


# ============================================================================================== S4
def telegraph_wavenumber(
    omega: float, K: float, rho: float, tau: float, eta: float = 0.0
) -> complex:
    """Complex wavenumber q of δε, δv ∝ e^{i(qy − ωt)} (MODEL.md S4, paper Sec. "Elastic Shear Waves").

    ρ∂_t v = K∂_yε + (η/2)∂²_y v and ∂_tε = ½∂_y v − ε/τ (γ̇ = ½∂_y v) give, for η = 0, the telegraph
    equation ρ∂²_tε + (ρ/τ)∂_tε = (K/2)∂²_yε and

        q = (ω/c) sqrt(1 + i/(ωτ)),   c² = K/(2ρ);

    with η > 0, q² = (ω² + iω/τ)/c² / [1 + (η/K)(1/τ − iω)]. The root with Re q > 0 (hence Im q > 0:
    a wave travelling to +y decays to +y). τ = inf is allowed (elastic solid).
    """
    c2 = K / (2.0 * rho)
    inv_tau = 0.0 if math.isinf(tau) else 1.0 / tau
    q2 = (omega**2 + 1j * omega * inv_tau) / c2 / (1.0 + (eta / K) * (inv_tau - 1j * omega))
    q = complex(np.sqrt(q2))
    return q if q.real >= 0 else -q


def shear_wave(
    omega: float, K: float, rho: float, tau: float, eta: float = 0.0
) -> dict[str, float]:
    """S4 measures: {"c", "q_re", "q_im", "decay_length" = 1/Im q, "phase_speed" = ω/Re q,
    "decay_length_eq62" = 2cτ (Eq. (62), ωτ ≫ 1; 2c/(λ₁T_m) for 1/τ = λ₁T_m)}."""
    q = telegraph_wavenumber(omega, K, rho, tau, eta)
    c = math.sqrt(K / (2.0 * rho))
    return {
        "c": c,
        "q_re": q.real,
        "q_im": q.imag,
        "decay_length": 1.0 / q.imag if q.imag > 0 else math.inf,
        "phase_speed": omega / q.real,
        "decay_length_eq62": 2.0 * c * tau,
    }
