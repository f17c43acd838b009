"""Storage and loss moduli by Fourier projection (MODEL.md U7; paper Sec. "Oscillatory Rates", Eq. (50)).

Convention of Eq. (50): δγ, δσ ∝ e^{−iωt} and G ≡ G′ − iG″ = δσ/δγ. For γ = γ₀ sin ωt this reads

    σ = G′ γ₀ sin ωt + G″ γ₀ cos ωt         (G′ in phase with the strain, G″ with the rate),

so a Jeffrey material (τ constant) gives G′ = Kω²τ²/(1+ω²τ²), G″ = Kωτ/(1+ω²τ²) + ηω. Only the first
harmonic is measured; higher harmonics (large amplitude, 1/τ = λ₁T_m) are projected out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tegap.analysis._common import AnalysisError, clean, harmonic, last_periods, periods_note


def _finite(*arrays: np.ndarray) -> None:
    for a in arrays:
        if not np.all(np.isfinite(a)):
            raise AnalysisError("signal is not finite")


def _from_amplitudes(g_hat: complex, s_hat: complex) -> dict[str, Any]:
    if not abs(g_hat) > 0:
        raise AnalysisError("no strain oscillation at ω")
    G = s_hat / g_hat
    return clean({"G1": G.real, "G2": -G.imag, "strain_amplitude": abs(g_hat)})


def moduli(
    t: np.ndarray, strain: np.ndarray, stress: np.ndarray, omega: float, periods: float = 2.0
) -> dict[str, Any]:
    """G′ (G1), G″ (G2) from strain and stress records over the last `periods` periods.

    Both signals are projected on {1, cos ωt, sin ωt} (the strain also on t, absorbing a mean rate);
    G = σ̂/γ̂ with Â the complex amplitude of s = Re[Â e^{−iωt}]; G1 = Re G, G2 = −Im G.
    Returns {"G1", "G2", "strain_amplitude" |γ̂|}.
    """
    t, strain, stress = (np.asarray(a, dtype=float) for a in (t, strain, stress))
    _finite(t, strain, stress)
    sel = last_periods(t, omega, periods)
    g_hat = complex(harmonic(t[sel], strain[sel], omega, drift=True))
    s_hat = complex(harmonic(t[sel], stress[sel], omega))
    return {**_from_amplitudes(g_hat, s_hat), **periods_note(t, omega, periods)}


def moduli_from_rate(
    t: np.ndarray, rate: np.ndarray, stress: np.ndarray, omega: float, periods: float = 2.0
) -> dict[str, Any]:
    """As `moduli`, from the shear rate γ̇ = dγ/dt instead of the strain: γ̂ = γ̇̂/(−iω) (no integration,
    so coarse output sampling costs nothing for a sinusoidal drive)."""
    if not (omega > 0 and math.isfinite(omega)):
        raise AnalysisError(f"omega must be positive, got {omega}")
    t, rate, stress = (np.asarray(a, dtype=float) for a in (t, rate, stress))
    _finite(t, rate, stress)
    sel = last_periods(t, omega, periods)
    r_hat = complex(harmonic(t[sel], rate[sel], omega))
    s_hat = complex(harmonic(t[sel], stress[sel], omega))
    return {**_from_amplitudes(r_hat / (-1j * omega), s_hat), **periods_note(t, omega, periods)}
