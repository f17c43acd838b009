"""S7 (MODEL.md §4): a uniform case run with `solver: gap` equals the uniform ODEs to the time tolerance.

Reference: an independent `solve_ivp(method='Radau')` integration of the uniform equations written
here (Eq. (12)/(3a) for the strain, Eq. (8) for θ = T_m², hybrid 1/τ = λ₁T_m²/(T₀+T_m) of Eq. (11)),
under rate control (γ̇(t) given, with a rate jump) and stress control (γ̇ = (Σ − Kε)/η), co-rotational
and small strain; and `tegap.uniform.solve` where it is available.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tegap import gap
from tegap.config import case_from_dict
from tegap.results import Recorder

K, ETA, LAM1, T0, RM, F = 1.0, 0.1, 3.0, 0.2, 2.0, 1.0


def _raw(control: str, corot: bool) -> dict:
    drive = (
        {
            "control": "rate",
            "protocol": [{"until": 1.5, "value": 1.0}, {"until": 3.0, "value": -0.4}],
        }
        if control == "rate"
        else {
            "control": "stress",
            "protocol": [{"until": 1.5, "value": 0.5}, {"until": 3.0, "value": 0.2}],
        }
    )
    return {
        "name": "s7",
        "solver": "gap",
        "material": {
            "K": K,
            "eta": ETA,
            "corotational": corot,
            "relaxation": {"law": "hybrid", "lambda1": LAM1, "T0": T0},
            "meso": {"r_m": RM, "f": F},
        },
        "drive": drive,
        "initial": {"eps_e": 0.05, "T_m": 0.4},
        "time": {"t_end": 3.0, "rtol": 1e-9, "atol": 1e-12},
        "output": {"times": {"every": 0.25}},
    }


def _reference(control: str, corot: bool, times: np.ndarray) -> dict:
    """Uniform ODEs, leg by leg over the protocol, Radau."""
    values = [1.0, -0.4] if control == "rate" else [0.5, 0.2]
    edges = [0.0, 1.5, 3.0]

    def rhs(t, u, val):
        e, ed, th = u
        tm = math.sqrt(max(th, 0.0))
        g = LAM1 * th / (T0 + tm)
        gd = val if control == "rate" else (val - K * e) / ETA
        if corot:
            de, ded = gd * (1 - 2 * ed) - g * e, 2 * gd * e - g * ed
        else:
            de, ded = gd - g * e, 0.0
        return [de, ded, -RM * (th - F * F * gd * gd)]

    u = np.array([0.05, 0.0, 0.16])
    out = {"sigma": [], "eps": [], "T_m": []}
    for k, val in enumerate(values):
        ts = times[(times >= edges[k]) & (times <= edges[k + 1])]
        if k < len(values) - 1:
            ts = ts[ts < edges[k + 1]]  # the frame at a jump carries the state after it
        with np.errstate(under="ignore"):
            sol = solve_ivp(
                rhs,
                (edges[k], edges[k + 1]),
                u,
                method="Radau",
                dense_output=True,
                args=(val,),
                rtol=1e-11,
                atol=1e-13,
            )
        e, ed, th = sol.sol(ts)
        gd = val if control == "rate" else (val - K * e) / ETA
        out["sigma"].extend(K * e + ETA * gd)
        out["eps"].extend(e)
        out["T_m"].extend(np.sqrt(th))
        u = sol.y[:, -1]
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("control", ["rate", "stress"])
@pytest.mark.parametrize("corot", [True, False])
def test_gap_equals_uniform_odes(control, corot):
    case = case_from_dict(_raw(control, corot))
    rec = Recorder()
    final = gap.solve(case, rec)
    t = rec.column("t")
    ref = _reference(control, corot, t)
    assert len(t) == len(ref["sigma"]) == 13
    # at the jump t = 1.5 the frame carries the state after the jump, as the reference does
    np.testing.assert_allclose(rec.column("wall_stress"), ref["sigma"], rtol=2e-6, atol=1e-8)
    np.testing.assert_allclose(rec.column("eps_e_mean"), ref["eps"], rtol=2e-6, atol=1e-8)
    np.testing.assert_allclose(rec.column("T_m_mean"), ref["T_m"], rtol=2e-6, atol=1e-8)
    # homogeneous: apparent rate = 2γ̇ (V = 2γ̇L, L = 1)
    assert final.extra["mesh"]["elements"] == 16
    assert abs(final.energy["residual"]) < 1e-6


def test_gap_equals_uniform_core():
    from tegap import uniform

    case = case_from_dict(_raw("rate", True))
    rg, ru = Recorder(), Recorder()
    gap.solve(case, rg)
    uniform.solve(case, ru)
    tu = ru.column("t")
    tg = rg.column("t")
    assert np.allclose(tu, tg)
    np.testing.assert_allclose(rg.column("wall_stress"), ru.column("sigma"), rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(rg.column("T_m_mean"), ru.column("T_m"), rtol=1e-5, atol=1e-8)


def _critical_case(control: str, solver: str) -> dict:
    """Constant τ, small strain: the steady state of Σᵢ is γ̇ᵢ = Σᵢ/(Kτ + η), ε = γ̇ᵢτ, T_m = fγ̇ᵢ
    (Eq. (5) small-strain limit); of a rate Vᵢ: γ̇ᵢ = Vᵢ/(2L)."""
    before, value = (0.3, 0.15) if control == "stress" else (0.8, 0.4)
    return {
        "name": "critical",
        "solver": solver,
        "material": {
            "K": K,
            "eta": ETA,
            "corotational": False,
            "relaxation": {"law": "constant", "tau": 0.5},
            "meso": {"r_m": RM, "f": F},
        },
        "gap": {"L": 2.0, "elements": 4},
        "drive": {"control": control, "value": value, "initial_value": before},
        "initial": {"critical": True},
        "time": {"t_end": 1.0, "rtol": 1e-9, "atol": 1e-12},
        "output": {"times": {"every": 0.5}, "plots": False},
    }


@pytest.mark.parametrize("control", ["rate", "stress"])
def test_critical_start_is_the_state_of_the_drive_before_t0(control):
    """`initial.critical` starts in the steady state of `drive.initial_value` on both solvers (the
    gap used the value after t = 0: T_m(0) 0.99 instead of 4.06 in black-box QA)."""
    from tegap import uniform

    raw = _critical_case(control, "gap")
    before = raw["drive"]["initial_value"]
    gd_before = before / (K * 0.5 + ETA) if control == "stress" else before / (2 * 2.0)
    rg, ru = Recorder(), Recorder()
    gap.solve(case_from_dict(raw), rg)
    uniform.solve(case_from_dict({**raw, "solver": "uniform"}), ru)
    assert rg.column("T_m_mean")[0] == pytest.approx(F * gd_before, rel=1e-9)
    assert ru.column("T_m")[0] == pytest.approx(F * gd_before, rel=1e-9)
    assert rg.column("eps_e_mean")[0] == pytest.approx(gd_before * 0.5, rel=1e-9)
    np.testing.assert_allclose(rg.column("wall_stress"), ru.column("sigma"), rtol=1e-6)
    np.testing.assert_allclose(rg.column("T_m_mean"), ru.column("T_m"), rtol=1e-6)


@pytest.mark.parametrize("before", [None, 0.0])
def test_critical_start_under_zero_stress_is_rest_on_both_solvers(before):
    """No stress before t = 0 (a protocol without `initial_value`, or `initial_value: 0`): the
    critical state is rest, ε = 0 and T_m = 0. The gap's rate scan took a geometric grid up to
    |Σ|/η = 0 and crashed with an internal error and no summary (QA 10a); the uniform core ran."""
    from tegap import uniform

    raw = _critical_case("stress", "gap")
    raw["drive"] = {"control": "stress", "protocol": [{"until": 1.0, "value": 0.15}]}
    if before is not None:
        raw["drive"]["initial_value"] = before
    rg, ru = Recorder(), Recorder()
    gap.solve(case_from_dict(raw), rg)
    uniform.solve(case_from_dict({**raw, "solver": "uniform"}), ru)
    assert rg.column("eps_e_mean")[0] == 0.0 and ru.column("eps_e")[0] == 0.0
    # T_m = 0, or the seed ln θ needs: at most 1e-8 of the rate f·Σ/η would heat (uniform core)
    seed = 1e-8 * F * 0.15 / ETA
    assert 0.0 <= rg.column("T_m_mean")[0] <= seed
    assert 0.0 < ru.column("T_m")[0] <= seed * (1 + 1e-12)
    # then the creep under 0.15 on both: V = 2Lγ̇
    v = rg.column("wall_velocity")[1:]
    np.testing.assert_allclose(v / 4.0, ru.column("gamma_dot")[1:], rtol=1e-6)
    np.testing.assert_allclose(rg.column("T_m_mean")[1:], ru.column("T_m")[1:], rtol=1e-6)


def test_frame_at_a_stress_jump_carries_the_state_after_it():
    """Uniform core: at a protocol jump that is an output time the row holds the post-jump γ̇
    (σ = σ^e + ηγ̇ with the new Σ), as the gap's frame does; no rows at jumps that are not output
    times."""
    from tegap import uniform

    raw = _raw("stress", False)  # Σ 0.5 → 0.2 at t = 1.5, outputs every 0.25
    raw["output"] = {"times": {"list": [0.5, 1.0, 1.5, 2.0, 2.2, 3.0]}}
    raw["drive"]["protocol"] = [
        {"until": 1.5, "value": 0.5},
        {"until": 2.7, "value": 0.2},
        {"until": 3.0, "value": 0.3},
    ]  # 2.7: a jump between outputs
    ru, rg = Recorder(), Recorder()
    uniform.solve(case_from_dict(raw), ru)
    gap.solve(case_from_dict({**raw, "solver": "gap"}), rg)
    t = ru.column("t")
    np.testing.assert_allclose(t, [0.0, 0.5, 1.0, 1.5, 2.0, 2.2, 3.0])
    k = int(np.argmin(np.abs(t - 1.5)))
    assert ru.column("sigma")[k] == pytest.approx(0.2)
    gd = (0.2 - K * ru.column("eps_e")[k]) / ETA
    assert ru.column("gamma_dot")[k] == pytest.approx(gd, rel=1e-9)
    # homogeneous gap, L = 1: V = 2γ̇L
    np.testing.assert_allclose(rg.column("wall_velocity") / 2.0, ru.column("gamma_dot"), rtol=1e-5)


def test_wall_ramp_from_rest_at_a_tight_velocity_tolerance():
    """A rate ramp from rest with atol·V_ref = 3e-12 on v: IDA's first predictor lacks v̇ (its
    initial condition leaves the algebraic rates at 0) and the first step's error test failed down to
    h_min (black-box QA); the stepper retries with consistent algebraic rates (`test_gap_events`).
    (Whether the first step fails depends on IDA's first step size: with a first, tight form of the
    energy bookkeeping's tolerance, QA 14a, it passed; the retry has its own test.) Expected either
    way: the ODE core."""
    from tegap import uniform

    raw = {
        "name": "ramp",
        "material": {
            "K": 1.0,
            "eta": 0.05,
            "corotational": True,
            "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
            "meso": {"r_m": 1.0, "D": 1.0},
        },
        "gap": {"L": 2.0, "elements": 10},
        "drive": {"control": "rate", "protocol": [{"ramp_to": 3.0, "until": 1.3}]},
        "initial": {"T_m": 0.3},
        "time": {"t_end": 2.0, "rtol": 1e-6, "atol": 1e-12},
        "output": {"times": {"every": 0.5}, "plots": False},
    }
    rg, ru = Recorder(), Recorder()
    gap.solve(case_from_dict({**raw, "solver": "gap"}), rg)
    uniform.solve(case_from_dict({**raw, "solver": "uniform"}), ru)
    np.testing.assert_allclose(rg.column("wall_stress"), ru.column("sigma"), rtol=2e-5, atol=1e-9)


def test_static_yield_case_on_the_gap_at_its_own_tolerance():
    """`static-yield.yaml` (quartic, stress ramp from T_m = 0, K/η = 100) with solver: gap at its
    rtol 1e-10: the yield time and state equal the uniform core's, and it takes a few thousand steps.
    It took 89 299 steps (93 s) at rtol 1e-8 and did not finish in 5 min at 1e-10 while v's error test
    asked for more than ε's tolerance allows it (`tegap.gap.tolerances.atol_vector`); now 4518 steps."""
    from pathlib import Path

    from tegap import uniform
    from tegap.config import load_case

    path = Path(__file__).resolve().parents[2] / "cases" / "uniform" / "static-yield.yaml"
    over = ["output.times={count: 40}", "output.plots=false"]
    fu = uniform.solve(load_case(path, overrides=over), Recorder())
    fg = gap.solve(load_case(path, overrides=[*over, "solver=gap"]), Recorder())
    su, sg = fu.extra["static_yield"], fg.extra["static_yield"]
    assert sg["t"] == pytest.approx(su["t"], rel=1e-8)
    for key in ("sigma", "sigma_e", "eps_e", "gamma_dot"):
        assert sg[key] == pytest.approx(su[key], rel=1e-6), key
    assert fg.stats["steps"] < 20_000


def test_start_up_jump_without_inertia_starts_at_a_tight_tolerance():
    """ρ = 0, V jumps 0 → 6 at t = 0 (a protocol without initial_value), P2, atol 1e-13: the
    algebraic v was guessed from the pre-jump profile (0 inside, 6 at the wall) and IDACalcIC failed
    (QA 10a); the guess is now the post-jump Couette profile, and the run equals the atol 1e-12 one."""
    raw = {
        "name": "startup-jump",
        "material": {
            "K": 2.0,
            "eta": 0.035,
            "relaxation": {"law": "constant", "tau": 0.5},
            "meso": {"r_m": 3.0},
        },
        "gap": {"L": 5.0, "elements": 75, "order": 2},
        "drive": {"control": "rate", "protocol": [{"until": 1.0, "value": 6.0}]},
        "time": {"t_end": 1.0, "rtol": 1e-7, "atol": 1e-13},
        "output": {"times": {"count": 4}, "plots": False, "vtu": False},
    }
    tight, loose = Recorder(), Recorder()
    gap.solve(case_from_dict(raw), tight)
    raw["time"]["atol"] = 1e-12
    gap.solve(case_from_dict(raw), loose)
    assert tight.column("t")[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(tight.column("wall_stress"), loose.column("wall_stress"), rtol=1e-6)


def test_an_output_time_one_ulp_after_a_jump_is_the_jump_on_both_solvers():
    """QA 10c: output time 4.098000000000001, stress jump 0.3 → 0.5 at 4.098: the gap stopped with an
    internal error (an IDA flag scikit-sundae does not know) and no summary; the uniform core wrote
    two rows. Now one row at the jump, with the post-jump stress, on both."""
    from tegap import uniform

    raw = {
        "name": "ulp",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {
            "control": "stress",
            "protocol": [{"until": 4.098, "value": 0.3}, {"until": 6.0, "value": 0.5}],
        },
        "initial": {"eps_e": 0.0, "T_m": 0.4},
        "gap": {"L": 1.0, "elements": 4},
        "time": {"t_end": 6.0, "rtol": 1e-8, "atol": 1e-12},
        "output": {"times": {"list": [1.0, 4.098000000000001, 5.0]}, "plots": False},
    }
    rg, ru = Recorder(), Recorder()
    gap.solve(case_from_dict({**raw, "solver": "gap"}), rg)
    uniform.solve(case_from_dict({**raw, "solver": "uniform"}), ru)
    for rec, key in ((rg, "wall_stress"), (ru, "sigma")):
        np.testing.assert_array_equal(rec.column("t"), [0.0, 1.0, 4.098, 5.0, 6.0])
        assert rec.column(key)[2] == pytest.approx(0.5)


def test_quartic_critical_start_is_the_rising_root_on_both_solvers():
    """Quartic, constant τ, small strain: σ(γ̇) = K₁x − K₂x³ + ηγ̇, x = γ̇τ, rises to a peak and falls.
    Σ = 0.4637 crosses it twice; the uniform core took the falling root (γ̇ = 0.193, beyond the yield
    circle) and diverged after the jump, the gap the rising one (QA 10c). Both now start at the
    rising root (closed form by bisection below the peak) and agree to the end."""
    from scipy.optimize import brentq

    from tegap import uniform

    K1, K2, eta, tau, s0 = 3.532, 8.6, 0.1938, 2.95, 0.4637
    raw = {
        "name": "quartic-critical",
        "material": {
            "K": K1,
            "eta": eta,
            "relaxation": {"law": "constant", "tau": tau},
            "meso": {"r_m": 0.4469},
            "elasticity": {"law": "quartic", "K2": K2},
        },
        "drive": {
            "control": "stress",
            "initial_value": s0,
            "protocol": [{"until": 2.921, "value": s0}, {"until": 9.634, "value": 0.8083}],
        },
        "initial": {"critical": True},
        "gap": {"L": 1.0, "elements": 4},
        "time": {"t_end": 9.634, "rtol": 1e-8, "atol": 1e-14},
        "output": {"times": {"count": 10}, "plots": False},
    }

    def sigma(gd):
        x = gd * tau
        return K1 * x - K2 * x**3 + eta * gd

    peak = brentq(lambda g: K1 * tau - 3 * K2 * tau**3 * g * g + eta, 0.0, 10.0)
    gd0 = brentq(lambda g: sigma(g) - s0, 0.0, peak)
    ru, rg = Recorder(), Recorder()
    uniform.solve(case_from_dict({**raw, "solver": "uniform"}), ru)
    gap.solve(case_from_dict({**raw, "solver": "gap"}), rg)
    assert ru.column("gamma_dot")[0] == pytest.approx(gd0, rel=1e-9)
    assert rg.column("wall_velocity")[0] / 2.0 == pytest.approx(gd0, rel=1e-9)
    np.testing.assert_allclose(rg.column("wall_velocity") / 2.0, ru.column("gamma_dot"), rtol=1e-5)
