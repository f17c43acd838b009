"""Energy budget of the gap solver (MODEL.md §2.7): a verification invariant.

E_kin + E_el + E_m − E(0) = ∫Vσ(L)dt + wall heat − ∫∫[(2/τ)(σ^eε + σ^e_11ε_d) + βhθ] (+ aging source
− lost heating), integrated by element-local accumulators. A banding transient (hybrid τ, ρ > 0, seeded
T_m at the moving wall) must close it to < 1e-4 relative at rtol 1e-7, and the residual must fall
with rtol; the aging / Eq. (41) variant reports its non-compliant terms apart and still closes.
"""

from __future__ import annotations

import numpy as np
import pytest

from tegap import gap
from tegap.config import case_from_dict
from tegap.results import Recorder


def _band_case(rtol: float, **material):
    mat = {
        "K": 1.0,
        "eta": 0.02,
        "rho": 0.05,
        "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
        "meso": {"r_m": 1.0, "D": 1.0},
    }
    mat.update(material)
    return case_from_dict(
        {
            "name": "energy",
            "material": mat,
            "gap": {"L": 20.0, "elements": 100, "order": 1},
            "drive": {"control": "rate", "value": 8.0},
            "initial": {
                "T_m": {"type": "tanh", "y0": 18.0, "left": 0.0, "right": 1.0, "width": 1.0}
            },
            "time": {"t_end": 30.0, "rtol": rtol, "atol": rtol * 1e-3},
            "output": {"times": {"every": 10.0}},
        }
    )


def test_energy_budget_banding_transient():
    res = {}
    for rtol in (1e-3, 1e-7):
        rec = Recorder()
        final = gap.solve(_band_case(rtol), rec)
        res[rtol] = abs(final.energy["residual"])
        assert final.energy["dissipated_elastic"] > 0 and final.energy["dissipated_meso"] > 0
        assert final.energy["work_in"] > 0
    # it is a band: the high-rate region covers part of the gap only
    assert 0.1 * 20 < rec.frames[-1].scalars["band_width"] < 0.9 * 20
    assert res[1e-7] < 1e-4
    # measured: 2.6e-6 at rtol 1e-3, 4e-8 at 1e-4, ~1e-9 at 1e-5…1e-7 (round-off level), 4e-11 at 1e-8
    assert res[1e-7] < 0.01 * res[1e-3]


def test_energy_budget_wall_heat_and_noncompliant_terms():
    case = case_from_dict(
        {
            "name": "energy-aging",
            "material": {
                "K": 1.0,
                "eta": 0.1,
                "rho": 0.2,
                "corotational": True,
                "elasticity": {"law": "aging", "Delta": 0.5, "alpha": 1.0, "T1": 0.5},
                "relaxation": {"law": "hybrid", "lambda1": 3.0, "T0": 0.2},
                "meso": {"r_m": 1.0, "D": 0.5, "T1": 0.3, "wall_T_m": {"lower": 0.3}},
            },
            "gap": {"L": 2.0, "elements": 16, "order": 2},
            "drive": {"control": "stress", "value": 0.3, "wall_mass": 0.1},
            "initial": {"T_m": 0.5},
            "time": {"t_end": 5.0, "rtol": 1e-8, "atol": 1e-11},
            "output": {"times": {"every": 1.0}},
        }
    )
    final = gap.solve(case, Recorder())
    e = final.energy
    assert abs(e["residual"]) < 1e-5
    assert e["aging_source"] != 0.0 and e["heating_lost"] > 0.0 and e["wall_heat_in"] != 0.0
    assert abs(e["work_in"]) > 0
    assert np.isfinite(list(e.values())).all()


def _graded_modulus_case(rtol: float, elements: int, order: int = 1):
    """A frozen tanh ρ₂ with K(ρ₂) exponential: the modulus varies inside every element near y0."""
    return case_from_dict(
        {
            "name": "energy-graded-K",
            "material": {
                "K": 1.0,
                "eta": 0.03,
                "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
                "meso": {"r_m": 1.5, "D": 0.6},
                "strain_diffusion": 0.05,
                "density": {
                    "mode": "frozen",
                    "profile": {"type": "tanh", "y0": 4.0, "left": 1.4, "right": 0.6, "width": 0.7},
                    "K": {"law": "exponential", "slope": 0.8},
                    "lambda1": {"law": "table", "values": {0.5: 14.0, 1.5: 6.0}},
                },
            },
            "gap": {"L": 10.0, "elements": elements, "order": order},
            "drive": {"control": "rate", "value": 4.0},
            "initial": {
                "T_m": {"type": "tanh", "y0": 8.5, "left": 0.0, "right": 1.0, "width": 0.5}
            },
            "time": {"t_end": 20.0, "rtol": rtol, "atol": rtol * 1e-4},
            "output": {"times": {"list": [0.0, 20.0]}},
        }
    )


