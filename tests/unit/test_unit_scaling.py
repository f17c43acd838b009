"""Results do not depend on the units a case is written in (QA 8a): the same physics in seconds and in
milliseconds gives the same state, converted back. Expected values: the run in seconds, the physics
itself (a creep at 1e-10 /s), never a number of the code under test in the other unit."""

from __future__ import annotations

import math

import pytest

from tegap import uniform
from tegap.config import case_from_dict
from tegap.results import Recorder


def _creep(ms: float) -> dict:
    """Steady creep on the low Newtonian plateau (K = 1e7 Pa, co-rotational hybrid τ) under 1e-4 Pa,
    `critical: true`; time in units of 1/ms seconds (ms = 1: seconds, 1e3: milliseconds)."""
    return {
        "name": "creep-critical",
        "solver": "uniform",
        "material": {
            "K": 1e7,
            "eta": 0.05 * ms,  # Pa·s
            "corotational": True,
            # T_m is a rate (f = 1): λ₁ is dimensionless, T₀ a rate
            "relaxation": {"law": "hybrid", "lambda1": 4e-6, "T0": 1e-5 / ms},
            "meso": {"r_m": 1.0 / ms},
        },
        "drive": {"control": "stress", "value": 1e-4, "initial_value": 1e-4},
        "initial": {"critical": True},
        "time": {"t_end": 10.0 * ms, "rtol": 1e-8, "atol": 1e-14},
        "output": {"times": {"count": 3}},
    }


def test_critical_stress_start_is_found_in_any_time_unit():
    """The flowing root was searched for in γ̇ ∈ [1e-12, 1e12] of the case's unit: 1e-10 /s is
    1e-13 /ms, so in ms the run silently started (and stayed) at rest with N₁ = 0."""
    runs = {}
    for ms in (1.0, 1e3):
        rec = Recorder()
        fin = uniform.solve(case_from_dict(_creep(ms)), rec)
        runs[ms] = (rec.frames[0].scalars, fin.final)
    first_s, final_s = runs[1.0]
    assert first_s["gamma_dot"] == pytest.approx(
        1e-10, rel=1e-4
    )  # the physics: Σ/η_0 on the plateau
    assert first_s["eps_d"] == pytest.approx(0.5, rel=1e-6)
    first_ms, final_ms = runs[1e3]
    assert first_ms["gamma_dot"] * 1e3 == pytest.approx(first_s["gamma_dot"], rel=1e-9, abs=0.0)
    assert first_ms["N1"] == pytest.approx(first_s["N1"], rel=1e-9)
    assert final_ms["gamma_dot"] * 1e3 == pytest.approx(final_s["gamma_dot"], rel=1e-6, abs=0.0)


def test_decay_window_edges_hold_their_nodes_in_any_length_unit():
    """Nodes are sums of element sizes: in metres the node 12 mm from the interface sits at
    0.012000000000000009 and fell out of the window [0.003, 0.012] (37 → 36 points, QA 8a)."""
    import numpy as np

    from tegap.analysis.decay import decay_length
    from tegap.results import Frame

    for unit in (1.0, 1e-3):  # mm, m
        y = np.concatenate([[0.0], np.cumsum(np.full(80, 0.25 * unit))])
        y_i = y[20]
        T = np.where(y > y_i, np.exp(-(y - y_i) / (2.5 * unit)), 1.0)
        frame = Frame(t=1.0, scalars={}, y_nodes=y, point_data={"T_m": T})
        res = decay_length(frame, side="upper", interface=y_i, window=(3.0 * unit, 12.0 * unit))
        assert res["n_points"] == 37  # (12 − 3)/0.25 + 1 nodes
        assert res["length"] == pytest.approx(2.5 * unit, rel=1e-9)


