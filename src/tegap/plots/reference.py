"""Gap-case figures with their analytic overlays (MODEL.md §4 S1–S4; `tegap.model.analytic_gap`).

Each function takes measured data (arrays, or sweep rows as dicts of numbers) plus the material numbers,
computes the reference curves itself from `analytic_gap`, and writes one PNG:

* `plot_band_sweep` — S1, the paper's Fig. 7: d/L and the band rate vs V, and the wall stress vs V
  (σ* while banded, the homogeneous flow curve after the band fills the gap).
* `plot_decay` — S2, Eq. (cr1): T_m and θ on a log axis in the solid with the measured slope, the exact
  2ℓ_θ and the paper's ξ_m.
* `plot_narrow_band` — S3, Eq. (cr2): θ, γ̇ across a narrow band with W, the exact cos/exp solution and
  the paper's πξ̂_m marked.
* `plot_wave` — S4, Eq. (62): the lock-in envelope |A(y)| vs exp(−(L−y) Im q), and the decay length vs ωτ
  against the exact telegraph result and Eq. (62).
* `plot_creep_banding` — viscosity bifurcation in space: γ̇(y) against the local (σ − Kε^c(y))/η.

Conventions (MODEL.md §1): γ̇ ≡ ½∂v/∂y, V = 2γ̇L for homogeneous shear; θ ≡ T_m².
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from tegap.model import analytic_gap as ag
from tegap.plots.common import label, new_figure, save


def plot_band_sweep(
    rows: Sequence[Mapping[str, float]],
    *,
    L: float,
    K: float,
    eta: float,
    lambda1: float,
    T0: float,
    f: float = 1.0,
    out: Path,
) -> Path:
    """S1 / Fig. 7 from sweep rows with keys V, d, gamma_dot_band, sigma (NaN where not measured).

    Left: d/L (measured, and V/(2γ̇_F L) capped at 1) and the band rate in units of γ̇_F (measured,
    and 1 while banded, V/(2Lγ̇_F) after); middle: 2γ̇_band/(V/L) (= L/d while banded); right: the wall
    stress with σ* and the homogeneous flow curve σ(V/2L). The metastable range 2γ̇_min L < V < 2γ̇_F L is
    shaded: there the homogeneous branch is stable too.
    """
    sig_star, gd_F = ag.equal_area_stress(K, eta, lambda1, T0, f)
    gd_min = ag.gamma_dot_min(K, eta, lambda1, T0, f)
    V = np.array([r["V"] for r in rows], dtype=float)
    order = np.argsort(V)
    V = V[order]
    d = np.array([r["d"] for r in rows], dtype=float)[order]
    gb = np.array([r["gamma_dot_band"] for r in rows], dtype=float)[order]
    sig = np.array([r["sigma"] for r in rows], dtype=float)[order]
    Vf = np.linspace(0.0, 1.1 * max(V.max(), 2 * gd_F * L), 400)
    d_ref = np.minimum(Vf / (2 * gd_F), L)
    gb_ref = np.maximum(gd_F, Vf / (2 * L))

    fig, axes = new_figure(1, 3, size=(15.5, 4.6))
    ax = axes[0, 0]
    ax.plot(Vf, d_ref / L, "k-", lw=1.2, label="d/L = V/(2γ̇_F L) (S1)")
    ax.plot(Vf, gb_ref / gd_F, "k--", lw=1.2, label="γ̇_band/γ̇_F: 1, then V/(2Lγ̇_F)")
    ax.plot(V, d / L, "o", color="C0", label="d/L measured (half-max of γ̇)")
    ax.plot(V, gb / gd_F, "s", color="C1", mfc="none", label="γ̇_band/γ̇_F measured (band max)")
    ax.set_xlabel(label("wall_velocity"))
    ax.set_ylabel("d/L, γ̇_band/γ̇_F (dimensionless)")
    ax.set_title("band width and band rate (paper Fig. 7)")

    ax = axes[0, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio_ref = np.where(Vf > 0, 2 * gb_ref * L / Vf, np.nan)
        ratio = 2 * gb * L / V
    ax.plot(Vf, ratio_ref, "k--", lw=1.2, label="2γ̇_F L/V (banded), 1 (homogeneous)")
    ax.plot(V, ratio, "s", color="C1", label="measured")
    ax.set_yscale("log")
    ax.set_xlabel(label("wall_velocity"))
    ax.set_ylabel("2γ̇_band/(V/L) (dimensionless)")
    ax.set_title("band rate over the apparent rate")

    ax = axes[0, 2]
    gh = np.linspace(gd_min * 0.9, Vf.max() / (2 * L), 200)
    ax.plot(
        2 * gh * L,
        ag.hybrid_flow_curve(gh, K, eta, lambda1, T0, f),
        "k:",
        lw=1.2,
        label="homogeneous σ(V/2L)",
    )
    ax.axhline(sig_star, color="k", lw=1.0, ls="--", label=f"σ* = {sig_star:.6g} (equal area)")
    ax.plot(V, sig, "o", color="C2", label="wall stress measured")
    ax.set_xlabel(label("wall_velocity"))
    ax.set_ylabel(label("wall_stress"))
    ax.set_title("wall stress: constant while banded")
    for a in axes.ravel():
        a.axvspan(2 * gd_min * L, 2 * gd_F * L, color="0.85", alpha=0.6, lw=0)
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7.5)
    axes[0, 2].text(
        0.5 * (2 * gd_min * L + 2 * gd_F * L),
        axes[0, 2].get_ylim()[1],  # the top: the lowest banded point sits at the bottom
        "metastable ",
        rotation=90,
        va="top",
        ha="center",
        fontsize=8,
    )
    fig.suptitle(
        f"S1 shear band: L = {L:g}, γ̇_F = {gd_F:.5g}, 2γ̇_F L = {2 * gd_F * L:.4g}, "
        f"2γ̇_min L = {2 * gd_min * L:.4g} (shaded: metastable range)"
    )
    return save(fig, out)


def plot_decay(
    y: np.ndarray,
    T_m: np.ndarray,
    theta: np.ndarray,
    *,
    interface: float,
    window: tuple[float, float],
    measured_length: float,
    sigma: float,
    K_S: float,
    lambda_S: float,
    D: float,
    r_m: float,
    f: float = 1.0,
    out: Path,
) -> Path:
    """S2: T_m and θ against the distance s from the interface into the solid (log axis), with the
    measured fit, the exact slopes exp(−s/(2ℓ_θ)) (T_m), exp(−s/ℓ_θ) (θ) and the paper's exp(−s/ξ_m)."""
    nd = ag.nonlocal_decay(sigma, K_S, lambda_S, D, r_m, f)
    s = interface - np.asarray(y, dtype=float)
    m = s > 0
    s, T, th = s[m], np.asarray(T_m)[m], np.asarray(theta)[m]
    fig, axes = new_figure(1, 1, size=(7.8, 5.0))
    ax = axes[0, 0]
    ax.semilogy(s, T, "-", color="C0", lw=2.0, label="T_m (solver)")
    ax.semilogy(s, th, "-", color="C1", lw=2.0, label="θ = T_m² (solver)")
    a, b = window
    s0 = a
    T0 = float(np.interp(s0, s[::-1], T[::-1]))
    th0 = float(np.interp(s0, s[::-1], th[::-1]))
    ss = np.linspace(0.0, s.max(), 200)
    ax.semilogy(
        ss,
        T0 * np.exp(-(ss - s0) / measured_length),
        "k-",
        lw=0.8,
        label=f"fit in [{a:g}, {b:g}]: length {measured_length:.4g}",
    )
    ax.semilogy(
        ss,
        T0 * np.exp(-(ss - s0) / nd.ell_T),
        "--",
        color="C3",
        lw=1.3,
        label=f"exact T_m: 2ℓ_θ = {nd.ell_T:.4g}",
    )
    ax.semilogy(
        ss,
        th0 * np.exp(-(ss - s0) / nd.ell_theta),
        ":",
        color="C3",
        lw=1.3,
        label=f"exact θ: ℓ_θ = {nd.ell_theta:.4g}",
    )
    ax.semilogy(
        ss,
        T0 * np.exp(-(ss - s0) / nd.xi_m),
        "-.",
        color="C4",
        lw=1.3,
        label=f"paper Eq. (cr1) T_m: ξ_m = {nd.xi_m:.4g} (= 2ℓ_θ/√2)",
    )
    ax.axvspan(a, b, color="0.9", lw=0)
    floor = max(float(th[th > 0].min()) if np.any(th > 0) else 1e-30, th0 * 1e-12)
    ax.set_ylim(floor, 2 * max(float(T.max()), float(th.max())))
    ax.set_xlabel(f"distance from the interface into the solid s {label('y').split(' ', 5)[-1]}")
    ax.set_ylabel("T_m (1/time), θ (1/time²)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(
        f"S2 nonlocal fluidization: σ = {sigma:g}, r = λ_Sσ/K_S = {nd.r:.3g}; ξ_m is "
        f"{100 * (1 - nd.xi_m / nd.ell_T):.0f}% short",
        fontsize=10,
    )
    return save(fig, out)