def test_energy_budget_closes_with_a_modulus_graded_inside_elements():
    """K(ρ₂(y)) varying inside an element: the strain rows are tested with K (module
    `tegap.gap.assemble.modulus_weighted_strain_rows`), so the budget follows rtol, not the mesh.
    Measured (t_end 60, no D_e) with the plain rows: −8.1e-5 at 50 elements for rtol 1e-6 and 1e-9
    alike, falling as h²; with the weighted rows −3.0e-8 and −1.7e-10. This case, 20 elements: −2.9e-6
    (rtol 1e-4), −3.1e-9 (1e-8; 40 elements −3.2e-9, P2 at 10: −3.4e-9); the plain rows gave −4.7e-4."""
    res = {}
    for rtol, n in ((1e-4, 20), (1e-8, 20), (1e-8, 40)):
        res[rtol, n] = abs(gap.solve(_graded_modulus_case(rtol, n), Recorder()).energy["residual"])
    assert res[1e-8, 20] < 1e-8
    assert res[1e-8, 20] < 0.01 * res[1e-4, 20]  # the tolerance sets it …
    assert res[1e-8, 40] < 1e-8  # … not the mesh
    p2 = abs(gap.solve(_graded_modulus_case(1e-8, 10, order=2), Recorder()).energy["residual"])
    assert p2 < 1e-8


def _strain_diffusion_case(elasticity: dict, order: int, rho: float) -> dict:
    """QA 10a's case: an initial ε step relaxing by strain diffusion (D_e = 0.176) in a sheared gap."""
    return {
        "name": "energy-strain-diffusion",
        "material": {
            "K": 1.0,
            "eta": 0.035,
            "rho": rho,
            "corotational": True,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 6.3},
            "meso": {"r_m": 6.5, "D": 0.5},
            "elasticity": elasticity,
            "strain_diffusion": 0.176,
        },
        "gap": {"L": 7.72, "elements": 54, "order": order},
        "drive": {"control": "rate", "value": 0.9152},
        "initial": {
            "T_m": 1.719,
            "eps_e": {"type": "tanh", "y0": 4.0, "left": 0.0, "right": 0.2, "width": 0.5},
        },
        "time": {"t_end": 1.0, "rtol": 1e-8, "atol": 1e-12},
        "output": {"times": {"count": 3}, "plots": False, "vtu": False},
    }


@pytest.mark.parametrize(
    "order,rho", [(1, 0.0), (2, 0.0), (1, 0.44)], ids=["P1", "P2", "P1-inertia"]
)
def test_energy_budget_closes_with_strain_diffusion_and_quartic_elasticity(order, rho):
    """The power of +D_e∂²ε is taken against ∂w/∂ε = 2σ^e (projected onto the strain space), not 2Kε:
    with quartic elasticity (Eq. (19)) 2Kε left 3.8e-5 (2.4e-3 with inertia) at every mesh and rtol
    (QA 10a). Linear elasticity closes to the same level, so the quartic budget is now as exact."""
    quartic = {"law": "quartic", "K2": 4.4}
    res = {}
    for name, el in (("quartic", quartic), ("linear", {"law": "linear"})):
        fin = gap.solve(case_from_dict(_strain_diffusion_case(el, order, rho)), Recorder())
        res[name] = fin.energy["residual"]
    print(f"P{order} rho {rho}: residual quartic {res['quartic']:.2e}, linear {res['linear']:.2e}")
    assert abs(res["quartic"]) < 1e-6
    assert abs(res["quartic"]) < 10 * max(abs(res["linear"]), 1e-8)


@pytest.mark.parametrize("meso", [{"r_m": 1.0, "T1": 0.1}, {"r_m": 1e-6}])
def test_wall_work_is_exact_where_the_fields_are_easy(meso):
    """QA 14a HIGH-1: an elastic solid held at θ ≡ 0 (Eq. (41), power law n = 1: 1/τ = λT_m = 0)
    loads at γ̇ = V/(2L) = ½: ε = t/2 is linear, BDF1 integrates it exactly, and IDA took steps up to
    0.3 at order 1 — with the energy accumulators out of the error test the wall work took backward
    Euler's first-order error (work_in 0.3318, residual −0.23). The same with r_m = 1e-6, T_m(0) = 1,
    τ = 1e6 (QA 14a g_const): a meso-energy of 2e4 must not loosen the work's bound (work_in was
    1.4e-3 off, the residual normalised by E_m read 2e-8). Expected (closed form): σ = Kε + ηγ̇
    = t/2 + 0.005, W = ∫₀¹ Vσ dt = 0.255, E_el = ∫Kε² dy = 0.25 (τ = 1e6: 1e-6 relative)."""
    case = case_from_dict(
        {
            "name": "easy",
            "material": {
                "K": 1.0,
                "eta": 0.01,
                "relaxation": (
                    {"law": "power", "n": 1.0, "lambda": 10.0}
                    if "T1" in meso
                    else {"law": "constant", "tau": 1e6}
                ),
                "meso": meso,
            },
            "gap": {"L": 1.0, "elements": 10},
            "drive": {"control": "rate", "value": 1.0},
            "initial": {"T_m": 0.0 if "T1" in meso else 1.0},
            "time": {"t_end": 1.0},
            "output": {"times": {"count": 4}},
        }
    )
    fin = gap.solve(case, Recorder())
    e = fin.energy
    assert fin.final["wall_stress"] == pytest.approx(0.505, rel=1e-6)
    assert e["E_el"] == pytest.approx(0.25, rel=2e-6)
    assert e["work_in"] == pytest.approx(0.255, rel=1e-6)  # rtol 1e-6
    assert abs(e["residual"]) < 1e-6