def _slow_power_law_gap(ms: float) -> dict:
    """Homogeneous steady shear at 1e-4 /s of a power-law fluid (n = 0.5) on the gap; time in units
    of 1/ms seconds (T_m a rate, f = 1: λ has the unit t^{n−1})."""
    return {
        "name": "pl-slow-gap",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.01 * ms,
            "corotational": False,
            "relaxation": {"law": "power", "n": 0.5, "lambda": 1.0 * ms ** (0.5 - 1)},
            "meso": {"r_m": 1.0 / ms},
        },
        "gap": {"L": 1.0, "elements": 8},
        "drive": {"control": "rate", "value": 2e-4 / ms},
        "initial": {"critical": True},
        "time": {"t_end": 200.0 * ms, "rtol": 1e-8},
        "output": {"times": {"count": 2}},
    }


def test_gap_theta_reg_default_is_relative_to_the_case_scale():
    """The gap's default θ_reg was an absolute 1e-16: written in ms, θ = (γ̇/ms)² = 1e-14 and the
    smoothing θ(θ + θ_reg)^{n/2−1} put σ +0.75 % off (QA 8a). Expected: the steady stress of the
    power law, σ = K·γ̇τ + ηγ̇ with 1/τ = λ T_m^n, T_m = γ̇ (Eq. (5), small strain)."""
    from tegap import gap

    gd, lam, n = 1e-4, 1.0, 0.5
    expected = 1.0 * gd / (lam * gd**n) + 0.01 * gd
    for ms in (1.0, 1e3):
        fin = gap.solve(case_from_dict(_slow_power_law_gap(ms)), Recorder())
        assert fin.final["wall_stress"] == pytest.approx(expected, rel=1e-7), ms


def test_stress_seed_from_rest_survives_a_tiny_stress():
    """The T_m seed 1e-15·f·max|Σ|/η underflowed θ to 0 under Σ = 1e-185 (ln θ: math domain error,
    found by the property test): it is floored at 1e-300."""
    raw = {
        "name": "tiny",
        "material": {
            "K": 1.0,
            "eta": 1.0,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "stress", "value": 9.6e-185},
        "initial": {"T_m": 0.0, "eps_e": 0.0},
        "time": {"t_end": 1.0, "rtol": 1e-6, "atol": 1e-9},
        "output": {"times": {"count": 3}},
    }
    fin = uniform.solve(case_from_dict(raw), Recorder())
    assert fin.final["sigma"] == 9.6e-185


def _tm_unit_case(s_T: float, atol_theta: float | None = None) -> dict:
    """A rate start-up (power law, n = 1) with T_m in a unit 1/s_T of the original: f and λ change
    so that f·γ̇ and 1/τ = λT_m are the same physics; θ ~ s_T²."""
    time = {"t_end": 8.0, "rtol": 1e-6, "atol": 1e-10}
    if atol_theta is not None:
        time["atol_theta"] = atol_theta
    return {
        "name": "tm-unit",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 3.0 / s_T},
            "meso": {"r_m": 2.0, "f": 1.0 * s_T},
        },
        # shear, then rest: T_m decays as e^{−r_m t/2} and the strain relaxes at the slowing 1/τ
        "drive": {
            "control": "rate",
            "protocol": [{"until": 1.0, "value": 1.0}, {"until": 8.0, "value": 0.0}],
        },
        "initial": {"eps_e": 0.0, "T_m": 0.1 * s_T},
        "time": time,
        "output": {"times": {"count": 10}},
    }