def plot_narrow_band(
    y: np.ndarray,
    theta: np.ndarray,
    gamma_dot: np.ndarray,
    *,
    y1: float,
    y2: float,
    sigma: float,
    K_F: float,
    lambda_F: float,
    K_S: float,
    lambda_S: float,
    D: float,
    r_m: float,
    f: float = 1.0,
    out: Path,
) -> Path:
    """S3: θ and γ̇ across a narrow band [y1, y2] with the exact θ ∝ cos(kx) / exp(−q(|x| − W/2)) at the
    condition's stress, the band W and the paper's layer thickness πξ̂_m (centred) marked."""
    W = y2 - y1
    sig_c = ag.narrow_band_stress(W, K_F, lambda_F, K_S, lambda_S, D, r_m, f)
    ell = math.sqrt(D / r_m)
    r_F = f * lambda_F * sig_c / K_F
    r_S = f * lambda_S * sig_c / K_S
    k = math.sqrt(r_F**2 - 1) / ell
    q = math.sqrt(1 - r_S**2) / ell
    xi = ag.narrow_band_xi_hat(sig_c, K_F, lambda_F, D, r_m, f)
    y = np.asarray(y, dtype=float)
    yc = 0.5 * (y1 + y2)
    x = y - yc
    shape = np.where(
        np.abs(x) <= W / 2,
        np.cos(k * x),
        math.cos(k * W / 2) * np.exp(-q * (np.abs(x) - W / 2)),
    )
    theta = np.asarray(theta, dtype=float)
    A = float(np.interp(yc, y, theta))
    fig, axes = new_figure(1, 2, size=(12.5, 4.6))
    ax = axes[0, 0]
    ax.plot(y, theta, "-", lw=2.0, color="C1", label="θ (solver)")
    ax.plot(y, A * shape, "k--", lw=1.1, label="exact: cos kx in, exp(−q(|x| − W/2)) out")
    ax.set_ylabel(label("theta"))
    ax2 = axes[0, 1]
    ax2.plot(y, gamma_dot, "-", lw=2.0, color="C0", label="γ̇ (solver)")
    ax2.set_ylabel(label("gamma_dot"))
    for a in (ax, ax2):
        a.axvspan(y1, y2, color="C2", alpha=0.15, lw=0, label=f"band W = {W:g}")
        a.axvspan(
            yc - xi["pi_xi_hat"] / 2,
            yc + xi["pi_xi_hat"] / 2,
            fill=False,
            hatch="//",
            ec="C3",
            lw=0.8,
            label=f"paper πξ̂_m = {xi['pi_xi_hat']:.3g}",
        )
        a.set_xlim(yc - 2.5 * xi["pi_xi_hat"] / 2, yc + 2.5 * xi["pi_xi_hat"] / 2)
        a.set_xlabel(label("y"))
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(
        f"S3 narrow band: selected σ = {sigma:.6g}, condition k tan(kW/2) = q gives "
        f"{sig_c:.6g} ({100 * (sigma / sig_c - 1):+.2f}%)"
    )
    return save(fig, out)


