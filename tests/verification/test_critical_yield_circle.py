"""Critical starts and the yield circle of the quartic energy (Eq. (18), MODEL.md §2.3).

Co-rotational quartic with constant τ: the flow curve σ(x) = (K₁ − K₂r²)ε + ηγ̇, x = γ̇τ,
ε = x/(1+4x²), r² = ε² + ε_d² = x²/(1+4x²), rises to a peak inside the circle (x ≈ 0.333,
σ ≈ 0.188), falls past it (r = r_Y at x ≈ 0.407) and rises again with ηγ̇ from x ≈ 1.3 (σ ≈ 0.111).
Both solvers took the largest rising root — outside the circle, where elasticity is lost — for
Σ = 0.15 (γ̇ = 2.64, r = 1.55 r_Y), although the inner root (γ̇ = 0.174) holds Σ too.
Expected values come from the closed form above by brentq, independently of tegap's scan.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tegap import gap, uniform
from tegap.config import case_from_dict
from tegap.model import steady
from tegap.model.material import MaterialModel
from tegap.results import Recorder

from ..unit.test_cli import _tegap

K1, K2, ETA, TAU = 1.0, 3.3333, 0.05, 1.0
R_Y2 = K1 / (3.0 * K2)


def _raw(sigma: float, relaxation: dict | None = None, solver: str = "uniform") -> dict:
    return {
        "name": "yield-circle",
        "solver": solver,
        "material": {
            "K": K1,
            "eta": ETA,
            "elasticity": {"law": "quartic", "K2": K2},
            "corotational": True,
            "relaxation": relaxation or {"law": "constant", "tau": TAU},
            "meso": {"r_m": 1.0, "D": 1.0, "f": 1.0},
        },
        "drive": {"control": "stress", "value": sigma},
        "initial": {"critical": True},
        "time": {"t_end": 2.0, "rtol": 1e-8},
        "output": {"times": {"every": 1.0}, "plots": False},
    }


def _flow(x: float) -> float:
    e = x / (1 + 4 * x * x)
    r2 = x * x / (1 + 4 * x * x)
    return (K1 - K2 * r2) * e + ETA * x / TAU


def _inner_root(sigma: float) -> float:
    """γ̇ of the rising root below the flow curve's peak (closed form, brentq)."""
    peak = brentq(lambda x: (_flow(x * 1.000001) - _flow(x)) / x, 0.1, 0.8)
    return brentq(lambda x: _flow(x) - sigma, 1e-9, peak, xtol=1e-15) / TAU


def _mm(raw: dict) -> MaterialModel:
    return MaterialModel(case_from_dict(raw).material)


def test_flowing_rate_takes_the_rising_root_inside_the_circle():
    mm = _mm(_raw(0.15))
    fs = steady.flowing_rate(mm, 0.15)
    assert float(fs.gamma_dot) == pytest.approx(_inner_root(0.15), rel=1e-12)
    assert float(steady.yield_radius(mm, fs.gamma_dot)) < 1.0
    assert not bool(fs.beyond_yield)
    # negative stress: the mirror image
    assert float(steady.flowing_rate(mm, -0.15).gamma_dot) == pytest.approx(-_inner_root(0.15))
    # per point: a larger K lifts the inner branch, and the same Σ flows slower there
    per = steady.flowing_rate(mm, 0.15, K_scale=np.array([1.0, 2.0]))
    assert per.gamma_dot[0] == pytest.approx(float(fs.gamma_dot), rel=1e-12)
    assert 0 < per.gamma_dot[1] < per.gamma_dot[0]


def test_a_stress_above_the_inner_peak_has_only_an_outer_steady_state():
    mm = _mm(_raw(0.19))
    fs = steady.flowing_rate(mm, 0.19)
    assert float(fs.gamma_dot) == 0.0 and bool(fs.beyond_yield)
    x = float(fs.outer_gamma_dot) * TAU
    assert _flow(x) == pytest.approx(0.19, rel=1e-12)
    r = math.sqrt(x * x / (1 + 4 * x * x) / R_Y2)
    assert float(fs.outer_radius) == pytest.approx(r, rel=1e-12) and r > 1


@pytest.mark.parametrize("solver", ["uniform", "gap"])
def test_both_solvers_start_on_the_inner_root(solver):
    raw = _raw(0.15, solver=solver)
    rec = Recorder()
    (uniform if solver == "uniform" else gap).solve(case_from_dict(raw), rec)
    # the gap's apparent rate is V/L = 2γ̇ (γ̇ = ½∂v/∂y, MODEL.md §1)
    gd0 = rec.column("gamma_dot")[0] if solver == "uniform" else rec.column("apparent_rate")[0] / 2
    assert gd0 == pytest.approx(_inner_root(0.15), rel=1e-9)


