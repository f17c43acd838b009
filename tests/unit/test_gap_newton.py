"""The analytic Newton linear algebra (`tegap.gap.newton`): exact solves, J v, the skipped solve, and
the same solution as IDA's own difference-quotient band Jacobian (issue 6)."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.bench.cases import bench_case
from tegap.gap.jacobian import jacobian
from tegap.gap.newton import BandNewton
from tegap.gap.problem import build_problem
from tegap.gap.residual import Residual
from tegap.gap.solve import run_problem
from tegap.results import Recorder

from .test_gap_jacobian import CASES, _case, _random_state


def _setup(name, rng, cj=13.0, t=0.3):
    P = build_problem(_case(**CASES[name]))
    R = Residual(P)
    y, yp = _random_state(P, rng)
    r = R.evaluate(t, y, yp)[0]  # sets R.last (the wall stress sign)
    B = BandNewton(R)
    B.setup(t, y, yp, r, cj)
    J = jacobian(R, t, y, yp, cj).toarray()
    return P, B, J, (t, y, yp, r)


@pytest.mark.parametrize("name", sorted(CASES))
def test_solve_inverts_the_analytic_jacobian(name, rng):
    P, B, J, (t, y, yp, r) = _setup(name, rng)
    rv = rng.standard_normal(P.layout.n)
    zv = np.zeros_like(rv)
    B.solve(t, y, yp, r, rv, zv, 13.0, 0.0)
    assert np.linalg.norm(J @ zv - rv) <= 1e-10 * np.linalg.norm(rv) * np.linalg.cond(J) ** 0.5
    # accumulators are not factored: the block is smaller than the system
    assert B.nc < P.layout.n and B.stats.solves_skipped == 0


@pytest.mark.parametrize("name", sorted(CASES))
def test_jtimes_is_the_jacobian_at_any_cj(name, rng):
    P, B, _, (t, y, yp, r) = _setup(name, rng)
    v = rng.standard_normal(P.layout.n)
    for cj in (2.5, 40.0):  # not the factorised 13: the product is formed
        J = jacobian(B.R, t, y, yp, cj).toarray()
        Jv = np.zeros_like(v)
        B.jtimes(t, y, yp, r, v, Jv, cj)
        np.testing.assert_allclose(Jv, J @ v, rtol=1e-12, atol=1e-12 * np.abs(J).max())
    assert B.stats.jtimes_deferred == 0


@pytest.mark.parametrize("name", ["rate-P1-corot", "stress-P2-mass"])
def test_solve_at_a_new_cj_refactors_from_the_stored_partials(name, rng):
    """A solve at a c_j other than the factorised one is exact for J at that c_j (no Jacobian
    re-evaluation: the stored ∂F/∂y, ∂F/∂ẏ are re-combined and factored)."""
    P, B, _, (t, y, yp, r) = _setup(name, rng)
    rv = rng.standard_normal(P.layout.n)
    for cj in (13.0, 3.0, 3.0, 250.0):
        zv = np.zeros_like(rv)
        B.solve(t, y, yp, r, rv, zv, cj, 0.0)
        J = jacobian(B.R, t, y, yp, cj).toarray()
        assert np.linalg.norm(J @ zv - rv) <= 1e-10 * np.linalg.norm(rv) * np.linalg.cond(J) ** 0.5
    assert B.stats.jac_evals == 1 and B.stats.factorizations == 3  # set-up at 13, then 3 and 250


def test_second_gmres_solve_skipped_only_when_exact(rng):
    """At the factorised c_j, J v is deferred and solve(J v → v's buffer) returns v untouched; at
    another c_j, or with another output buffer, J v is formed and solved."""
    P, B, J, (t, y, yp, r) = _setup("rate-P1-corot", rng)
    v = rng.standard_normal(P.layout.n)
    Jv = np.zeros_like(v)
    B.jtimes(t, y, yp, r, v, Jv, 13.0)
    assert B.stats.jtimes_deferred == 1
    v_before = v.copy()
    B.solve(t, y, yp, r, Jv, v, 13.0, 0.0)
    assert B.stats.solves_skipped == 1
    np.testing.assert_array_equal(v, v_before)
    # same c_j but the output is not the J v input buffer: the deferred J v is formed, then solved
    B.jtimes(t, y, yp, r, v, Jv, 13.0)
    z = np.zeros_like(v)
    B.solve(t, y, yp, r, Jv, z, 13.0, 0.0)
    assert B.stats.solves_skipped == 1 and B.stats.jtimes_deferred == 2
    np.testing.assert_allclose(z, v_before, rtol=1e-8, atol=1e-8 * np.abs(v_before).max())
    # a different c_j: J v is formed (J ≠ P there), and the solve re-factors at that c_j
    J7 = jacobian(B.R, t, y, yp, 7.0).toarray()
    B.jtimes(t, y, yp, r, v, Jv, 7.0)
    np.testing.assert_allclose(Jv, J7 @ v, rtol=1e-12, atol=1e-12 * np.abs(J7).max())
    B.solve(t, y, yp, r, Jv, z, 7.0, 0.0)
    assert B.stats.solves_skipped == 1
    np.testing.assert_allclose(z, v_before, rtol=1e-8, atol=1e-8 * np.abs(v_before).max())


@pytest.mark.parametrize("order", [1, 2])
def test_analytic_and_difference_quotient_newton_agree(order):
    """The banding transient with both Newton linear algebras: the same solution to the tolerance,
    and the analytic one needs no difference-quotient residuals."""
    case = bench_case("transient", 60, order, rtol=1e-7, atol=1e-10)
    out = {}
    for analytic in (True, False):
        P = build_problem(case, accumulators_last=analytic)  # DQ: accumulators in the band
        fin, _ = run_problem(P, Recorder(), analytic_jacobian=analytic)
        out[analytic] = fin
    a, d = out[True], out[False]
    assert abs(a.final["wall_stress"] - d.final["wall_stress"]) < 1e-5 * abs(d.final["wall_stress"])
    assert abs(a.energy["residual"]) < 1e-5
    assert a.stats["factorizations"] >= a.stats["jac_evals"] >= 1  # re-factored on c_j changes
    assert a.stats["residual_calls"] == a.stats["rhs_evals"]
    assert "factorizations" not in d.stats


def test_newton_work_per_step_on_the_banding_transient():
    """Work counts, not times: with the exact Jacobian, modified Newton needs about one iteration per
    step, Jacobians are re-evaluated only on step-size changes, and IDA makes no difference-quotient
    residual calls (every residual it asks for is a Newton iteration or the initial-value solve)."""
    case = bench_case("transient", 200, 1, rtol=1e-5, atol=1e-8)
    fin, _ = run_problem(build_problem(case), Recorder())
    st = fin.stats
    assert st["rhs_evals"] == st["residual_calls"]
    assert st["residual_calls"] <= 2 * st["steps"]
    assert st["jac_evals"] <= st["steps"] / 3
    # GMRES: the preconditioner follows c_j, so one linear iteration per Newton iteration: a solve
    # of the residual and the skipped P⁻¹(J v) of the converged Krylov vector
    assert st["linear_iters"] <= 2 * st["residual_calls"]
    assert st["solves_skipped"] == st["jtimes"] == st["jtimes_deferred"]


def test_deferred_product_with_an_uninitialised_output_buffer(rng):
    """IDA's Krylov buffers hold whatever memory held (NaN included): a deferred J v must still be
    recognised by the solve that follows, and a solve of another vector must not read the buffer's
    old content. (Found as a rare IDA failure at t = 0 when the NaN bit patterns compared unequal.)"""
    P, B, J, (t, y, yp, r) = _setup("rate-P2-corot", rng)
    v = rng.standard_normal(P.layout.n)
    v_before = v.copy()
    Jv = np.full_like(v, np.nan)
    B.jtimes(t, y, yp, r, v, Jv, 13.0)
    B.solve(t, y, yp, r, Jv, v, 13.0, 0.0)
    assert B.stats.solves_skipped == 1
    np.testing.assert_array_equal(v, v_before)
    Jv[:] = np.nan
    B.jtimes(t, y, yp, r, v, Jv, 13.0)
    z = np.full_like(v, np.nan)
    B.solve(t, y, yp, r, Jv, z, 13.0, 0.0)  # not the skipped call: J v is formed and solved
    np.testing.assert_allclose(z, v_before, rtol=1e-8, atol=1e-8 * np.abs(v_before).max())


@pytest.mark.parametrize("name", sorted(CASES))
def test_in_place_slot_map_equals_the_general_one(name, monkeypatch):
    """The accumulators-last slot map (in place, no gathers) places every triplet where the general
    map does, with the same band and the same C pattern."""
    seen = {}
    fast = BandNewton._destination_last

    def spy(self, rows, cols):
        seen["rc"] = (rows.copy(), cols.copy())
        return fast(self, rows, cols)

    monkeypatch.setattr(BandNewton, "_destination_last", spy)
    B = BandNewton(Residual(build_problem(_case(**CASES[name]))))
    assert isinstance(B.cidx, slice) and "rc" in seen  # the fast map is the one used
    rows, cols = seen["rc"]
    slot_fast, nu_fast = fast(B, rows.copy(), cols.copy())
    got = (B.kl, B.ku, B.C_indices.copy(), B.C_indptr.copy())
    slot_gen, nu_gen = B._destination_general(rows, cols)
    assert nu_fast == nu_gen and (B.kl, B.ku) == got[:2]
    np.testing.assert_array_equal(slot_fast, slot_gen)
    np.testing.assert_array_equal(B.C_indices, got[2])
    np.testing.assert_array_equal(B.C_indptr, got[3])