def plot_wave(
    y: np.ndarray,
    amplitude: np.ndarray,
    rows: Sequence[Mapping[str, float]],
    *,
    omega: float,
    L: float,
    K: float,
    rho: float,
    tau: float,
    eta: float = 0.0,
    out: Path,
) -> Path:
    """S4: left, |A(y)| of v at ω against exp(−(L − y) Im q); right, decay length and phase speed vs ωτ
    (rows with keys omega, decay_length, phase_speed) against the exact telegraph result and Eq. (62)."""
    ex = ag.shear_wave(omega, K, rho, tau, eta)
    y = np.asarray(y, dtype=float)
    amp = np.asarray(amplitude, dtype=float)
    fig, axes = new_figure(1, 2, size=(12.5, 4.6))
    ax = axes[0, 0]
    ax.semilogy(y, amp, "-", lw=2.0, label=f"|v̂(y)| at ω = {omega:g} (lock-in)")
    ax.semilogy(
        y,
        amp[-1] * np.exp(-(L - y) * ex["q_im"]),
        "k--",
        lw=1.1,
        label=f"exp(−(L−y) Im q), 1/Im q = {ex['decay_length']:.4g}",
    )
    ax.semilogy(
        y,
        amp[-1] * np.exp(-(L - y) / ex["decay_length_eq62"]),
        ":",
        color="C3",
        lw=1.3,
        label=f"Eq. (62): 2cτ = {ex['decay_length_eq62']:.4g}",
    )
    ax.set_xlabel(label("y"))
    ax.set_ylabel("velocity amplitude |v̂| (length/time)")
    ax.set_ylim(amp[-1] * 1e-4, amp[-1] * 2)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(f"envelope from the oscillating wall (ωτ = {omega * tau:g})")

    ax = axes[0, 1]
    om = np.array([r["omega"] for r in rows], dtype=float)
    dl = np.array([r["decay_length"] for r in rows], dtype=float)
    ps = np.array([r["phase_speed"] for r in rows], dtype=float)
    o = np.argsort(om)
    om, dl, ps = om[o], dl[o], ps[o]
    og = np.geomspace(min(om.min(), 0.2 / tau), max(om.max(), 20 / tau), 200)
    exact = [ag.shear_wave(w, K, rho, tau, eta) for w in og]
    c = math.sqrt(K / (2 * rho))
    ax.semilogx(
        og * tau,
        [e["decay_length"] for e in exact],
        "k-",
        lw=1.2,
        label="exact 1/Im q (telegraph)",
    )
    ax.axhline(2 * c * tau, color="C3", ls=":", lw=1.4, label="Eq. (62): 2cτ")
    ax.semilogx(om * tau, dl, "o", color="C0", label="decay length measured")
    ax.set_xlabel("ωτ (dimensionless)")
    ax.set_ylabel(label("decay_length"))
    axr = ax.twinx()
    axr.semilogx(og * tau, [e["phase_speed"] for e in exact], "k--", lw=1.0)
    axr.semilogx(om * tau, ps, "s", color="C1", mfc="none", label="phase speed measured (right)")
    axr.axhline(c, color="C1", ls=":", lw=1.0)
    axr.set_ylabel(label("phase_speed"))
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = axr.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2 + [], fontsize=8, loc="center right")
    ax.grid(alpha=0.3, which="both")
    ax.set_title(f"decay length and phase speed (c = {c:g}) vs ωτ", fontsize=10)
    fig.suptitle("S4 damped elastic shear wave")
    return save(fig, out)


