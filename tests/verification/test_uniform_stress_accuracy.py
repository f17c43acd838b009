"""Uniform core under stress control against an independent Radau solution of MODEL.md §3.

Reference: `solve_ivp(method='Radau')` of the uniform equations written here — Eq. (12)/(3a) for the
strain, Eq. (8) for θ = T_m², 1/τ = λT_m (Eq. (11), n = 1), γ̇ = (Σ − Kε)/η eliminated exactly — from
T_m = 0.1, ε = 0 under Σ = 0.5 (a fast start from γ̇ = 5 to a flowing steady state γ̇ = 5/3).

With γ̇ carried as an ODE unknown, σ^e + ηγ̇ = Σ was only an invariant, neutral along the family of
steady states: the local errors added up along it and γ̇ ended 165× rtol off at rtol 1e-8 (QA 7a;
`tegap.uniform.reduced`). Now ε comes from the constraint, which holds to round-off, and the error
of the fast start decays as the exact solution's neighbours do.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tegap import uniform
from tegap.config import case_from_dict
from tegap.results import Recorder

K, ETA, LAM, RM, SIGMA, TM0, T_END = 1.0, 0.1, 3.0, 2.0, 0.5, 0.1, 10.0


def _raw(rtol: float, corot: bool, eta: float = ETA) -> dict:
    return {
        "name": "stress-accuracy",
        "solver": "uniform",
        "material": {
            "K": K,
            "eta": eta,
            "corotational": corot,
            "relaxation": {"law": "power", "n": 1.0, "lambda": LAM},
            "meso": {"r_m": RM},
        },
        "drive": {"control": "stress", "value": SIGMA},
        "initial": {"eps_e": 0.0, "T_m": TM0},
        "time": {"t_end": T_END, "rtol": rtol, "atol": 1e-14},
        "output": {"times": {"every": 0.5}},
    }


def _reference(times: np.ndarray, corot: bool, eta: float = ETA, eps: bool = False):
    """(γ̇, T_m) at `times` (and ε, if `eps`)."""

    def rhs(t, u):
        e, ed, th = u
        g = LAM * math.sqrt(max(th, 0.0))
        gd = (SIGMA - K * e) / eta
        if corot:
            de, ded = gd * (1 - 2 * ed) - g * e, 2 * gd * e - g * ed
        else:
            de, ded = gd - g * e, 0.0
        return [de, ded, -RM * (th - gd * gd)]

    sol = solve_ivp(
        rhs,
        (0.0, times[-1]),
        [0.0, 0.0, TM0**2],
        method="Radau",
        t_eval=times,
        rtol=1e-13,
        atol=1e-15,
    )
    out = (SIGMA - K * sol.y[0]) / eta, np.sqrt(sol.y[2])
    return (*out, sol.y[0]) if eps else out


@pytest.mark.parametrize("corot", [False, True])
@pytest.mark.parametrize("rtol", [1e-6, 1e-8])
def test_stress_control_matches_radau_to_the_tolerance(rtol, corot):
    rec = Recorder()
    fin = uniform.solve(case_from_dict(_raw(rtol, corot)), rec)
    t = rec.column("t")
    gd, tm = rec.column("gamma_dot"), rec.column("T_m")
    gd_ref, tm_ref = _reference(t, corot)
    err_gd = np.abs(gd - gd_ref) / np.abs(gd_ref)
    err_tm = np.abs(tm - tm_ref) / tm_ref
    print(f"rtol {rtol:g} corot {corot}: max γ̇ error {err_gd.max():.2e}, at t_end {err_gd[-1]:.2e}")
    # the fast start's error (≤ 23 rtol measured; 165 rtol before at 1e-8), then the decay: at t_end
    # ≤ 3 rtol measured (1.65e-6 before, growing to the end)
    assert err_gd.max() < 50 * rtol and err_tm.max() < 50 * rtol
    assert err_gd[-1] < 5 * rtol and err_tm[-1] < 5 * rtol
    # the constraint holds to round-off in every frame
    assert fin.extra["stress_constraint_drift"] < 1e-14
    sig = rec.column("sigma_e") + ETA * gd
    np.testing.assert_allclose(sig, SIGMA, rtol=1e-14)


def test_hybrid_rest_branch_keeps_the_creep_relation():
    """Below the threshold the hybrid law's rate 1/τ = λ₁θ/(T₀ + T_m) ∝ T_m² vanishes with T_m, so
    q = γ̇/T_m → 0: carried with the absolute atol it became noise (QA 9b: 99 of 201 rows γ̇ < 0
    under Σ > 0, γ̇(200) = 1e-106 against 1.5e-174). On the rest branch (T_m ≪ T₀) θ decays as
    e^{−r_m t}, and so does 1/τ ∝ θ; with γ̇ = Kδ/η, δ = Σ/K − ε, Eq. (3a) gives
    −δ' = r_m δ = Kδ/η − ε/τ, i.e. γ̇ = (ε/τ)·(K/η)/(K/η − r_m): γ̇(T₀ + T_m)/(θε) = λ₁(K/η)/(K/η − r_m)."""
    lam1, T0 = 10.0, 0.05
    raw = _raw(1e-8, False)
    raw["material"]["relaxation"] = {"law": "hybrid", "lambda1": lam1, "T0": T0}
    raw["drive"]["value"] = 0.05
    raw["time"].update(t_end=200.0)
    raw["output"] = {"times": {"count": 200}}
    rec = Recorder()
    uniform.solve(case_from_dict(raw), rec)
    gd, tm, eps = rec.column("gamma_dot"), rec.column("T_m"), rec.column("eps_e")
    assert np.all(gd > 0)
    late = rec.column("t") > 100.0
    ratio = gd[late] * (T0 + tm[late]) / (tm[late] ** 2 * eps[late])
    assert tm[-1] < 1e-80  # deep on the rest branch
    np.testing.assert_allclose(ratio, lam1 * (K / ETA) / (K / ETA - RM), rtol=1e-6)  # 12.5