def test_atol_theta_resolves_theta_in_its_own_units():
    """time.atol serves ε and θ alike: with T_m in a unit where θ ~ 1e-12, atol = 1e-10 leaves θ
    unresolved (and `check` says so); time.atol_theta = 1e-22 restores the run in the original units
    (the same physics, converted back) to the tolerance."""
    import numpy as np

    from tegap.config.solver_rules import case_notes

    ref = Recorder()
    uniform.solve(case_from_dict(_tm_unit_case(1.0)), ref)
    s_T = 1e-6
    assert any("atol_theta" in n for n in case_notes(case_from_dict(_tm_unit_case(s_T))))
    fixed = case_from_dict(_tm_unit_case(s_T, atol_theta=1e-22))
    assert not case_notes(fixed)
    rec = Recorder()
    uniform.solve(fixed, rec)
    tm_ref, tm = ref.column("T_m"), rec.column("T_m") / s_T
    assert tm == pytest.approx(tm_ref, rel=1e-7)  # measured 2e-10
    assert rec.column("sigma") == pytest.approx(ref.column("sigma"), rel=1e-7)
    # without it (what the note is for): T_m 0.55 % off, σ 4.9e-5 at rtol 1e-6
    bad = Recorder()
    uniform.solve(case_from_dict(_tm_unit_case(s_T)), bad)
    assert np.max(np.abs(bad.column("T_m") / s_T / tm_ref - 1.0)) > 1e-3


def test_a_small_initial_T_m_under_stress_is_kept():
    """The stress-control seed 1e-8·f·|γ̇(0)| replaced a given T_m = 1e-12 by 1e-7; with the aging
    meso law Eq. (41) (θ = 0 a fixed point that shear destabilises) the material then fluidized
    (γ̇(10) = 6.67) where it stays nearly at rest (QA 9b). Reference: Radau of MODEL.md §3 with
    Eq. (41), γ̇ = (Σ − Kε)/η."""
    import math

    from scipy.integrate import solve_ivp

    K, eta, lam, r_m, T1, sigma = 1.0, 0.1, 3.0, 2.0, 0.5, 1.0
    raw = {
        "name": "seed",
        "solver": "uniform",
        "material": {
            "K": K,
            "eta": eta,
            "corotational": False,
            "relaxation": {"law": "power", "n": 1.0, "lambda": lam},
            "meso": {"r_m": r_m, "T1": T1},
        },
        "drive": {"control": "stress", "value": sigma},
        "initial": {"eps_e": 0.0, "T_m": 1e-12},
        "time": {"t_end": 10.0, "rtol": 1e-8, "atol": 1e-14},
        "output": {"times": {"count": 4}},
    }
    fin = uniform.solve(case_from_dict(raw), Recorder())

    def rhs(t, u):
        e, th = u
        gd = (sigma - K * e) / eta
        return [gd - lam * math.sqrt(max(th, 0.0)) * e, -r_m * th / (th + T1 * T1) * (th - gd * gd)]

    sol = solve_ivp(rhs, (0.0, 10.0), [0.0, 1e-24], method="Radau", rtol=1e-11, atol=1e-30)
    gd_ref = (sigma - K * sol.y[0, -1]) / eta
    assert gd_ref < 0.01  # the reference stays near rest
    assert fin.final["gamma_dot"] == pytest.approx(gd_ref, rel=1e-4, abs=0.0)


def _stopped_gap(per_s: float) -> dict:
    """A stopped gap (rate control, V = 0) relaxing an uneven pre-strain from T_m = 0 (QA 9a N3b);
    one time unit is 1/per_s seconds (per_s = 1: seconds, 1/3600: hours). Power law 1/τ = λ T_m^n with
    T_m a rate (f = 1): λ has units time^(n−1), so it is λ·per_s^(n−1) in the new unit."""
    n = 0.5
    return {
        "name": "relax-rest",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.01 * per_s,
            "relaxation": {"law": "power", "n": n, "lambda": 1.0 * per_s ** (n - 1.0)},
            "meso": {"r_m": 1.0 / per_s},
        },
        "gap": {"L": 1.0, "elements": 20},
        "drive": {"control": "rate", "value": 0.0},
        "initial": {"eps_e": {"type": "step", "y0": 0.5, "left": 1e-5, "right": 0.0}, "T_m": 0.0},
        "time": {"t_end": 5.0 * per_s, "rtol": 1e-8, "atol": 1e-14, "atol_theta": 1e-22 / per_s**2},
        "output": {"times": {"count": 3}},
    }