def plot_creep_banding(
    y: np.ndarray,
    gamma_dot: np.ndarray,
    T_m: np.ndarray,
    critical_stress: np.ndarray,
    *,
    sigma: float,
    eta: float,
    out: Path,
) -> Path:
    """Viscosity bifurcation in space: γ̇(y) (log axis) against the local (σ − Kε^c(y))/η, with the
    point where Kε^c(y) = σ marked."""
    y = np.asarray(y, dtype=float)
    sc = np.asarray(critical_stress, dtype=float)
    local = np.maximum(sigma - sc, 0.0) / eta
    fig, axes = new_figure(1, 2, size=(12.5, 4.6))
    ax = axes[0, 0]
    ax.plot(y, gamma_dot, "-", lw=2.0, label="γ̇ (solver)")
    ax.plot(y, T_m, "-", lw=1.0, color="C2", label="T_m (solver)")
    ax.plot(y, local, "k--", lw=1.1, label="local (σ − Kε^c(y))/η")
    ax.set_ylabel(label("gamma_dot"))
    ax2 = axes[0, 1]
    pos = np.abs(gamma_dot) > 0
    ax2.semilogy(y[pos], np.abs(gamma_dot)[pos], "-", lw=2.0, label="|γ̇| (solver)")
    lp = local > 0
    ax2.semilogy(y[lp], local[lp], "k--", lw=1.1, label="local (σ − Kε^c(y))/η")
    ax2.set_ylabel(label("gamma_dot"))
    yc = float(np.interp(sigma, sc[::-1], y[::-1])) if sc[0] > sc[-1] else float("nan")
    for a in (ax, ax2):
        if math.isfinite(yc):
            a.axvline(yc, color="C3", ls=":", lw=1.2, label=f"Kε^c(y) = σ at y = {yc:.4g}")
        a.set_xlabel(label("y"))
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=8)
    fig.suptitle(f"Viscosity bifurcation in space under a wall stress σ = {sigma:g}")
    return save(fig, out)
