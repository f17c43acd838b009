"""tegap.model laws: derivatives vs central differences, limits of each relaxation law, Eq. (10)."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.model import analytic_uniform as au
from tegap.model import elasticity, meso, relaxation, strain

TH = np.array([0.04, 0.3, 1.0, 2.5, 9.0])


def fd(fun, x, h=1e-6):
    return (fun(x + h) - fun(x - h)) / (2 * h)


@pytest.mark.parametrize(
    "law",
    [
        lambda th: relaxation.constant(th, 2.0),
        lambda th: relaxation.power(th, 1.0, 3.0),
        lambda th: relaxation.power(th, 0.5, 3.0),
        lambda th: relaxation.hybrid(th, 3.0, 0.4),
        lambda th: relaxation.herschel_bulkley(th, 3.0, 0.4, 0.5),
    ],
)
def test_relaxation_derivative(law):
    g, dg = law(TH)
    assert np.allclose(dg, fd(lambda x: law(x)[0], TH), rtol=1e-6, atol=1e-9)
    assert np.all(g >= 0)


def test_relaxation_limits():
    lam1, T0 = 3.0, 0.4
    big, small = 1e6, 1e-6
    assert relaxation.hybrid(big**2, lam1, T0)[0] / (lam1 * big) == pytest.approx(1.0, rel=1e-6)
    assert relaxation.hybrid(small**2, lam1, T0)[0] / (lam1 / T0 * small**2) == pytest.approx(
        1.0, rel=1e-5
    )
    assert relaxation.hybrid(0.0, lam1, T0)[1] == pytest.approx(lam1 / T0)  # finite slope at 0
    assert relaxation.power(4.0, 1.0, lam1)[0] == pytest.approx(lam1 * 2.0)
    assert relaxation.power(0.0, 1.0, lam1)[0] == pytest.approx(0.0, abs=1e-11)
    assert np.isfinite(relaxation.power(0.0, 1.0, lam1)[1])
    hb = relaxation.herschel_bulkley(small**2, lam1, T0, 0.5)[0]
    assert hb / (lam1 * small * (1 + (small / T0) ** 0.5)) == pytest.approx(1.0, rel=1e-5)
    hb_big = relaxation.herschel_bulkley(big**2, lam1, T0, 0.5)[0]
    assert hb_big / (lam1 * big * (big / T0) ** 0.5) == pytest.approx(1.0, rel=1e-3)
    assert relaxation.constant(5.0, 2.0)[0] == pytest.approx(0.5)


def test_stress_derivatives_quartic(rng):
    e, d = rng.uniform(-0.3, 0.3, 5), rng.uniform(-0.3, 0.3, 5)
    sig, sig_d, s_e, s_d, sd_d = elasticity.stress(e, d, 1.0, 2.0)
    assert np.allclose(s_e, fd(lambda x: elasticity.stress(x, d, 1.0, 2.0)[0], e), atol=1e-8)
    assert np.allclose(s_d, fd(lambda x: elasticity.stress(e, x, 1.0, 2.0)[0], d), atol=1e-8)
    assert np.allclose(sd_d, fd(lambda x: elasticity.stress(e, x, 1.0, 2.0)[1], d), atol=1e-8)
    # σ^e = ½∂w/∂ε
    w = lambda x: elasticity.quartic_energy(x, d, 1.0, 2.0)  # noqa: E731
    assert np.allclose(sig, 0.5 * fd(w, e), atol=1e-8)


def test_aging_modulus_derivative():
    K, dK = elasticity.aging_modulus(TH, 2.0, 0.7, 1.2, 0.8)
    assert np.allclose(dK, fd(lambda x: elasticity.aging_modulus(x, 2.0, 0.7, 1.2, 0.8)[0], TH))
    assert elasticity.aging_modulus(0.0, 2.0, 0.7, 1.2, 0.8)[0] == pytest.approx(2.0 * 1.7)


@pytest.mark.parametrize("T1", [None, 0.6])
def test_meso_local_rate_derivatives(T1):
    gd = 0.7
    val, v_th, v_gd = meso.local_rate(TH, gd, 1.5, 1.3, T1)
    assert np.allclose(v_th, fd(lambda x: meso.local_rate(x, gd, 1.5, 1.3, T1)[0], TH))
    assert np.allclose(v_gd, fd(lambda x: meso.local_rate(TH, x, 1.5, 1.3, T1)[0], gd))


def _strain_fd(corot: bool, i: int, arg: int, base: list[float]) -> float:
    def f(x: float) -> float:
        a = list(base)
        a[arg] = x
        return float(strain.rates(*a, corot)[i])

    return float(fd(f, base[arg]))


@pytest.mark.parametrize("corot", [True, False])
def test_strain_jacobian(corot):
    base = [0.2, 0.1, 0.7, 1.3]  # ε, ε_d, γ̇, g
    jac = strain.jacobian(*base, corot)
    for key, i in (("e", 0), ("d", 1)):
        for arg, name in enumerate(("e", "d", "gd", "g")):
            assert jac[f"{key}_{name}"] == pytest.approx(_strain_fd(corot, i, arg, base), abs=1e-8)


def test_eq10_limits_and_consistency():
    X = np.array([1e-4, 0.5, 2.0, 10.0, 1e4])
    eps_c = au.eps_c_of_X(X)
    e5, _ = au.critical_state(1.0 / X)
    assert np.allclose(eps_c, e5, rtol=1e-14)  # Eq. (10) is Eq. (5) with x = 1/X
    assert au.eps_c_of_X(1e-6) == pytest.approx(1e-6 / 4, rel=1e-9)  # γ̇τ ≫ 1
    assert au.eps_c_of_X(1e6) == pytest.approx(1e-6, rel=1e-9)  # small strain ε^c = γ̇τ
    assert au.eps_c_of_X(2.0) == pytest.approx(0.25)  # maximum at X = 2
    assert np.all(au.eps_c_of_X(np.array([1.9, 2.1])) < 0.25)
    assert au.eps_c_of_X(10.0) == pytest.approx(0.0961538, abs=1e-7)
    # the complement without cancellation
    x = 2.5e5
    assert au.critical_complement(x) == pytest.approx(0.5 / (1 + 4 * x * x), rel=1e-15)
    assert strain.critical_state(0.3)[0] == pytest.approx(au.critical_state(0.3)[0])


def test_meso_jump_solutions_agree():
    t = np.linspace(0, 3, 7)
    assert np.allclose(au.meso_jump(t, 1.0, 2.0, 3.0), meso.jump_solution(t, 1.0, 2.0, 3.0))
    assert np.allclose(au.aging_decay(t, 0.1, 1.0, 2.0), meso.aging_decay(t, 0.1, 1.0, 2.0))


@pytest.mark.parametrize(
    "relax",
    [
        {"law": "constant", "tau": 2.0},
        {"law": "power", "n": 0.5, "lambda": 3.0},
        {"law": "hybrid", "lambda1": 3.0, "T0": 0.4},
        {"law": "herschel_bulkley", "lambda1": 3.0, "T0": 0.4, "n": 0.5},
    ],
)
def test_values_without_derivatives_are_the_same_values(relax, rng):
    """The residuals' derivative-free evaluations (1/τ, the θ reaction, σ^e) equal, bit for bit, the
    values of the full ones, θ slightly below 0 (the hybrid law's linear continuation) included."""
    from tegap.config import case_from_dict
    from tegap.model.material import MaterialModel

    th = np.concatenate([[-1e-9, 0.0], rng.uniform(0.0, 3.0, 50)])
    scale = rng.uniform(0.5, 1.5, len(th))
    for T1 in (None, 0.6):
        mat = {"K": 1.7, "eta": 0.1, "relaxation": relax, "meso": {"r_m": 1.3, "D": 1.0, "T1": T1}}
        for quartic in (False, True):
            if quartic:
                mat["elasticity"] = {"law": "quartic", "K2": 0.8}
            raw = {"name": "x", "material": mat, "drive": {"control": "rate", "value": 1.0}}
            raw["time"] = {"t_end": 1.0}
            m = MaterialModel(case_from_dict(raw).material)
            g_full, _ = m.inv_tau(th, scale)
            g, none = m.inv_tau(th, scale, derivative=False)
            np.testing.assert_array_equal(g, g_full)
            assert none is None
            gd = rng.standard_normal(len(th))
            full = m.theta_local(th, gd)
            fast = m.theta_local(th, gd, derivatives=False)
            np.testing.assert_array_equal(fast[0], full[0])
            assert fast[1] is None and fast[2] is None
            e, ed = 0.3 * rng.standard_normal((2, len(th)))
            s_full = m.stress(e, ed, th, scale)
            s = m.stress(e, ed, th, scale, partials=False)
            assert set(s) == {"sig", "sig_d"}
            np.testing.assert_array_equal(s["sig"], s_full["sig"])
            np.testing.assert_array_equal(s["sig_d"], s_full["sig_d"])


@pytest.mark.parametrize("n", [0.1, 0.2, 0.5, 1.0, 1.5])
def test_smoothed_power_has_no_offset(n):
    """T_mⁿ = θ^{n/2} smoothed near θ = 0 only: relative error ≲ θ_reg/θ (the former
    (θ+θ_reg)^{n/2} − θ_reg^{n/2} was off by θ_reg^{n/2}: 6 % at T_m = 1 for n = 0.1)."""
    reg = 1e-24
    th = np.array([1e-16, 1e-8, 0.04, 1.0, 9.0])
    g, dg = relaxation.power(th, n, 3.0, theta_reg=reg)
    exact = 3.0 * th ** (n / 2)
    assert np.allclose(g, exact, rtol=10 * reg / th.min(), atol=0.0)
    assert np.allclose(dg, 3.0 * (n / 2) * th ** (n / 2 - 1), rtol=1e-6)
    g0, dg0 = relaxation.power(np.zeros(1), n, 3.0, theta_reg=reg)  # finite slope at θ = 0
    assert g0[0] == 0.0 and np.isfinite(dg0[0]) and dg0[0] > 0
    fine = np.geomspace(1e-30, 10.0, 400)
    assert np.all(np.diff(relaxation.power(fine, n, 3.0, theta_reg=reg)[0]) > 0)  # monotone