@pytest.mark.parametrize("solver", ["uniform", "gap"])
def test_a_start_outside_the_circle_is_static_yield_at_t0(tmp_path, solver):
    """Σ = 0.19: the only steady state is outside, and rest is none (constant τ relaxes ε): the run
    starts there and reports static yield at t = 0 (the event fires only on crossing the circle, so
    before it ran on without one); `tegap check` says so beforehand."""
    import yaml

    path = tmp_path / "outside.yaml"
    path.write_text(yaml.safe_dump(_raw(0.19, solver=solver)))
    out = tmp_path / "out"
    r = _tegap("check", str(path))
    assert (
        r.returncode == 0 and "outside the yield circle" in r.stdout and "r = 1.566 r_Y" in r.stdout
    )
    r = _tegap("run", str(path), "--out", str(out), "--no-plots")
    assert r.returncode == 0 and "stopped at static yield (Eq. (18)) at t = 0 " in r.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stopped"] == "static_yield" and summary["static_yield"]["t"] == 0.0
    e, ed = summary["static_yield"]["eps_e"], summary["static_yield"]["eps_d"]
    assert (e * e + ed * ed) / R_Y2 > 1.5**2


@pytest.mark.parametrize("solver", ["uniform", "gap"])
def test_rest_is_taken_when_the_only_flowing_state_lies_outside(solver):
    """Hybrid τ (1/τ(0) = 0: rest is a steady state). Σ = 0.2 is below the static yield stress at rest,
    σ_Y = (2/3)K₁r_Y = 0.2108, and its only flowing steady state is outside the circle (r = 1.45 r_Y):
    both solvers start at rest, ε from K₁ε − K₂ε³ = Σ on the inner branch (before: at γ̇ = 2.93)."""
    relax = {"law": "hybrid", "lambda1": 1.0, "T0": 0.5}
    raw = _raw(0.2, relax, solver)
    assert bool(steady.flowing_rate(_mm(raw), 0.2).beyond_yield)
    eps = brentq(lambda x: K1 * x - K2 * x**3 - 0.2, 0.0, math.sqrt(R_Y2))
    rec = Recorder()
    (uniform if solver == "uniform" else gap).solve(case_from_dict(raw), rec)
    rate = "gamma_dot" if solver == "uniform" else "apparent_rate"
    assert rec.column(rate)[0] == 0.0
    assert rec.column("eps_e" if solver == "uniform" else "eps_e_mean")[0] == pytest.approx(eps)


def test_given_values_outside_the_circle_are_static_yield_at_t0(tmp_path):
    raw = _raw(0.1)
    raw["initial"] = {"eps_e": 0.4, "T_m": 0.1}  # r = 0.4 > r_Y = 0.316
    rec = Recorder()
    final = uniform.solve(case_from_dict(raw), rec)
    assert final.extra["static_yield"]["t"] == 0.0 and list(rec.column("t")) == [0.0]


def test_a_dip_below_sigma_narrower_than_the_scan_is_found():
    """Co-rotational, power law n = 2 (x = γ̇τ = 1/(λγ̇)): σ(γ̇) = Kx/(1+4x²) + ηγ̇ has a local minimum;
    Σ 1.0001 times it dips below the curve over 0.04 decades, which the 20-per-decade scan missed
    (QA 11b: the start took γ̇ = 0.298 on the lower branch where the rule asks for 6.95). Expected
    values: the closed form, by scipy's bounded minimizer and brentq."""
    from scipy.optimize import minimize_scalar

    lam, eta = 2.0, 0.01
    raw = _raw(0.1)
    raw["material"].update(
        {"K": 1.0, "eta": eta, "elasticity": {"law": "linear"}, "corotational": True}
    )
    raw["material"]["relaxation"] = {"law": "power", "n": 2.0, "lambda": lam}

    def sigma(gd):
        x = 1.0 / (lam * gd)
        return x / (1 + 4 * x * x) + eta * gd

    low = minimize_scalar(sigma, bounds=(1.0, 50.0), method="bounded", options={"xatol": 1e-12})
    target = 1.0001 * low.fun
    expected = brentq(lambda g: sigma(g) - target, low.x, 100.0, xtol=1e-14)
    got = float(steady.flowing_rate(_mm(raw), target).gamma_dot)
    assert got == pytest.approx(expected, rel=1e-10) and got > 5.0


def test_a_steady_state_where_sigma_e_is_negative_is_found_above_sigma_over_eta():
    """Small-strain quartic, power n = 1: x = 1/λ = 1 at every rate, σ^e = K₁ − K₂ = −1, so the steady
    state under Σ = 0.5 flows at (Σ + 1)/η = 15 > Σ/η, beyond the scan's old bound (QA 11b: refused as
    'no flowing steady state'); it lies outside the yield circle: static yield at t = 0."""
    raw = _raw(0.5)
    raw["material"].update({"K": 1.0, "eta": 0.1, "corotational": False})
    raw["material"]["elasticity"] = {"law": "quartic", "K2": 2.0}
    raw["material"]["relaxation"] = {"law": "power", "n": 1.0, "lambda": 1.0}
    rec = Recorder()
    final = uniform.solve(case_from_dict(raw), rec)
    assert rec.column("gamma_dot")[0] == pytest.approx(15.0, rel=1e-12)
    assert final.extra["static_yield"]["t"] == 0.0
