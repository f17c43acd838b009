"""Gap references S1–S4 (tegap.model.analytic_gap) against limits and independent numerics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tegap.model import analytic_gap as ag

P = {"K": 1.0, "eta": 0.02, "lambda1": 10.0, "T0": 0.05}


def _gd_local(sig: float, theta: np.ndarray, K, eta, lambda1, T0) -> np.ndarray:
    """γ̇ = σ/(Kτ + η) with τ = (T₀ + T)/(λ₁T²) written out again (independent of the module)."""
    T = np.sqrt(theta)
    out = np.zeros_like(T)
    m = T > 0
    tau = (T0 + T[m]) / (lambda1 * T[m] ** 2)
    out[m] = sig / (K * tau + eta)
    return out


# ---------------------------------------------------------------------------------------------- S1
def test_flow_curve_small_strain_closed_form():
    gd = np.array([0.01, 0.3, 2.0, 50.0])
    K, eta, l1, T0 = P.values()
    expected = K / l1 + K * T0 / (l1 * gd) + eta * gd  # σ = Kγ̇τ + ηγ̇, T_m = γ̇
    np.testing.assert_allclose(ag.hybrid_flow_curve(gd, **P), expected, rtol=1e-14)
    np.testing.assert_allclose(ag.hybrid_flow_curve(-gd, **P), -expected, rtol=1e-14)


def test_flow_curve_corotational_has_max_and_min():
    gd = np.logspace(-5, 3, 20001)
    s = ag.hybrid_flow_curve(gd, **P, corotational=True)
    ds = np.diff(s)
    sign_changes = np.count_nonzero(np.diff(np.sign(ds)) != 0)
    assert sign_changes == 2  # up, down, up
    # local maximum where 2γ̇τ = 1 (ε^c = 1/4): γ̇τ = 0.1 + 0.005/γ̇ = 0.5 → γ̇ = 0.0125, σ ≈ 0.25
    i = int(np.argmax(s[gd < 1.0]))
    assert gd[i] == pytest.approx(0.0125, rel=2e-3)
    assert s[i] == pytest.approx(0.25 + 0.02 * 0.0125, rel=1e-6)


def test_gamma_dot_min_is_flow_curve_minimum():
    gd = np.linspace(0.05, 5.0, 200001)
    s = ag.hybrid_flow_curve(gd, **P)
    i = int(np.argmin(s))
    assert ag.gamma_dot_min(**P) == pytest.approx(gd[i], rel=1e-4)
    assert ag.gamma_dot_min(**P) == pytest.approx(0.5, rel=1e-14)  # sqrt(1·0.05/(10·0.02))
    assert ag.sigma_min(**P) == pytest.approx(s[i], rel=1e-9)


def test_fluid_rates_are_flow_curve_roots():
    sig = 0.15
    lo, hi = ag.hybrid_fluid_rate(sig, **P)
    assert lo < ag.gamma_dot_min(**P) < hi
    np.testing.assert_allclose(ag.hybrid_flow_curve(np.array([lo, hi]), **P), sig, rtol=1e-12)
    assert ag.hybrid_fluid_rate(0.119, **P) is None  # below σ_min = 0.12


@pytest.mark.parametrize("T0", [0.05, 0.5, 2.0])
def test_equal_area_residual_vanishes_independent_quadrature(T0):
    p = {**P, "T0": T0}
    sig, gdF = ag.equal_area_stress(**p)
    assert sig > ag.sigma_min(**p)
    assert gdF > ag.gamma_dot_min(**p)
    # the fluid state is a fixed point θ_F = γ̇(σ*, θ_F)²
    theta_F = gdF**2
    assert _gd_local(sig, np.array([theta_F]), **p)[0] == pytest.approx(gdF, rel=1e-10)
    # ∫₀^{θ_F} [θ − γ̇²] dθ by a fine trapezoid directly in θ; compare to ∫ θ dθ = θ_F²/2 scale
    th = np.linspace(0.0, theta_F, 400001)
    F = th - _gd_local(sig, th, **p) ** 2
    area = float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(th)))
    assert abs(area) < 1e-8 * theta_F**2
    # and it is a genuine sign change: ±1% in σ moves the area off zero with opposite signs
    F_lo = th - _gd_local(sig * 0.99, th, **p) ** 2
    assert float(np.sum(0.5 * (F_lo[1:] + F_lo[:-1]) * np.diff(th))) > 0


def test_equal_area_f_scaling():
    # θ' = θ/f² maps f onto f = 1 with λ₁ → fλ₁, T₀ → T₀/f (Sec. "T_m-Dynamics": f rescales T_m only)
    f = 2.5
    s_f, g_f = ag.equal_area_stress(**P, f=f)
    s_1, g_1 = ag.equal_area_stress(P["K"], P["eta"], f * P["lambda1"], P["T0"] / f)
    assert s_f == pytest.approx(s_1, rel=1e-10)
    assert g_f == pytest.approx(g_1, rel=1e-10)


def _front_velocity(sig: float, p: dict, theta_F: float) -> float:
    """Explicit FD run of ∂_tθ = ∂²θ − (θ − γ̇(σ,θ)²) (D = r_m = 1) from a step: front drift rate."""
    n, dx = 301, 0.2
    y = np.arange(n) * dx
    th = np.where(y > 30.0, theta_F, 0.0)
    dt = 0.01
    pos = []
    for step in range(30001):
        lap = np.empty_like(th)
        lap[1:-1] = th[2:] - 2 * th[1:-1] + th[:-2]
        lap[0] = 2 * (th[1] - th[0])
        lap[-1] = 2 * (th[-2] - th[-1])
        th = th + dt * (lap / dx**2 - (th - _gd_local(sig, th, **p) ** 2))
        if step % 5000 == 0 and step >= 10000:
            pos.append(dx * np.count_nonzero(th < 0.5 * theta_F))
    return (pos[-1] - pos[0]) / (dt * 20000)


def test_equal_area_selects_stationary_front():
    # the solid grows (front moves to +y) below σ*, the fluid grows above it
    p = {**P, "T0": 0.5}
    sig, gdF = ag.equal_area_stress(**p)
    smin = ag.sigma_min(**p)
    ds = 0.3 * (sig - smin)
    v_lo = _front_velocity(sig - ds, p, ag.hybrid_fluid_rate(sig - ds, **p)[1] ** 2)
    v_hi = _front_velocity(sig + ds, p, ag.hybrid_fluid_rate(sig + ds, **p)[1] ** 2)
    v_0 = _front_velocity(sig, p, gdF**2)
    assert v_lo > 0.01
    assert v_hi < -0.01
    assert abs(v_0) < 0.05 * min(v_lo, -v_hi)


def test_band_width_and_healing_length():
    assert ag.band_width(4.0, 0.5) == pytest.approx(4.0)  # V/(2γ̇_F)
    assert ag.band_width(-4.0, 0.5) == pytest.approx(4.0)
    gdF = 20.0
    th = gdF**2
    sig = float(ag.hybrid_flow_curve(np.array([gdF]), **P)[0])  # σ with γ̇_F = 20 on the flow curve
    exact, approx = ag.healing_length(sig, gdF, **P, D=4.0, r_m=1.0)
    # F'(θ_F) = 1 − d(γ̇²)/dθ at θ_F by central difference of the closed-form γ̇(σ, θ)
    h = 1e-4 * th
    g2 = _gd_local(sig, np.array([th - h, th + h]), **P) ** 2
    Fp = 1.0 - (g2[1] - g2[0]) / (2 * h)
    assert exact == pytest.approx(2.0 / math.sqrt(Fp), rel=1e-6)  # ℓ = sqrt(D/r_m) = 2
    assert approx == pytest.approx(exact, rel=0.05)  # T_F ≫ T_min: the MODEL.md approximation


# ---------------------------------------------------------------------------------------------- S2
def test_nonlocal_decay_sqrt2_identity_and_values():
    res = ag.nonlocal_decay(sigma=0.06, K_S=1.0, lambda_S=10.0, D=1.0, r_m=1.0)
    assert res.r == pytest.approx(0.6)
    assert res.ell_theta == pytest.approx(1.0 / math.sqrt(1 - 0.36))
    assert res.ell_T == pytest.approx(2.0 * res.ell_theta)
    assert res.ell_T == pytest.approx(math.sqrt(2.0) * res.xi_m, rel=1e-14)
    with pytest.raises(ValueError):
        ag.nonlocal_decay(sigma=0.1, K_S=1.0, lambda_S=10.0, D=1.0, r_m=1.0)


def test_nonlocal_decay_matches_fd_solution():
    # D θ'' = r_m(θ − (fλε)²θ) on [0, 60], θ(0) = 1, θ'(60) = 0: fit the log slope well inside
    D, r_m, f, lam, K, sig = 2.0, 0.5, 1.5, 4.0, 3.0, 0.3
    r = f * lam * sig / K
    n = 6001
    y = np.linspace(0.0, 60.0, n)
    h = y[1] - y[0]
    a = r_m * (1.0 - r * r) / D
    from scipy.linalg import solve_banded

    ab = np.zeros((3, n))
    ab[0, 1:] = 1.0  # super-diagonal
    ab[1, :] = -2.0 - a * h * h
    ab[2, :-1] = 1.0  # sub-diagonal
    ab[1, 0], ab[0, 1] = 1.0, 0.0  # θ(0) = 1
    ab[2, n - 2] = 2.0  # θ'(60) = 0 (ghost node)
    b = np.zeros(n)
    b[0] = 1.0
    th = solve_banded((1, 1), ab, b)
    m = (y > 2) & (y < 15)
    slope = np.polyfit(y[m], np.log(th[m]), 1)[0]
    res = ag.nonlocal_decay(sig, K, lam, D, r_m, f=f)
    assert -1.0 / slope == pytest.approx(res.ell_theta, rel=1e-4)
    slope_T = np.polyfit(y[m], np.log(np.sqrt(th[m])), 1)[0]
    assert -1.0 / slope_T == pytest.approx(res.ell_T, rel=1e-4)


def test_nonlocal_decay_hybrid_limits():
    pure = ag.nonlocal_decay(0.05, 1.0, 10.0, 1.0, 1.0)
    hot = ag.nonlocal_decay(0.05, 1.0, 10.0, 1.0, 1.0, T0=1e-6, T_m=1.0)
    cold = ag.nonlocal_decay(0.05, 1.0, 10.0, 1.0, 1.0, T0=1.0, T_m=0.0)
    assert hot.ell_theta == pytest.approx(pure.ell_theta, rel=1e-5)
    assert cold.ell_theta == pytest.approx(1.0)  # far tail: ℓ = sqrt(D/r_m)


# ---------------------------------------------------------------------------------------------- S3
NB = {"K_F": 1.0, "lambda_F": 20.0, "K_S": 1.0, "lambda_S": 10.0, "D": 1.0, "r_m": 1.0}


def test_narrow_band_condition_holds():
    W = 2.0
    sig = ag.narrow_band_stress(W, **NB)
    r_F, r_S = 20 * sig, 10 * sig
    k, q = math.sqrt(r_F**2 - 1), math.sqrt(1 - r_S**2)
    assert k * math.tan(k * W / 2) == pytest.approx(q, rel=1e-10)
    assert 0.05 < sig < 0.1
    assert k * W / 2 < math.pi / 2


def test_narrow_band_small_W_limit():
    # W → 0: σ → K_S/(fλ_S) with sqrt(1 − r_S²) ≈ (r_F² − 1)W/(2ℓ) (tan x ≈ x)
    W = 1e-3
    sig = ag.narrow_band_stress(W, **NB)
    r_F, r_S = 20 * sig, 10 * sig
    assert sig == pytest.approx(0.1, rel=1e-4)
    assert math.sqrt(1 - r_S**2) == pytest.approx((r_F**2 - 1) * W / 2, rel=1e-3)


def test_narrow_band_large_W_limit():
    # W → ∞: kW → π (the band holds one half-wave of θ), σ → K_F/(fλ_F)
    W = 2000.0
    sig = ag.narrow_band_stress(W, **NB)
    k = math.sqrt((20 * sig) ** 2 - 1)
    assert k * W == pytest.approx(math.pi, rel=2e-3)
    assert k * W < math.pi
    xi = ag.narrow_band_xi_hat(sig, 1.0, 20.0, 1.0, 1.0)
    assert xi["pi_over_k"] == pytest.approx(math.pi / k)
    assert xi["pi_xi_hat"] == pytest.approx(math.sqrt(2) * math.pi / k)  # the paper's is not W


def test_narrow_band_is_marginal_mode_of_fd_operator():
    # Lθ = Dθ'' − r_m(1 − r(y)²)θ: the stationary band is the zero eigenvalue of the top mode
    W = 3.0
    sig = ag.narrow_band_stress(W, **NB)
    n = 4001
    y = np.linspace(-40, 40, n)
    h = y[1] - y[0]
    r = np.where(np.abs(y) < W / 2, 20 * sig, 10 * sig)
    r[np.isclose(np.abs(y), W / 2)] = math.sqrt(0.5 * ((20 * sig) ** 2 + (10 * sig) ** 2))
    from scipy.linalg import eigh_tridiagonal

    d = -2.0 / h**2 - (1.0 - r**2)
    e = np.ones(n - 1) / h**2
    top = eigh_tridiagonal(d, e, select="i", select_range=(n - 1, n - 1))[0][0]
    scale = (20 * sig) ** 2 - 1
    assert abs(top) < 2e-3 * scale
    sig2 = 1.02 * sig
    r2 = np.where(np.abs(y) < W / 2, 20 * sig2, 10 * sig2)
    top2 = eigh_tridiagonal(-2.0 / h**2 - (1 - r2**2), e, select="i", select_range=(n - 1, n - 1))
    assert top2[0][0] > 10 * abs(top)  # a higher σ makes the band grow


# ---------------------------------------------------------------------------------------------- S4
def test_wave_elastic_limit():
    w = ag.shear_wave(omega=50.0, K=2.0, rho=1.0, tau=1e4)  # ωτ = 5e5
    assert w["c"] == pytest.approx(1.0)
    assert w["phase_speed"] == pytest.approx(1.0, rel=1e-9)
    assert w["decay_length"] == pytest.approx(2 * 1.0 * 1e4, rel=1e-9)  # 2cτ, Eq. (62)
    assert w["decay_length_eq62"] == pytest.approx(2e4)


def test_wave_diffusive_limit():
    # ωτ ≪ 1: q² ≈ iω/(c²τ), Re q = Im q = sqrt(ω/(2c²τ))
    omega, tau, K, rho = 1e-3, 1.0, 8.0, 1.0
    c2 = K / (2 * rho)
    q = ag.telegraph_wavenumber(omega, K, rho, tau)
    expected = math.sqrt(omega / (2 * c2 * tau))
    assert q.real == pytest.approx(expected, rel=1e-3)
    assert q.imag == pytest.approx(expected, rel=1e-3)


def test_wave_satisfies_telegraph_dispersion_and_kelvin_voigt():
    omega, K, rho, tau = 3.0, 5.0, 2.0, 0.7
    q = ag.telegraph_wavenumber(omega, K, rho, tau)
    # ρ(−ω² − iω/τ) = −(K/2) q²
    lhs = rho * (-(omega**2) - 1j * omega / tau)
    assert abs(lhs + 0.5 * K * q * q) < 1e-12 * abs(lhs)
    assert q.real > 0 and q.imag > 0
    # τ → ∞ with η: σ̂ = (K − iωη)γ̂ ⇒ q² = 2ρω²/(K − iωη)
    eta = 0.4
    qv = ag.telegraph_wavenumber(omega, K, rho, math.inf, eta=eta)
    assert abs(qv * qv - 2 * rho * omega**2 / (K - 1j * omega * eta)) < 1e-12 * abs(qv) ** 2


def test_shear_band_bundle_consistent():
    sb = ag.shear_band(V=40.0, **P, D=1.0, r_m=1.0, L=100.0)
    sig, gdF = ag.equal_area_stress(**P)
    assert sb["sigma_star"] == sig and sb["gamma_dot_F"] == gdF
    assert sb["d"] == pytest.approx(40.0 / (2 * gdF))
    assert sb["V_localize"] == pytest.approx(2 * 0.5 * 100.0)
    assert ag.shear_band(V=1e4, **P, D=1.0, r_m=1.0, L=100.0)["d"] == 100.0