@pytest.mark.parametrize("corot", [False, True])
def test_viscous_dominated_creep_keeps_the_strain_accurate(corot):
    """η = 100: ηγ̇ is most of Σ (ηγ̇/σ^e ≈ 13 at t = 8), where ε = (Σ − ηγ̇)/K cancels: ε was 400× rtol
    off at t = 2 (QA 9b). There γ̇ comes from the constraint instead (`tegap.uniform.reduced.pick`)."""
    rtol, eta = 1e-8, 100.0
    raw = _raw(rtol, corot, eta)
    raw["time"]["t_end"] = 40.0
    raw["output"] = {"times": {"every": 1.0}}
    rec = Recorder()
    fin = uniform.solve(case_from_dict(raw), rec)
    t = rec.column("t")
    gd_ref, tm_ref, eps_ref = _reference(t, corot, eta, eps=True)
    late = t > 0
    err = {
        "eps": np.abs(rec.column("eps_e") - eps_ref)[late] / np.abs(eps_ref[late]),
        "gd": np.abs(rec.column("gamma_dot") - gd_ref) / np.abs(gd_ref),
        "tm": np.abs(rec.column("T_m") - tm_ref) / tm_ref,
    }
    print({k: f"{v.max() / rtol:.1f} rtol" for k, v in err.items()})
    ratio = eta * rec.column("gamma_dot")[late] / rec.column("sigma_e")[late]
    assert ratio.min() > 2  # viscous-dominated throughout (35 at t = 3, 2.8 at t = 40)
    # measured: ε 1.1 / 0.9 rtol (962 / 639 before), γ̇ 0.1 (36 / 24)
    assert err["eps"].max() < 10 * rtol and err["gd"].max() < 10 * rtol
    # T_m: 44 / 131 rtol at t ≈ 5 (22 / 13 before), gone by t = 15; T_m is controlled through ln θ,
    # whose CVODE weight rtol·|ln θ| is 11 rtol here (θ ≈ 2e-5), and γ̇ no longer pins it
    assert err["tm"].max() < 300 * rtol and err["tm"][t > 15].max() < 5 * rtol
    assert fin.extra["stress_constraint_drift"] < 1e-14


