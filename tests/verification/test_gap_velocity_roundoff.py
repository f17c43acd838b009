"""v's absolute tolerance is not asked below its round-off (`tegap.gap.tolerances.velocity_roundoff`).

Rate control without inertia: v is algebraic, set by γ̇ = (σ − Kε)/η, so one ulp of σ^e moves v by
~2L·ε_mach·σ/η (3.6e-13 here, σ ≈ 0.1). The shipped narrow band (K/η = 200, L = 40, V = 0.2,
atol 1e-13) gave v atol·V = 2e-14, below that: IDA's error test on v failed at t = 170 / 196 / 54
at 80 / 160 / 640 elements with D = 0, and at t = 49 with η = 0.00125 (K/η = 800, D = 1).

With D = 0 the steady state is analytic (MODEL.md §2.4, Eq. (8), (9a) with n = 1): in the band
θ = f²γ̇², 1/τ = λ_F T_m, so ε = γ̇τ = 1/λ_F, and the solid (θ = 0 from the start, no diffusion) stands
still: γ̇_F = V/(2W), σ = K/λ_F + η V/(2W) = 0.050125. The case's θ_reg = 1e-12 shifts T_m by
½θ_reg/θ ≈ 8e-10 relative, σ by ~4e-11.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tegap import gap
from tegap.config import load_case
from tegap.results import Recorder

CASE = Path(__file__).resolve().parents[2] / "cases" / "gap" / "narrow-band.yaml"


def _run(*overrides: str) -> Recorder:
    case = load_case(CASE, overrides=["output.vtu=false", "output.plots=false", *overrides])
    rec = Recorder()
    gap.solve(case, rec)
    return rec


@pytest.mark.parametrize(("order", "elements"), [(1, 80), (2, 40)])
def test_a_local_narrow_band_runs_to_its_analytic_stress(order, elements):
    """P2 too: its local θ (a lumped DG P1 θ, the default at D = 0) gives the analytic σ, where the
    continuous P2 θ gave 0.050128 and a band d = 3.88 instead of W = 4."""
    rec = _run(
        "material.meso.D=0",
        f"gap.order={order}",
        f"gap.elements={elements}",
        "output.times={count: 5}",
    )
    case = load_case(CASE)
    m = case.material
    p = m.density.profile
    width = p.y2 - p.y1
    lam_band = dict(m.density.lambda1.table)[p.inside]
    sigma = m.K / lam_band + m.eta * case.drive.value / (2.0 * width)
    assert rec.column("t")[-1] == case.time.t_end
    np.testing.assert_allclose(rec.column("wall_stress")[-1], sigma, rtol=1e-8)
    np.testing.assert_allclose(
        rec.column("gamma_dot_max")[-1], case.drive.value / (2.0 * width), rtol=1e-8
    )


def test_a_stiffer_narrow_band_runs_at_its_own_tolerances():
    """K/η = 800 with D = 1: the stationary stress the shipped case selects, within the η → 0
    analytic's reach (the case test's 3 %: η moves it by 1e-3 relative here)."""
    rec = _run("material.eta=0.00125", "output.times={count: 3}")  # the case's 320 elements
    shipped = _run("output.times={count: 3}")
    assert rec.column("t")[-1] == shipped.column("t")[-1] == 400.0
    np.testing.assert_allclose(
        rec.column("wall_stress")[-1], shipped.column("wall_stress")[-1], rtol=3e-3
    )


def test_a_tight_tolerance_does_not_put_v_below_its_round_off():
    """QA 12a: the floor's first form was capped at rtol·V_ref, which at rtol 1e-12 (atol 1e-15) put
    v's atol back under its round-off: the D = 0 narrow band failed on v. The analytic stress with
    the case's θ_reg: T_m enters 1/τ as θ(θ + θ_reg)^(-1/2), so ε = (1 + θ_reg/θ)^(1/2)/λ_F."""
    rec = _run("material.meso.D=0", "time.rtol=1e-12", "time.atol=1e-15", "output.times={count: 3}")
    case = load_case(CASE)
    m = case.material
    p = m.density.profile
    gd_band = case.drive.value / (2.0 * (p.y2 - p.y1))
    theta = (m.meso.f * gd_band) ** 2
    eps = (1.0 + m.relaxation.theta_reg / theta) ** 0.5 / dict(m.density.lambda1.table)[p.inside]
    assert rec.column("t")[-1] == case.time.t_end
    np.testing.assert_allclose(
        rec.column("wall_stress")[-1], m.K * eps + m.eta * gd_band, rtol=1e-10
    )
