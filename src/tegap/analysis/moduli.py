"""Storage and loss moduli by Fourier projection (MODEL.md U7; paper Sec. "Oscillatory Rates", Eq. (50)).

Convention of Eq. (50): δγ, δσ ∝ e^{−iωt} and G ≡ G′ − iG″ = δσ/δγ. For γ = γ₀ sin ωt this reads

    σ = G′ γ₀ sin ωt + G″ γ₀ cos ωt         (G′ in phase with the strain, G″ with the rate),

so a Jeffrey material (τ constant) gives G′ = Kω²τ²/(1+ω²τ²), G″ = Kωτ/(1+ω²τ²) + ηω. Only the first
harmonic is measured; higher harmonics (large amplitude, 1/τ = λ₁T_m) are projected out.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from tegap.analysis._common import AnalysisError, clean, harmonic, last_periods

log = logging.getLogger(__name__)

I3_WARN = 0.05  # |σ̂₃|/|σ̂₁| above which the response counts as nonlinear
PERIODIC_TOL = 0.01  # relative |G(last period) − G(period before)|/|G(last period)|


def _finite(*arrays: np.ndarray) -> None:
    for a in arrays:
        if not np.all(np.isfinite(a)):
            raise AnalysisError("signal is not finite")


def _whole_periods(t: np.ndarray, omega: float, periods: float) -> tuple[float, list[str]]:
    """(periods to project over, warnings): `periods` floored to whole periods of the record.

    The record covers (t_end − t₀)ω/2π periods; the window is floor(min(periods, covered)) periods (a
    fractional window leaks the higher harmonics into the first). Below one whole period the record
    itself is used, with a warning."""
    covered = (float(t[-1]) - float(t[0])) * omega / (2.0 * math.pi)
    want = min(periods, covered)
    n = math.floor(want + 1e-9)
    notes = []
    if covered < periods * (1.0 - 1e-9):
        notes.append(
            f"the record covers {covered:.3g} periods, fewer than the {periods:g} asked "
            "(start-up included)"
        )
    if n < 1:
        notes.append(f"less than one whole period ({want:.3g}): higher harmonics leak into G′, G″")
        return want, notes
    if abs(want - n) > 1e-9:
        notes.append(
            f"{want:.4g} periods floored to {n} whole periods (a fraction leaks harmonics)"
        )
    return float(n), notes


def _project(
    t: np.ndarray, rate: np.ndarray, stress: np.ndarray, omega: float, periods: float, strain: bool
) -> complex:
    """G = σ̂/γ̂ over the last `periods` periods; `strain`: `rate` holds the strain (with drift)."""
    sel = last_periods(t, omega, periods)
    if strain:
        g_hat = complex(harmonic(t[sel], rate[sel], omega, drift=True))
    else:
        g_hat = complex(harmonic(t[sel], rate[sel], omega)) / (-1j * omega)
    if not abs(g_hat) > 0:
        raise AnalysisError("no strain oscillation at ω")
    return complex(harmonic(t[sel], stress[sel], omega)) / g_hat


def third_harmonic_ratio(t: np.ndarray, stress: np.ndarray, omega: float, periods: float) -> float:
    """I3/I1 = |σ̂₃|/|σ̂₁|, the stress projected on {1, cos kωt, sin kωt; k = 1, 2, 3} over the window."""
    sel = last_periods(t, omega, periods)
    ts, ss = t[sel], stress[sel]
    cols = [np.ones_like(ts)]
    for k in (1, 2, 3):
        cols += [np.cos(k * omega * ts), np.sin(k * omega * ts)]
    B = np.stack(cols, axis=1)
    if ts.size <= B.shape[1] or np.linalg.matrix_rank(B) < B.shape[1]:
        return float("nan")
    c, *_ = np.linalg.lstsq(B, ss, rcond=None)
    i1 = math.hypot(c[1], c[2])
    return math.hypot(c[5], c[6]) / i1 if i1 > 0 else float("nan")


def _period_check(
    t: np.ndarray, rate: np.ndarray, stress: np.ndarray, omega: float, used: float, strain: bool
) -> tuple[dict[str, Any], list[str]]:
    """G over the last whole period and over the first whole period of the window (the one before the
    last when the window is one period), and a warning when they differ by more than PERIODIC_TOL."""
    T = 2.0 * math.pi / omega
    k = max(1, math.floor(used + 1e-9) - 1)  # periods between the two compared
    if (float(t[-1]) - float(t[0])) < (k + 1) * T * (1.0 - 1e-9):
        return {}, [  # QA 7d: one whole period gave no periodicity block and said nothing
            "periodicity not checked: the record holds fewer than two whole periods (run more "
            "periods to see that the response is periodic)"
        ]
    before = t <= float(t[-1]) - k * T * (1.0 - 1e-9)
    try:
        G_last = _project(t, rate, stress, omega, 1.0, strain)
        G_prev = _project(t[before], rate[before], stress[before], omega, 1.0, strain)
    except AnalysisError as exc:  # the window's moduli stand; one period alone is too sparse
        return {}, [f"periodicity not checked: one period's output times are too few ({exc})"]
    rel = abs(G_last - G_prev) / abs(G_last) if abs(G_last) > 0 else float("inf")
    check = {
        "G1_last_period": G_last.real,
        "G2_last_period": -G_last.imag,
        "G1_earlier_period": G_prev.real,
        "G2_earlier_period": -G_prev.imag,
        "periods_apart": k,
        "rel_diff": rel,
    }
    if rel <= PERIODIC_TOL:
        return check, []
    return check, [
        f"not periodic yet: over the last period G′ = {G_last.real:.4g}, G″ = {-G_last.imag:.4g}, "
        f"{k} period(s) earlier G′ = {G_prev.real:.4g}, G″ = {-G_prev.imag:.4g} "
        f"({100 * rel:.3g} % apart > {100 * PERIODIC_TOL:g} %): run more periods"
    ]


def _measure(
    t: np.ndarray, rate: np.ndarray, stress: np.ndarray, omega: float, periods: float, strain: bool
) -> dict[str, Any]:
    """G′, G″ over whole periods, with I3/I1 and the periodicity check (see the module docstring)."""
    _finite(t, rate, stress)
    used, notes = _whole_periods(t, omega, periods)
    G = _project(t, rate, stress, omega, used, strain)
    sel = last_periods(t, omega, used)
    if strain:
        g_hat = complex(harmonic(t[sel], rate[sel], omega, drift=True))
    else:
        g_hat = complex(harmonic(t[sel], rate[sel], omega)) / (-1j * omega)
    i3 = third_harmonic_ratio(t, stress, omega, used)
    if i3 > I3_WARN:
        notes.append(
            f"I3/I1 = {i3:.3g} > {I3_WARN:g}: nonlinear response, G′ and G″ are first-harmonic moduli"
        )
    check, more = _period_check(t, rate, stress, omega, used, strain)
    notes += more
    out: dict[str, Any] = {
        "G1": G.real,
        "G2": -G.imag,
        "strain_amplitude": abs(g_hat),
        "periods_used": used,
        "I3_I1": i3,
    }
    if check:
        out["periodicity"] = check
    if notes:
        out["warning"] = "; ".join(notes)
    return clean(out)


def moduli(
    t: np.ndarray, strain: np.ndarray, stress: np.ndarray, omega: float, periods: float = 2.0
) -> dict[str, Any]:
    """G′ (G1), G″ (G2) from strain and stress records over the last `periods` periods, floored to
    whole periods.

    Both signals are projected on {1, cos ωt, sin ωt} (the strain also on t, absorbing a mean rate);
    G = σ̂/γ̂ with Â the complex amplitude of s = Re[Â e^{−iωt}]; G1 = Re G, G2 = −Im G (Eq. (50)).
    Returns {"G1", "G2", "strain_amplitude" |γ̂|, "periods_used", "I3_I1", "periodicity" (the moduli
    over the last whole period and an earlier one, see `_period_check`), "warning" if any}.
    """
    if not (omega > 0 and math.isfinite(omega)):
        raise AnalysisError(f"omega must be positive, got {omega}")
    t, strain, stress = (np.asarray(a, dtype=float) for a in (t, strain, stress))
    return _measure(t, strain, stress, omega, periods, strain=True)


def moduli_from_rate(
    t: np.ndarray, rate: np.ndarray, stress: np.ndarray, omega: float, periods: float = 2.0
) -> dict[str, Any]:
    """As `moduli`, from the shear rate γ̇ = dγ/dt instead of the strain: γ̂ = γ̇̂/(−iω) (no integration,
    so coarse output sampling costs nothing for a sinusoidal drive)."""
    if not (omega > 0 and math.isfinite(omega)):
        raise AnalysisError(f"omega must be positive, got {omega}")
    t, rate, stress = (np.asarray(a, dtype=float) for a in (t, rate, stress))
    return _measure(t, rate, stress, omega, periods, strain=False)