def test_quartic_creep_keeps_the_constraint_and_the_rate():
    """Quartic elasticity (Eq. (19)), constant τ, a creep from rest (QA 10b's case): with the full
    system the constraint drifted to 3.5e-6 and γ̇ ended 831× rtol off at rtol 1e-8 (2060× at 1e-10);
    ε now comes from the cubic's inner root. Reference: Radau on ε' = γ̇ − ε/τ with
    γ̇ = (Σ − (K₁ − K₂ε²)ε)/η (τ constant: θ does not feed back)."""
    K1, K2, eta, tau, sigma, t_end, rtol = 3.077, 21.69, 0.036720918, 0.3627, 0.3902, 0.6542, 1e-8
    raw = {
        "name": "quartic-creep",
        "solver": "uniform",
        "material": {
            "K": K1,
            "eta": eta,
            "relaxation": {"law": "constant", "tau": tau},
            "meso": {"r_m": 5.027},
            "elasticity": {"law": "quartic", "K2": K2},
        },
        "drive": {"control": "stress", "value": sigma},
        "time": {"t_end": t_end, "rtol": rtol, "atol": 1e-11},
        "output": {"times": {"count": 20}},
    }
    rec = Recorder()
    fin = uniform.solve(case_from_dict(raw), rec)
    t = rec.column("t")

    def rhs(_, u):
        return [(sigma - (K1 - K2 * u[0] ** 2) * u[0]) / eta - u[0] / tau]

    ref = solve_ivp(rhs, (0.0, t_end), [0.0], method="Radau", t_eval=t, rtol=1e-13, atol=1e-16)
    eps_ref = ref.y[0]
    gd_ref = (sigma - (K1 - K2 * eps_ref**2) * eps_ref) / eta
    err_gd = np.abs(rec.column("gamma_dot") - gd_ref) / np.abs(gd_ref)
    err_eps = np.abs(rec.column("eps_e") - eps_ref)[1:] / eps_ref[1:]
    print(f"quartic creep: γ̇ {err_gd.max() / rtol:.1f} rtol, ε {err_eps.max() / rtol:.1f} rtol")
    assert err_gd.max() < 30 * rtol and err_eps.max() < 30 * rtol  # measured 12.9 and 1.3
    assert fin.extra["stress_constraint_drift"] < 1e-14  # 3.5e-6 before


@pytest.mark.parametrize("rtol", [1e-6, 1e-8])
def test_start_far_below_the_heating_level_is_accurate(rtol):
    """A co-rotational power-law creep from T_m = 1e-6 with a reversal (Kε₀ > Σ: γ̇(0) = −2.88), QA 10b:
    θ ≈ θ₀ + r_m f²γ̇²t rises linearly from 1e-12, where ln θ and q = γ̇/T_m ∝ (θ₀ + at)^(−½) are
    singular: T_m ended 96× / 240× rtol off at rtol 1e-6 / 1e-8. The start now carries θ and takes γ̇
    from the constraint until heating no longer dominates (`integrate._theta_form`). Reference:
    Radau in (ε, ε_d, θ) with γ̇ = (Σ − Kε)/η."""
    K, eta, lam, rm, f, sigma, eps0, tm0, t_end = (
        3.196,
        0.006896968,
        2.697,
        0.4555,
        1.711,
        0.05563,
        0.02363,
        1e-6,
        3.278,
    )
    raw = {
        "name": "cold-start",
        "solver": "uniform",
        "material": {
            "K": K,
            "eta": eta,
            "corotational": True,
            "relaxation": {"law": "power", "n": 1.0, "lambda": lam},
            "meso": {"r_m": rm, "f": f},
        },
        "drive": {"control": "stress", "value": sigma},
        "initial": {"eps_e": eps0, "T_m": tm0},
        "time": {"t_end": t_end, "rtol": rtol, "atol": 1e-14},
        "output": {"times": {"list": [1e-6, 1e-4, 1e-2, 0.1, 1.0, t_end]}},
    }
    rec = Recorder()
    uniform.solve(case_from_dict(raw), rec)
    t = rec.column("t")

    def rhs(_, u):
        e, ed, th = u
        gd = (sigma - K * e) / eta
        g = lam * math.sqrt(max(th, 0.0))
        return [gd * (1 - 2 * ed) - g * e, 2 * gd * e - g * ed, -rm * (th - f * f * gd * gd)]

    ref = solve_ivp(
        rhs, (0.0, t_end), [eps0, 0.0, tm0**2], method="Radau", t_eval=t, rtol=1e-12, atol=1e-30
    )
    tm_ref = np.sqrt(ref.y[2])
    gd_ref = (sigma - K * ref.y[0]) / eta
    err_tm = np.abs(rec.column("T_m") - tm_ref)[1:] / tm_ref[1:]
    # γ̇ reverses near t = 0.01 (−2.88 → +0.005): there relative to its scale 2.88, else to itself
    err_gd = np.abs(rec.column("gamma_dot") - gd_ref)[1:] / np.abs(gd_ref[1:])
    near = np.abs(t[1:] - 1e-2) < 1e-9
    err_gd[near] *= np.abs(gd_ref[1:][near]) / np.max(np.abs(gd_ref))
    print(f"rtol {rtol:g}: T_m {err_tm.max() / rtol:.1f} rtol, γ̇ {err_gd.max() / rtol:.1f} rtol")
    assert err_tm.max() < 20 * rtol and err_gd.max() < 20 * rtol  # measured 3.3 / 7.2 (T_m)
