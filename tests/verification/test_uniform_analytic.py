"""Uniform ODE core vs the closed forms of MODEL.md §4 (U1–U12) and REFERENCE-NUMBERS.md.

Expected values come from `tegap.model.analytic_uniform` or the reference table, never from the solver.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from tegap.config import load_case
from tegap.model import analytic_uniform as au
from tegap.results import Recorder
from tegap.uniform import flow_curve, solve

CASES = Path(__file__).resolve().parents[2] / "cases" / "uniform"


def run(name: str, *overrides: str):
    case = load_case(CASES / name, list(overrides))
    rec = Recorder()
    fin = (flow_curve if case.flow_curve is not None else solve)(case, rec)
    return rec, fin


def col(rec: Recorder, name: str) -> np.ndarray:
    return rec.column(name)


def peak(t: np.ndarray, y: np.ndarray, kind: str = "max") -> tuple[float, float]:
    """Extremum by a parabola through the extreme sample and its neighbours."""
    i = int(np.argmax(y) if kind == "max" else np.argmin(y))
    a, b, c = np.polyfit(t[i - 1 : i + 2] - t[i], y[i - 1 : i + 2], 2)
    tp = -b / (2 * a)
    return float(c - b * b / (4 * a)), float(t[i] + tp)


# ------------------------------------------------------------------------------------- U3, U4
@pytest.mark.parametrize(
    ("gd_f", "eps10"),
    [(0.2, 0.172414), (2.0, 0.117663)],  # the two points of the case's sweep (Fig. 2)
)
def test_polymer_jump_matches_eq14(gd_f, eps10):
    rec, fin = run("polymer-jump.yaml", f"drive.value={gd_f}")
    t = col(rec, "t")
    e_ref, d_ref = au.jump_corotational(t, 0.1, gd_f, 1.0)
    assert np.max(np.abs(col(rec, "eps_e") - e_ref)) < 1e-8
    assert np.max(np.abs(col(rec, "eps_d") - d_ref)) < 1e-8
    assert fin.final["eps_e"] == pytest.approx(eps10, abs=5e-7)


def test_polymer_jump_small_strain_matches_eq13():
    rec, _ = run("polymer-jump.yaml", "material.corotational=false")
    t = col(rec, "t")
    assert np.max(np.abs(col(rec, "eps_e") - au.jump_small_strain(t, 0.1, 0.2, 1.0))) < 1e-9


def test_meso_temperature_after_jump_matches_eq9():
    rec, _ = run("overshoot.yaml")
    t = col(rec, "t")
    ref = au.meso_jump(t, 1.0, 2.0, 3.0)
    assert np.max(np.abs(col(rec, "T_m") / ref - 1)) < 1e-8


# ------------------------------------------------------------------------------------- U5
@pytest.mark.parametrize(
    ("T_i", "corot", "kind", "value", "when"),
    [  # the two points of overshoot.yaml's sweep (Fig. 4 upper and lower curve)
        (1.0, "false", "max", 0.145424, 0.117533),
        (4.0, "false", "min", 0.055258, 0.0922126),
        (1.0, "true", "max", 0.140263, 0.102312),
        (4.0, "true", "min", 0.0546484, 0.0931396),
    ],
)
def test_fig4_extremum_matches_reference(T_i, corot, kind, value, when):
    rec, _ = run(
        "overshoot.yaml",
        f"initial.T_m={T_i}",
        f"material.corotational={corot}",
        "time.t_end=0.3",
        "output.times={count: 3000}",
    )
    v, tv = peak(col(rec, "t"), col(rec, "eps_e"), kind)
    assert v == pytest.approx(value, rel=2e-6)
    assert tv == pytest.approx(when, rel=2e-5)


def test_fig4_corotational_tends_to_eq10():
    rec, fin = run("overshoot.yaml", "material.corotational=true", "time.t_end=20")
    assert fin.final["eps_e"] == pytest.approx(float(au.eps_c_of_X(10.0)), rel=1e-7)
    # U12: N1 = 2K eps_d -> 4K/(4 + lambda1^2)
    assert rec.frames[-1].scalars["N1"] == pytest.approx(au.normal_stress_n1(1.0, 10.0), rel=1e-7)


# ------------------------------------------------------------------------------------- U6
def test_rate_inversion_matches_eq13_table():
    rec, _ = run("rate-inversion.yaml")
    t, e = col(rec, "t"), col(rec, "eps_e")
    tau = 1.0 / (10.0 * 0.5)
    e1 = au.relax_small_strain(1.0, 0.0, 0.1, tau)
    e3 = au.relax_small_strain(2.0, e1, -0.1, tau)
    e5 = au.relax_small_strain(2.0, e3, 0.1, tau)
    ref = np.where(
        t <= 1,
        au.relax_small_strain(t, 0.0, 0.1, tau),
        np.where(
            t <= 3,
            au.relax_small_strain(t - 1, e1, -0.1, tau),
            au.relax_small_strain(t - 3, e3, 0.1, tau),
        ),
    )
    assert np.max(np.abs(e - ref)) < 1e-9
    for tk, ek, paper in [(1.0, e1, 0.0993262), (3.0, e3, -0.099991), (5.0, e5, 0.0999909)]:
        k = int(np.argmin(np.abs(t - tk)))
        assert e[k] == pytest.approx(ek, abs=1e-9)
        assert e[k] == pytest.approx(paper, abs=1e-6)


def test_rate_inversion_corotational_first_leg_is_eq14():
    rec, _ = run("rate-inversion.yaml", "material.corotational=true", "time.t_end=1.0")
    e_ref, d_ref = au.jump_corotational(1.0, 0.0, 0.5, 0.2)
    s = rec.frames[-1].scalars
    assert s["eps_e"] == pytest.approx(float(e_ref), abs=1e-9)
    assert s["eps_d"] == pytest.approx(float(d_ref), abs=1e-9)
    assert s["eps_e"] == pytest.approx(0.0959128, abs=1e-7)
    assert s["eps_d"] == pytest.approx(0.0186156, abs=1e-7)


# ------------------------------------------------------------------------------------- U2, U12
def test_fig1_flow_curve():
    rec, fin = run("flow-curve.yaml")
    gd, s = col(rec, "gamma_dot"), col(rec, "sigma")
    ref = au.hybrid_flow_curve(gd, 1e7, 0.05, 4e-6, 1e-5)
    assert np.max(np.abs(s / ref - 1)) < 1e-12
    visc = col(rec, "viscosity")
    assert visc[0] == pytest.approx(9.99e5, rel=1e-3)
    assert visc[-1] == pytest.approx(0.05001, rel=1e-4)
    k = int(np.argmin(np.abs(gd - 1.0)))
    assert col(rec, "eps_d")[k] == pytest.approx(0.5, abs=1e-9)
    assert col(rec, "N1")[k] == pytest.approx(1e7, rel=1e-9)
    assert fin.energy["residual"] < 1e-12
    # plateau: sigma within 10 % of K eps_c = 10 Pa over [9.1e-5, 20] /s (5.3 decades)
    dense = np.geomspace(1e-5, 1e3, 4001)
    sig = au.hybrid_flow_curve(dense, 1e7, 0.05, 4e-6, 1e-5)
    inside = dense[np.abs(sig / 10 - 1) < 0.1]
    assert inside[0] == pytest.approx(9.1e-5, rel=0.01)
    assert inside[-1] == pytest.approx(20.0, rel=0.01)


def test_flow_curve_normal_stress_u12():
    rec, _ = run(
        "flow-curve.yaml",
        "material.relaxation={law: power, n: 1.0, lambda: 10.0}",
        "material.K=1.0",
        "flow_curve.rates={list: [0.01, 1.0, 100.0]}",
    )
    for n1 in col(rec, "N1"):
        # rel 1e-9: the power law smooths T_m = sqrt(θ + θ_reg) − sqrt(θ_reg), θ_reg = 1e-24
        assert n1 == pytest.approx(au.normal_stress_n1(1.0, 10.0), rel=1e-9)


# ------------------------------------------------------------------------------------- U8, U9
def test_bifurcation_below_threshold_decays_at_r_T():
    rec, fin = run("bifurcation-power1.yaml", "drive.value=9.5")
    t, tm = col(rec, "t"), col(rec, "T_m")
    m = t > 2000  # r_T is reached late: at t = 1000 the local rate is still 0.5 % higher
    rate = -np.polyfit(t[m], np.log(tm[m]), 1)[0]
    expected = float(au.r_T(9.5 / 100.0, 0.1, 0.1))
    print(f"late decay rate {rate:.7g}, Eq. (51) r_T = {expected:.7g}")
    assert rate == pytest.approx(expected, rel=1e-4)
    assert rate == pytest.approx(0.004875, rel=1e-4)
    assert fin.final["gamma_dot"] < 1e-3
    # slow stage: rate/T_m -> eps/eps_c = sigma/(K eps_c), Eq. (27)
    assert rec.frames[-1].scalars["gamma_dot"] / tm[-1] == pytest.approx(0.95, rel=1e-5)
    assert fin.energy["residual"] < 1e-7


def test_bifurcation_above_threshold_flows():
    _, fin = run("bifurcation-power1.yaml", "drive.value=10.5", "time.t_end=8000")
    expected = au.bifurcation_final_rate(10.5, 100.0, 0.1, 0.01)
    assert expected == pytest.approx(50.0)
    # rel 1e-8 (measured −7e-10 at rtol 1e-9; −5e-8 while γ̇ was carried with a drifting constraint)
    assert fin.final["gamma_dot"] == pytest.approx(expected, rel=1e-8)


def test_bifurcation_corotational_threshold():
    eps_c = float(au.eps_c_of_X(10.0))
    assert au.bifurcation_threshold(100.0, eps_c) == pytest.approx(9.6154, abs=1e-4)
    _, fin = run(
        "bifurcation-power1.yaml",
        "material.corotational=true",
        "drive.value=9.9",
        "time.t_end=8000",
    )
    expected = au.bifurcation_final_rate(9.9, 100.0, eps_c, 0.01)
    # rel 1e-7: γ̇ = (σ − σ^e)/η amplifies the tolerance-level error of σ^e by σ/(σ − Kε^c) ≈ 35
    # (measured 1.3e-8 at rtol 1e-9; −1.1e-6 while the constraint σ^e + ηγ̇ = Σ drifted)
    assert fin.final["gamma_dot"] == pytest.approx(expected, rel=1e-7)
    assert fin.final["gamma_dot"] == pytest.approx(28.4615, rel=1e-5)


def _hybrid_root(sigma: float) -> float:
    f = lambda g: float(au.hybrid_flow_curve(g, 100.0, 0.01, 10.0, 0.1, corotational=False)) - sigma  # noqa: E731
    return brentq(f, 10.0, 1e4, xtol=1e-14)


def test_bifurcation_hybrid_branches():
    _, up = run("bifurcation-hybrid.yaml", "drive.value=10.5", "time.t_end=8000")
    # measured −2.5e-10 at rtol 1e-9 (−5.5e-7 while the constraint σ^e + ηγ̇ = Σ drifted)
    assert up.final["gamma_dot"] == pytest.approx(_hybrid_root(10.5), rel=1e-8)
    _, down = run("bifurcation-hybrid.yaml", "drive.value=9.5", "time.t_end=3000")
    assert down.final["gamma_dot"] < 1e-3
    assert down.final["eps_e"] == pytest.approx(0.095, rel=1e-4)


def test_stress_jump_eq39():
    rec, fin = run("stress-jump.yaml")
    gd_i = 100.0  # critical state at sigma_i = 11: K/lambda1 + eta rate_i
    eps2, gd2 = au.stress_jump_intermediate(11.0, 5.0, 0.1, gd_i)
    assert rec.frames[0].scalars["gamma_dot"] == pytest.approx((5.0 - 10.0) / 0.01)  # jump by Δσ/η
    assert fin.final["eps_e"] / 0.1 == pytest.approx(0.454546, abs=2e-6)
    assert fin.final["gamma_dot"] / gd_i == pytest.approx(0.454536, abs=2e-6)
    assert fin.final["eps_e"] == pytest.approx(eps2, rel=1e-5)
    assert fin.final["gamma_dot"] == pytest.approx(gd2, rel=5e-5)


# ------------------------------------------------------------------------------------- U10, U11
def test_static_yield_radius_and_stress():
    rec, fin = run("static-yield.yaml")
    sy = fin.extra["static_yield"]
    ref = au.static_yield(1.0, 2.0)
    assert ref["radius"] == pytest.approx(0.408248, abs=1e-6)
    assert ref["sigma_Y"] == pytest.approx(0.272166, abs=1e-6)
    assert ref["x_flow"] == pytest.approx(0.707107, abs=1e-6)
    assert math.hypot(sy["eps_e"], sy["eps_d"]) == pytest.approx(ref["radius"], rel=1e-8)
    assert sy["sigma_e"] == pytest.approx(ref["sigma_Y"], rel=1e-8)
    # the wall stress at yield exceeds sigma_Y only by the viscous part eta*rate
    assert sy["sigma"] == pytest.approx(ref["sigma_Y"] + 0.01 * sy["gamma_dot"], rel=1e-6)
    assert sy["t"] < 40.0 and fin.final["t"] == pytest.approx(sy["t"])
    assert rec.frames[-1].t == pytest.approx(sy["t"])


def test_aging_decay_u11():
    rec, fin = run("aging.yaml")
    t, th = col(rec, "t"), col(rec, "theta")
    ratio = th / 1e-4
    assert np.max(np.abs(ratio / au.aging_decay_exact(t, 0.01, 1.0, 1.0) - 1)) < 1e-6
    # the T_m << T_1 law of U11 holds to O(T_i^2/T_1^2)
    assert np.max(np.abs(ratio / au.aging_decay(t, 0.01, 1.0, 1.0) - 1)) < 3e-3
    assert ratio[-1] == pytest.approx(1 / 11, rel=3e-3)
    # Eq. (40): K rises as T_m falls, an energy source reported apart from the residual
    assert fin.energy["aging_source"] > 0
    assert fin.energy["residual"] < 1e-6


# ------------------------------------------------------------------------------------- energy
def test_energy_residual_decreases_with_rtol():
    res = []
    for rtol in (1e-5, 1e-7, 1e-9):
        _, fin = run(
            "rate-inversion.yaml",
            "material.corotational=true",
            "material.eta=0.1",
            "material.meso.r_m=3.0",
            "initial.T_m=0.0",
            f"time.rtol={rtol}",
            "time.atol=1e-14",
            "output.times={count: 10}",
        )
        res.append(fin.energy["residual"])
        assert fin.energy["dissipated_meso"] > 0 and fin.energy["dissipated_elastic"] > 0
    print("energy residual vs rtol 1e-5, 1e-7, 1e-9:", res)
    assert res[0] > res[1] > res[2]
    assert res[2] < 1e-8