def test_stopped_gap_velocity_tolerance_does_not_depend_on_the_time_unit():
    """With no drive, v's absolute tolerance was atol·1 in the case's velocity unit (QA 9a N3b): the
    same relaxation took 2361 steps in s and 2841 in h, and ended 5e-10 apart. v's scale is now the
    velocity the initial stress K·max|ε(0)| drives, L·Kε/η. Expected: the run in seconds (the same
    physics), step for step."""
    from tegap import gap

    runs = {}
    for per_s in (1.0, 1.0 / 3600.0):
        fin = gap.solve(case_from_dict(_stopped_gap(per_s)), Recorder())
        runs[per_s] = (fin.final["wall_stress"], fin.stats["steps"])
    (sig_s, steps_s), (sig_h, steps_h) = runs[1.0], runs[1.0 / 3600.0]
    assert sig_s > 1e-7  # a pre-strain of 1e-5 relaxing, not a gap at rest
    assert sig_h == pytest.approx(sig_s, rel=1e-12, abs=0.0)
    assert steps_h == steps_s


def _held_walls(upper: float | None) -> dict:
    """T_m held at 0.5 at the lower wall (and at `upper`), D = 1, r_m = 1, L = 4, a slow wall (θ's
    drive scale (f·γ̇_ref)² = 1.6e-9) and atol 1e-8 on θ."""
    wall = {"lower": 0.5} | ({"upper": upper} if upper is not None else {})
    return {
        "name": "held",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 1.0,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0, "D": 1.0, "wall_T_m": wall},
        },
        "gap": {"L": 4.0, "elements": 40, "order": 2},
        "drive": {"control": "rate", "value": 3.2e-4},
        "initial": {"T_m": 0.5},
        "time": {"t_end": 30.0, "rtol": 1e-6, "atol": 1e-8},
        "output": {"times": {"count": 2}},
    }


def test_theta_held_by_both_walls_is_not_called_unresolved():
    """QA 13a LOW-3: θ's scale was (f·γ̇_ref)² alone, so T_m held at 0.5 by both walls got the note
    that atol leaves T_m unresolved. Both walls at θ_w hold θ ≥ θ_w/cosh(L/2ℓ), ℓ = √(D/r_m) (the
    middle of D∂²θ = r_m θ; heating only adds): the steady run's least θ is that closed form."""
    import math

    from tegap import gap
    from tegap.config.solver_rules import case_notes, held_theta_floor

    both = case_from_dict(_held_walls(0.5))
    floor = 0.25 / math.cosh(2.0)
    assert held_theta_floor(both) == pytest.approx(floor, rel=1e-15)
    assert not any("atol_theta" in n for n in case_notes(both))
    assert any("atol_theta" in n for n in case_notes(case_from_dict(_held_walls(None))))
    rec = Recorder()
    gap.solve(both, rec)
    theta = rec.frames[-1].point_data["theta"]
    assert float(theta.min()) == pytest.approx(floor, rel=1e-4)  # heating (ηγ̇² ~ 1e-7) adds little


def _relaxing_gap(per_s: float, per_m: float) -> dict:
    """QA 13b's stopped gap: a uniform pre-strain 0.05 at T_m = 0.5 relaxing (1/τ = 10 T_m, D = 1,
    L = 10); one time unit is 1/per_s seconds, one length unit 1/per_m metres (K unchanged)."""
    return {
        "name": "relax-units",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.02 * per_s,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0},
            "meso": {"r_m": 1.0 / per_s, "D": 1.0 * per_m**2 / per_s},
        },
        "gap": {"L": 10.0 * per_m, "elements": 40},
        "drive": {"control": "rate", "value": 0.0},
        "initial": {"eps_e": 0.05, "T_m": 0.5 / per_s},
        "time": {"t_end": 50.0 * per_s, "rtol": 1e-7, "atol_theta": 1e-12 / per_s**2},
        "output": {"times": {"count": 3}},
    }


