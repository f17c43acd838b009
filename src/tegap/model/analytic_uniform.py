"""Closed-form uniform results of the TE model (MODEL.md §4, U1–U12), independent of any solver.

Plain numpy functions of the physical parameters; they never call `tegap.uniform` or `MaterialModel`,
so tests can pin the solver against them. Conventions of MODEL.md §1 (γ̇ = ½∂v/∂y, f = 1 unless given).
"""

from __future__ import annotations

import math

import numpy as np

ArrayLike = np.ndarray | float


# ----------------------------------------------------------------------------- critical states
def critical_state(x: ArrayLike, corotational: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (5): ε^c = x/(1+4x²), ε_d^c = 2x²/(1+4x²) for x = γ̇τ (small strain: ε^c = x, ε_d = 0)."""
    x = np.asarray(x, dtype=float)
    if not corotational:
        return x.copy(), np.zeros_like(x)
    den = 1.0 + 4.0 * x * x
    return x / den, 2.0 * x * x / den


def critical_complement(x: ArrayLike) -> np.ndarray:
    """½ − ε_d^c = 1/(2(1+4x²)) without cancellation (γ̇τ ≫ 1)."""
    x = np.asarray(x, dtype=float)
    return 0.5 / (1.0 + 4.0 * x * x)


def eps_c_of_X(X: ArrayLike) -> np.ndarray:
    """Eq. (10), general form: ε^c = X/(4 + X²), X = 1/(γ̇τ) (n = 1: X = λ₁, ε^c = λ₁/(4+λ₁²))."""
    X = np.asarray(X, dtype=float)
    return X / (4.0 + X * X)


def normal_stress_n1(K: float, lambda1: float) -> float:
    """U12: N₁ = 2Kε_d^c = 4K/(4 + λ₁²) for 1/τ = λ₁T_m, T_m = |γ̇| (from Eq. (10))."""
    return 4.0 * K / (4.0 + lambda1**2)


def hybrid_inv_tau(T: ArrayLike, lambda1: float, T0: float) -> np.ndarray:
    """Eq. (11): 1/τ = λ₁T_m²/(T₀ + T_m)."""
    T = np.asarray(T, dtype=float)
    return lambda1 * T * T / (T0 + T)


def hybrid_flow_curve(
    gamma_dot: ArrayLike,
    K: float,
    eta: float,
    lambda1: float,
    T0: float,
    f: float = 1.0,
    corotational: bool = True,
) -> np.ndarray:
    """U2 / Fig. 1: σ = Kε^c + ηγ̇ with ε^c of Eq. (5), τ of Eq. (11) at T_m = f|γ̇|."""
    gd = np.asarray(gamma_dot, dtype=float)
    x = gd / hybrid_inv_tau(f * np.abs(gd), lambda1, T0)
    eps, _ = critical_state(x, corotational)
    return K * eps + eta * gd


# ----------------------------------------------------------------------------- rate jumps
def jump_small_strain(t: ArrayLike, gd_i: float, gd_f: float, tau: float) -> np.ndarray:
    """Eq. (13): ε = ε^c_f + (ε^c_i − ε^c_f) e^{−t/τ}, ε^c = γ̇τ (τ constant, small strain)."""
    t = np.asarray(t, dtype=float)
    ei, ef = gd_i * tau, gd_f * tau
    return ef + (ei - ef) * np.exp(-t / tau)


def relax_small_strain(t: ArrayLike, eps0: float, eps_inf: float, tau: float) -> np.ndarray:
    """Eq. (13) from any start ε₀ (rate inversions, Fig. 3 table: t/τ = λ₁|γ̇|t)."""
    t = np.asarray(t, dtype=float)
    return eps_inf + (eps0 - eps_inf) * np.exp(-t / tau)


def jump_corotational(
    t: ArrayLike, gd_i: float, gd_f: float, tau: float
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (14): exact co-rotational response to γ̇_i → γ̇_f at t = 0 from the critical state.

    ε = ε^c_f + [Δε cos 2γ̇t − Δε_d sin 2γ̇t]e^{−t/τ}, ε_d = ε_d,f + [Δε_d cos 2γ̇t + Δε sin 2γ̇t]e^{−t/τ}.
    """
    t = np.asarray(t, dtype=float)
    ei, edi = critical_state(gd_i * tau)
    ef, edf = critical_state(gd_f * tau)
    dc, dd = ei - ef, edi - edf
    c, s, decay = np.cos(2 * gd_f * t), np.sin(2 * gd_f * t), np.exp(-t / tau)
    return ef + (dc * c - dd * s) * decay, edf + (dd * c + dc * s) * decay


def meso_jump(t: ArrayLike, gd_i: float, gd: float, r_m: float, f: float = 1.0) -> np.ndarray:
    """Eq. (9): T_m after γ̇_i → γ̇ at t = 0: (T_m/f)² = γ̇² + (γ̇_i² − γ̇²) e^{−r_m t}."""
    t = np.asarray(t, dtype=float)
    return f * np.sqrt(gd**2 + (gd_i**2 - gd**2) * np.exp(-r_m * t))


# ----------------------------------------------------------------------------- oscillation
def moduli_jeffreys(omega: ArrayLike, K: float, tau: float, eta: float):
    """Eq. (50) (τ constant, exact): G′ = Kω²τ²/(1+ω²τ²), G″ = Kωτ/(1+ω²τ²) + ηω."""
    w = np.asarray(omega, dtype=float)
    wt = w * tau
    return K * wt**2 / (1 + wt**2), K * wt / (1 + wt**2) + eta * w


def moduli_eq60(gbar: ArrayLike, K: float, lambda1: float, eta: float, omega: float):
    """Eq. (60) (1/τ = λ₁T_m, ω ≫ r_m): G′ = K/(1+(λ₁ḡ)²), G″ = Kλ₁ḡ/(1+(λ₁ḡ)²) + ηω.

    ḡ must be read as the rms strain amplitude γ₀/√2 (MODEL.md §6), since ⟨T_m²⟩ = ⟨γ̇²⟩.
    """
    lg = lambda1 * np.asarray(gbar, dtype=float)
    return K / (1 + lg**2), K * lg / (1 + lg**2) + eta * omega


def moduli_from_signal(
    t: np.ndarray, strain: np.ndarray, stress: np.ndarray, omega: float
) -> tuple[float, float]:
    """G′, G″ by first-harmonic Fourier projection over the last whole periods of the samples.

    σ₁ = G*γ₁ with complex amplitudes x₁ = (2/T_w)∫x e^{−iωt}dt (trapezoid rule, spectrally accurate on
    uniform samples over whole periods); G* = G′ + iG″ (G″ in phase with the strain rate).
    """
    t = np.asarray(t, dtype=float)
    period = 2 * math.pi / omega
    n_per = math.floor((t[-1] - t[0]) / period * (1 + 1e-12))
    if n_per < 1:
        raise ValueError("moduli_from_signal needs at least one whole period of samples")
    t_start = t[-1] - n_per * period
    m = t >= t_start - 1e-9 * period
    ts, gs, ss = t[m], np.asarray(strain)[m], np.asarray(stress)[m]
    ph = np.exp(-1j * omega * ts)
    span = ts[-1] - ts[0]
    g1 = np.trapezoid((gs - np.trapezoid(gs, ts) / span) * ph, ts)
    s1 = np.trapezoid((ss - np.trapezoid(ss, ts) / span) * ph, ts)
    G = s1 / g1
    return float(G.real), float(G.imag)


# ----------------------------------------------------------------------------- stress control
def bifurcation_threshold(K: float, eps_c: float) -> float:
    """U8: the critical elastic stress Kε^c (n = 1: ε^c = 1/λ₁ small strain, λ₁/(4+λ₁²) co-rotational)."""
    return K * eps_c


def bifurcation_final_rate(sigma: float, K: float, eps_c: float, eta: float) -> float:
    """U8: σ < Kε^c → γ̇ → 0; σ > Kε^c → γ̇ → (σ − Kε^c)/η (n = 1, ε^c independent of γ̇)."""
    return max(sigma - K * eps_c, 0.0) / eta


def r_T(eps: ArrayLike, eps_c: float, r_m: float) -> np.ndarray:
    """Eq. (51): ∂_tT_m = −r_T T_m, r_T = ½r_m[1 − (ε/ε^c)²]."""
    return 0.5 * r_m * (1.0 - (np.asarray(eps, dtype=float) / eps_c) ** 2)


def stress_jump_intermediate(sigma_i: float, sigma_f: float, eps_c: float, gd_i: float):
    """Eq. (39): after the fast stage ε₂/ε^c = γ̇₂/γ̇_i = σ_f/σ_i; returns (ε₂, γ̇₂)."""
    ratio = sigma_f / sigma_i
    return eps_c * ratio, gd_i * ratio


def static_yield(K1: float, K2: float) -> dict:
    """Eq. (18), (19): yield radius √(K₁/3K₂), σ^Y = (K₁ − K₂r²)r = (2/3)K₁r (ε_d = 0), and the shear
    rate at which the Eq. (5) state reaches the circle, γ̇τ = √(K₁/(3K₂ − 4K₁)) (inf if 3K₂ ≤ 4K₁)."""
    r = math.sqrt(K1 / (3.0 * K2))
    x = math.sqrt(K1 / (3 * K2 - 4 * K1)) if 3 * K2 > 4 * K1 else math.inf
    return {"radius": r, "sigma_Y": (K1 - K2 * r * r) * r, "x_flow": x}


def aging_decay(t: ArrayLike, T_i: float, T1: float, r_m: float) -> np.ndarray:
    """U11 (Eq. (41) at γ̇ = 0, T_m ≪ T₁): T_m²/T_i² = 1/(1 + r_m (T_i²/T₁²) t)."""
    return 1.0 / (1.0 + r_m * (T_i**2 / T1**2) * np.asarray(t, dtype=float))


def aging_decay_exact(t: ArrayLike, T_i: float, T1: float, r_m: float) -> np.ndarray:
    """Eq. (41) at γ̇ = 0 solved exactly: θ' = −r_mθ²/(θ+T₁²) ⇒ T₁²/θ − T₁²/θ_i + ln(θ_i/θ) = r_m t.

    Returns θ/θ_i (by Newton on the implicit relation; reduces to `aging_decay` for T_m ≪ T₁)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    th_i, a = T_i**2, T1**2
    th = th_i / (1.0 + r_m * (th_i / a) * t)  # the T_m ≪ T₁ solution as the start
    for _ in range(50):
        F = a / th - a / th_i + np.log(th_i / th) - r_m * t
        dF = -a / th**2 - 1.0 / th
        th = th - F / dF
    return th / th_i


def aging_modulus(T: ArrayLike, K0: float, Delta: float, alpha: float, T1: float) -> np.ndarray:
    """Eq. (40): K = K₀[1 + Δ exp(−αT_m²/T₁²)]."""
    T = np.asarray(T, dtype=float)
    return K0 * (1.0 + Delta * np.exp(-alpha * T * T / T1**2))
