"""The gap stepper's root functions and IDA failures that leave the time unset (QA 10a)."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest

from tegap import gap
from tegap.config import case_from_dict
from tegap.errors import RunFailure
from tegap.gap.problem import build_problem
from tegap.gap.residual import Residual
from tegap.gap.stepper import Stepper
from tegap.results import Recorder


def _raw(**over) -> dict:
    raw = {
        "name": "events",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 3.0},
            "meso": {"r_m": 1.0, "D": 0.05},
        },
        "gap": {"L": 1.0, "elements": 8},
        "drive": {"control": "stress", "value": 0.3},
        "initial": {"eps_e": 0.0, "T_m": 0.2},
        "time": {"t_end": 1.0},
        "output": {"times": {"count": 3}, "plots": False, "vtu": False},
    }
    raw.update(over)
    return raw


def test_band_edge_root_functions_are_never_exactly_zero():
    """Near its root a band-edge function is round-off noise; a 0.0 at a root and again a hair after
    it is IDA's 'root found at and very near t' (IDA_ILL_INPUT: the run failed). At rest every
    element rate is 0, so gde[0]² − ¼max(gde²) is exactly 0 there."""
    P = build_problem(case_from_dict(_raw()))
    stepper = Stepper(P, Residual(P))
    y = np.zeros(P.layout.n)
    y[P.layout.theta] = 0.04
    out = np.full(3, np.nan)
    stepper._events(0.0, y, np.zeros_like(y), out)
    assert np.all(out != 0.0) and np.all(np.isfinite(out))
    assert np.all(np.abs(out[:2]) < 1e-300)  # the stand-in for 0 moves no root


def test_qa10a_creep_whose_band_edge_root_hit_zero_twice_runs_to_the_end():
    """QA 10a's case (power law, wall T_m, a refined window): at t = 4.777 the upper band-edge
    function was 0.0 at the root and at IDA's check a hair later, and the run failed with
    'IDA: One of the function inputs is invalid., at t = 6.9e-310'."""
    raw = {
        "name": "ill-input",
        "material": {
            "K": 1.796,
            "eta": 0.029429256,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 6.85},
            "meso": {"r_m": 2.606, "f": 1.251, "D": 0.02486, "wall_T_m": {"upper": 0.9912}},
        },
        "gap": {"L": 6.13, "elements": 101, "refine": [{"y": 0.7287, "width": 1.226, "factor": 3}]},
        "drive": {"control": "stress", "value": 0.3313},
        "initial": {"T_m": 0.0, "eps_e": 0.1487},
        "time": {"t_end": 8.788, "rtol": 1.0e-4, "atol": 1.0e-8},
        "output": {"times": {"count": 4}, "plots": False, "vtu": False},
    }
    rec = Recorder()
    fin = gap.solve(case_from_dict(raw), rec)
    assert fin.final["t"] == pytest.approx(8.788)
    assert rec.column("wall_stress") == pytest.approx(0.3313, rel=1e-6)


def _failing_second_step(monkeypatch, stepper, status: int, t: float, message: str, first=None):
    """Make IDA's second `step` call return a failure (status, t, message); `first(res)` may act
    on the first call's real result. Returns the run's RunFailure over legs [0, 0.5, 1]."""
    from tegap.gap.initial import initial_state

    real_step = stepper.ida.step
    calls = {"n": 0}

    def step(tout, **kw):
        calls["n"] += 1
        res = real_step(tout, **kw)
        if calls["n"] < 2:
            if first is not None:
                first(res)
            return res
        bad = types.SimpleNamespace(**{k: getattr(res, k) for k in ("y", "yp", "nfev", "njev")})
        bad.success, bad.status, bad.t, bad.message = False, status, t, message
        return bad

    monkeypatch.setattr(stepper.ida, "step", step)
    y0 = initial_state(stepper.P)
    legs = [np.array([0.0, 0.5, 1.0])]
    with pytest.raises(RunFailure) as err:
        stepper.run(legs, y0, np.zeros_like(y0), lambda *a: None, first=True, t_out=legs[0])
    return err.value


def test_a_failure_without_a_time_from_ida_reports_the_last_time_reached(monkeypatch):
    """scikit-sundae leaves `t` unset on some IDA errors (IDA_ILL_INPUT: 6.9e-310 in the message and
    in summary.json's failure.t, QA 10a): the failure then carries the last time IDA reached."""
    P = build_problem(case_from_dict(_raw()))
    stepper = Stepper(P, Residual(P))
    err = _failing_second_step(
        monkeypatch, stepper, -22, 6.9e-310, "One of the function inputs is invalid."
    )
    t_fail = err.t
    assert 0.5 <= t_fail <= 1.0, t_fail
    assert "e-310" not in str(err)


def _cold_start(theta_reg: float) -> dict:
    """QA 10b's cold start: T_m = 0 under 1/τ ∝ T_m^0.5 and Σ = 0.9052."""
    return {
        "name": "cold-start",
        "material": {
            "K": 4.573,
            "eta": 15.35,
            "relaxation": {"law": "power", "n": 0.5, "lambda": 5.302, "theta_reg": theta_reg},
            "meso": {"r_m": 0.2418, "f": 0.7699},
        },
        "gap": {"L": 1.0, "elements": 16},
        "drive": {"control": "stress", "value": 0.9052},
        "initial": {"T_m": 0.0, "eps_e": 0.1813},
        "time": {"t_end": 5.0, "rtol": 1e-6, "atol": 1e-10},
        "output": {"times": {"count": 5}, "plots": False, "vtu": False},
    }


def test_a_cold_start_failure_under_a_sublinear_power_law_names_theta_reg(tmp_path):
    """QA 10b: T_m = 0, 1/τ ∝ T_m^0.5, the default θ_reg = 1e-20·θ_s = 2.1e-23 put the rate's slope at
    θ = 0 at 1e17 and IDA's first steps failed ('Convergence tests failed …', no remedy named); the
    message now names θ_reg and its slope. (Whether that default fails depends on IDA's step
    choices: with a first, tight form of the energy bookkeeping's tolerance (QA 14a) it ran, V/2L =
    0.0397406 as the ODE core's γ̇. θ_reg = 1e-30, slope 1e25, fails in any case, at IDA's
    consistent initial values, which now name θ_reg too.) With θ_reg = 1e-12 the case runs."""
    from tegap.run import run_case

    raw = _cold_start(1e-30)
    with pytest.raises(RunFailure):
        run_case(case_from_dict(raw), tmp_path / "a", quiet=True)
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["status"] == "failed"
    assert "theta_reg" in s["reason"] and "slope" in s["reason"]
    raw["material"]["relaxation"]["theta_reg"] = 1e-12
    assert run_case(case_from_dict(raw), tmp_path / "b", quiet=True)["status"] == "ok"


def test_static_yield_root_sees_a_p2_strain_at_the_element_ends():
    """P2: ε is DG P1, largest at an element's end, which no Gauss point sees (QA 10b: 51 elements
    passed the yield circle by 1.1 % at the wall and never stopped). A strain linear in y from 0 to
    1.02 of the yield radius over the gap: the ends see it beyond the circle, the Gauss points not."""
    raw = _raw()
    raw["material"]["elasticity"] = {"law": "quartic", "K2": 2.0}  # radius √(K₁/3K₂) = 0.408
    raw["gap"] = {"L": 1.0, "elements": 4, "order": 2}
    P = build_problem(case_from_dict(raw))
    stepper = Stepper(P, Residual(P))
    radius = np.sqrt(1.0 / 6.0)
    y = np.zeros(P.layout.n)
    y[P.layout.theta] = 0.04
    # the DG P1 strain with ε = 1.02·radius·y/L at every element end (exact for a linear ε)
    Ee = P.ends.E[:, P.layout.eps].toarray()
    y[P.layout.eps] = np.linalg.solve(Ee, 1.02 * radius * P.ends.y / P.L)
    out = np.full(3, np.nan)
    stepper._events(0.0, y, np.zeros_like(y), out)
    e_gauss = P.quad.E @ y
    assert np.max(np.abs(e_gauss)) < radius  # the Gauss points alone would not stop the run
    assert out[2] < 0


def test_theta_below_zero_with_the_consistent_p1_mass_names_the_lumped_one(tmp_path):
    """QA 10b: a T_m step from 0 (h = 0.34 healing lengths, so `auto` kept P1's consistent θ mass)
    took θ to −0.047 and the run failed without a remedy; the reason now names gap.theta_mass:
    lumped, with which the same case runs — and since QA 14a MED-2 `auto` lumps wherever θ starts
    with a jump (`initial_theta_jumps`), so the consistent mass is chosen here to fail."""
    from tegap.run import run_case

    raw = {
        "name": "theta-neg",
        "solver": "gap",
        "material": {
            "K": 1.522,
            "eta": 0.0016176,
            "relaxation": {"law": "hybrid", "lambda1": 13.07, "T0": 0.03423},
            "meso": {"r_m": 0.5436, "D": 0.03337},
            "elasticity": {"law": "quartic", "K2": 8.326},
            "corotational": True,
            "strain_diffusion": 0.06899,
        },
        "gap": {"L": 7.617, "elements": 91, "order": 1, "theta_mass": "consistent"},
        "drive": {
            "control": "rate",
            "protocol": [{"until": 1.065, "ramp_to": 1.737}],
            "initial_value": 3.667,
        },
        "initial": {
            "T_m": {"type": "step", "y0": 4.522, "left": 0.0, "right": 1.824},
            "eps_e": {
                "type": "band",
                "y1": 2.729,
                "y2": 4.93,
                "inside": 0.07113,
                "outside": 0.08298,
            },
            "eps_d": 0.01068,
        },
        "time": {"t_end": 0.2, "rtol": 1e-6, "atol": 1e-8},
        "output": {"times": {"count": 16}, "plots": False, "vtu": False},  # θ checked at 0.0125
    }
    with pytest.raises(RunFailure) as err:
        run_case(case_from_dict(raw), tmp_path / "a", quiet=True)
    assert "gap.theta_mass: lumped" in str(err.value)
    raw["gap"]["theta_mass"] = "lumped"
    assert run_case(case_from_dict(raw), tmp_path / "b", quiet=True)["status"] == "ok"
    raw["gap"]["theta_mass"] = "auto"  # the T_m step: auto lumps
    assert run_case(case_from_dict(raw), tmp_path / "c", quiet=True)["status"] == "ok"


def test_a_run_stopped_by_the_step_count_says_where_theta_first_went_negative(monkeypatch):
    """README promises the first step where θ went below 0 in the message of any failure after it
    (QA 7: it was in summary.json only). The trigger was a θ runaway at Eq. (41)'s unstable fixed
    point that then stopped IDA on max_steps — a trigger that depends on IDA's step choices (with a
    first form of the energy bookkeeping's tolerance, QA 14a, that case ran) — so the dip (−1e-6 at
    a real step) and IDA's step-count stop are injected here."""
    P = build_problem(case_from_dict(_raw()))
    stepper = Stepper(P, Residual(P))

    def dip(res):
        y = res.y.copy()
        y[P.layout.theta[3]] = -1e-6  # beyond round-off: θ of order 0.04
        stepper.theta.see_step(0.25, y)

    err = _failing_second_step(
        monkeypatch, stepper, -1, 0.75, "Could not reach endpoint after 'max_num_steps'.", dip
    )
    first = err.extra["theta_first_negative"]
    assert first["value"] == -1e-6 and first["t"] == 0.25
    assert first["y"] == pytest.approx(float(P.layout.pos[P.layout.theta[3]]))
    assert "first below 0 (-1e-06) at the step t = 0.25" in str(err)
    assert err.kind == "too_many_steps"


def test_sundials_messages_of_a_gap_failure_are_log_records_not_stdout(capsys, caplog):
    """scikit-sundae prints every SUNDIALS error; `tegap.sundials_output.captured` turns them into
    log records (a user piping stdout saw '[IDAICFailFlag, Error: -13] …' lines)."""
    caplog.set_level("INFO", logger="tegap")
    with pytest.raises(RunFailure):
        gap.solve(case_from_dict(_cold_start(1e-30)), Recorder())
    assert "IDAICFailFlag" not in capsys.readouterr().out
    assert any("SUNDIALS: [IDAICFailFlag" in r.getMessage() for r in caplog.records)


def test_a_first_step_that_fails_its_error_test_is_retried_with_algebraic_rates(
    monkeypatch, caplog
):
    """IDA's initial condition leaves the algebraic unknowns' rates (v̇) at 0, so the first predictor
    can miss v and the first step's error test fail down to h_min (status −3 at t0: a rate ramp from
    rest at atol·V_ref = 3e-12 does, `test_gap_uniform_limit`, but that depends on IDA's first
    step). The stepper then restarts with v̇ from a second consistent state. The failure is injected once;
    expected: the retry, and the same result as a run without it."""
    raw = _raw(drive={"control": "rate", "protocol": [{"ramp_to": 3.0, "until": 0.8}]})
    P = build_problem(case_from_dict(raw))
    stepper = Stepper(P, Residual(P))
    real_step = stepper.ida.step
    calls = {"n": 0}

    def step(tout, **kw):
        calls["n"] += 1
        if calls["n"] == 1:  # IDA's "error test failed repeatedly or with |h| = hmin" at t0
            bad = types.SimpleNamespace(y=None, yp=None, nfev=0, njev=0, t=0.0, status=-3)
            bad.success, bad.message = False, "Error test failures occurred too many times."
            return bad
        return real_step(tout, **kw)

    monkeypatch.setattr(stepper.ida, "step", step)
    caplog.set_level("INFO", logger="tegap")
    from tegap.gap.initial import initial_state

    y0 = initial_state(P)
    legs = [np.array([0.0, 0.5, 1.0])]
    frames = []
    out = stepper.run(
        legs, y0, np.zeros_like(y0), lambda t, y, yp: frames.append(y.copy()), True, legs[0]
    )
    assert any(
        "retried with the algebraic unknowns' rates" in r.getMessage() for r in caplog.records
    )
    ref = gap.solve(case_from_dict(raw), Recorder())
    assert out.t == pytest.approx(1.0)
    assert float(out.y[P.layout.v_upper]) == pytest.approx(ref.final["wall_velocity"], rel=1e-9)


def test_history_wall_velocity_is_the_prescribed_one_under_rate_control():
    """QA 14a LOW-3: at output times IDA interpolates every unknown, the Dirichlet wall velocity too
    (here 1.8e-4 off at rtol 1e-4):
    history's wall_velocity read 0.0052670274 where V(t) = 0.0052670202 (rtol 1e-4). Expected: the
    oscillation V(t) = 0.5 + cos(3t) (INTERFACE.md: mean + amplitude·cos(ωt)) to round-off."""
    raw = _raw(
        drive={"control": "rate", "oscillation": {"amplitude": 1.0, "omega": 3.0, "mean": 0.5}},
        time={"t_end": 2.0, "rtol": 1e-4, "atol": 1e-7},
        output={"times": {"every": 0.1}, "plots": False, "vtu": False},
    )
    rec = Recorder()
    gap.solve(case_from_dict(raw), rec)
    t = np.asarray(rec.column("t"))
    expected = 0.5 + np.cos(3.0 * t)
    np.testing.assert_allclose(rec.column("wall_velocity"), expected, rtol=1e-14, atol=1e-15)