def test_a_relaxing_gap_runs_alike_in_hours_and_millimetres():
    """QA 13b MED-1: in h and mm the same relaxation failed IDA's corrector test at h = 4e-15 (the
    momentum rows, in stress units, sat 1e5× below the strain rows in the v columns of the band LU,
    against 25× in s and m; the factored rows are now scaled by 1/η, `BandNewton._row_scaling`), and
    round-off rates of the gap at rest moved band-edge roots. Expected: the run in s and m."""
    from tegap import gap

    runs = {}
    for units in ((1.0, 1.0), (1.0 / 3600.0, 1e3)):
        fin = gap.solve(case_from_dict(_relaxing_gap(*units)), Recorder())
        runs[units] = (fin.final["wall_stress"], fin.stats["steps"], fin.extra["events"])
    (sig_si, steps_si, ev_si), (sig_hmm, steps_hmm, ev_hmm) = runs.values()
    # γ̇ = 0, θ = θ₀e^{−r_m t}, ε̇ = −λT_m ε: σ = Kε₀ exp(−2λT₀(1 − e^{−r_m t/2}))
    assert sig_si == pytest.approx(
        0.05 * math.exp(-2.0 * 10.0 * 0.5 * (1.0 - math.exp(-25.0))), rel=5e-5
    )
    assert sig_hmm == pytest.approx(sig_si, rel=1e-12, abs=0.0)
    assert steps_hmm == steps_si
    assert ev_si == [] and ev_hmm == []  # a gap at rest has no band edges


def _held_at_theta_zero(r_m: float, per_s: float) -> dict:
    """QA 7's aging gap under Σ = 1 from T_m = 0 (meso T₁ = 0.1, aging K with T₁ = 0.5, τ = 1,
    η = 0.1), θ ≡ 0 an unstable fixed point of Eq. (41); one time unit is 1/per_s seconds."""
    return {
        "name": "held-zero",
        "solver": "gap",
        "gap": {"L": 1.0, "elements": 2},
        "material": {
            "K": 1.0,
            "eta": 0.1 * per_s,
            "relaxation": {"law": "constant", "tau": 1.0 * per_s},
            "elasticity": {"law": "aging", "Delta": 1.0, "alpha": 1.0, "T1": 0.5 / per_s},
            "meso": {"r_m": r_m / per_s, "f": 1.0, "T1": 0.1 / per_s},
        },
        "drive": {"control": "stress", "value": 1.0},
        "initial": {"eps_e": 0.0, "T_m": 0.0},
        "time": {
            "t_end": 10.0 * per_s,
            "rtol": 1e-8,
            "atol": 1e-12,
            "atol_theta": 1e-12 / per_s**2,
        },
        "output": {"times": {"count": 3}},
    }


@pytest.mark.parametrize("r_m, per_s", [(10.0, 1.0), (100.0, 1.0)])
def test_theta_held_at_zero_keeps_its_closed_form_at_any_r_m(r_m, per_s):
    """The θ rows' scale in the band LU decides whether θ ≡ 0 survives round-off: a factor 1/r_m²
    on them (a first fix of QA 13c MED-1, reverted) let the LU pivot other rows into θ's columns —
    at r_m = 10 the gap flowed at −0.46 and at r_m = 100 stalled. (In µs the unscaled rows give
    1.83× the closed form: left alone, see README.) Expected (closed form, θ ≡ 0: K = 2, τ = 1): the
    steady γ̇ = ε = Σ/(2 + η/τ) = 1/2.1 per second."""
    from tegap import gap

    fin = gap.solve(case_from_dict(_held_at_theta_zero(r_m, per_s)), Recorder())
    gamma_dot = fin.final["wall_velocity"] / 2.0 * per_s  # V/(2L), back in 1/s
    assert gamma_dot == pytest.approx(1.0 / 2.1, rel=1e-6)
