"""A tabulated K(ρ₂) of a *mobile* ρ₂ is C¹ (`tegap.gap.density.smooth_table_scale`): μ₂ reads K′,
and a piecewise-linear table made it jump at the knots, where runs crawled (QA 15: 7 of 70 random
mobile cases hit the time limit on both the old and the new Newton, each with a knot inside ρ₂'s
range)."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.gap.density import scale_and_slope, smooth_table_scale
from tegap.gap.problem import build_problem
from tegap.gap.solve import run_problem
from tegap.results import Recorder

TABLE = ((0.0, 0.4187), (1.0, 1.0), (2.0, 1.769))


def test_the_smooth_table_meets_the_table_and_is_c1():
    xs = np.array([a for a, _ in TABLE])
    ys = np.array([b for _, b in TABLE]) / 1.728
    v, _ = smooth_table_scale(TABLE, xs, 1.728)
    np.testing.assert_allclose(v, ys, rtol=1e-14)  # the table's own points
    h = 1e-7
    for x in (0.0, 1.0, 2.0):  # K′ continuous at the knots and at the ends of the table
        _, left = smooth_table_scale(TABLE, np.array([x - h]), 1.728)
        _, right = smooth_table_scale(TABLE, np.array([x + h]), 1.728)
        assert abs(left[0] - right[0]) < 1e-5 * abs(right[0]), x
    x = np.linspace(-0.5, 2.5, 61)  # K′ is the derivative of K, inside and beyond the table
    v, s = smooth_table_scale(TABLE, x, 1.728)
    vp, _ = smooth_table_scale(TABLE, x + h, 1.728)
    vm, _ = smooth_table_scale(TABLE, x - h, 1.728)
    np.testing.assert_allclose(s, (vp - vm) / (2 * h), rtol=1e-6, atol=1e-8)
    inside = (x >= 0) & (x <= 2)
    assert np.all(np.diff(v[inside]) > 0)  # monotone like the table
    # the piecewise-linear (frozen) reading jumps there
    _, lin = scale_and_slope(_Law(TABLE), np.array([1.0 - h, 1.0 + h]), 1.728)
    assert abs(lin[1] - lin[0]) > 0.1 * abs(lin[0])


def test_a_two_point_table_stays_its_straight_line():
    table = ((0.0, 2.0), (1.0, 1.0))
    x = np.linspace(-1.0, 2.0, 13)
    v, s = smooth_table_scale(table, x, 1.0)
    np.testing.assert_allclose(v, 2.0 - x, rtol=1e-13)
    np.testing.assert_allclose(s, -1.0, rtol=1e-13)


class _Law:
    law = "table"

    def __init__(self, table):
        self.table = table


def test_a_mobile_rho2_on_a_knot_runs():
    """QA 15's m060, minimised: ρ₂ = 1.0 on the table's middle knot under shear. With the linear
    table both Newtons crawled into the time limit (IDA's at t = 0, tegap's by t ≈ 0.3); now 191
    steps, energy budget closed."""
    raw = {
        "name": "m060",
        "material": {
            "K": 1.728,
            "eta": 0.2407,
            "relaxation": {"law": "hybrid", "lambda1": 4.0, "T0": 0.1},
            "meso": {"r_m": 1.93, "f": 1.65},
            "density": {
                "mode": "mobile",
                "M": 0.1,
                "k_rho": 0.01,
                "profile": {"type": "uniform", "value": 1.0},
                "K": {"law": "table", "values": {a: b for a, b in TABLE}},
                "w0": {"type": "quadratic", "a": 0.09514, "rho_bar": 1.0},
            },
        },
        "gap": {"L": 4.763, "elements": 21, "order": 1},
        "drive": {"control": "rate", "value": 3.0},
        "initial": {"T_m": 0.7976},
        "time": {"t_end": 1.28, "rtol": 9.3e-7, "atol": 2.3e-11, "max_steps": 3000},
        "output": {"times": {"count": 6}, "vtu": False},
    }
    final, out = run_problem(build_problem(case_from_dict(raw)), Recorder())
    assert final.final["t"] == pytest.approx(1.28)
    assert out.steps < 1000
    assert abs(final.energy["residual"]) < 1e-4


def test_check_says_how_a_mobile_rho2_reads_a_k_table():
    from tegap.config.solver_rules import case_notes

    raw = {
        "name": "t",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 2.0},
            "meso": {"r_m": 1.0},
            "density": {
                "mode": "mobile",
                "M": 0.1,
                "profile": {"type": "uniform", "value": 1.0},
                "K": {"law": "table", "values": {0.0: 0.5, 1.0: 1.0, 2.0: 1.8}},
                "w0": {"type": "quadratic", "a": 0.1, "rho_bar": 1.0},
            },
        },
        "gap": {"L": 1.0, "elements": 8},
        "drive": {"control": "rate", "value": 1.0},
        "time": {"t_end": 1.0},
    }
    notes = case_notes(case_from_dict(raw))
    assert any("PCHIP" in n and "material.density.K" in n for n in notes)
    raw["material"]["density"]["mode"] = "frozen"
    for key in ("M", "w0"):
        raw["material"]["density"].pop(key)
    assert not any("PCHIP" in n for n in case_notes(case_from_dict(raw)))


def test_check_says_a_table_gives_the_modulus_itself():
    """QA 17 F8: a K table's values are K(ρ₂) (material.K does not scale them, unlike the linear and
    exponential laws: K = 1 and K = 2 gave byte-identical runs), and check said nothing; a frozen
    table holds its end values beyond its range, where a mobile K table extends linearly."""
    from tegap.config.solver_rules import case_notes
    from tegap.gap.problem import build_problem

    table = {"law": "table", "values": {0.5: 0.6, 1.0: 1.0, 1.5: 1.3}}
    raw = {
        "name": "t",
        "material": {
            "K": 2.0,
            "eta": 0.1,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
            "density": {"profile": {"type": "uniform", "value": 1.0}, "K": table},
        },
        "gap": {"L": 1.0, "elements": 4},
        "drive": {"control": "rate", "value": 1.0},
        "time": {"t_end": 1.0},
    }
    notes = case_notes(case_from_dict(raw))
    assert any("a table gives K(ρ₂) itself" in n and "material.K = 2" in n for n in notes), notes
    assert any("beyond [0.5, 1.5] the end values hold" in n for n in notes), notes
    # what the note says is what the solver does: K(ρ₂ = 1) = 1.0, not 2·1.0
    P = build_problem(case_from_dict(raw))
    assert np.allclose(P.model.K * P.sq.K, 1.0)
    raw["material"]["density"]["K"] = {"law": "linear", "slope": 0.5}
    assert not any("a table gives" in n for n in case_notes(case_from_dict(raw)))
