"""`tegap.uniform.reduced`: ε from σ^e + ηγ̇ = Σ, the reduced Jacobian, and where it applies."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.drive import DriveSignal
from tegap.uniform.core import make_system
from tegap.uniform.reduced import (
    SWITCH,
    EpsFromStress,
    RateFromStress,
    pick,
    reduction,
    stress_parts,
)
from tests.unit.fd import central_jacobian

MATERIAL = {
    "K": 3.0,
    "eta": 0.2,
    "relaxation": {"law": "power", "n": 1.0, "lambda": 2.0},
    "meso": {"r_m": 1.5, "f": 1.3},
}
VARIANTS = {
    "small": {},
    "corot-hb": {
        "corotational": True,
        "relaxation": {"law": "herschel_bulkley", "lambda1": 2.0, "T0": 0.5, "n": 0.5},
    },
    "aging": {"elasticity": {"law": "aging", "Delta": 0.7, "alpha": 1.2, "T1": 0.8}},
    # K₂ = 0.5: the branch peak σ^e ≈ 2.8 exceeds every Σ − ηγ̇ the random states reach (≤ 2.2)
    "corot-quartic": {"corotational": True, "elasticity": {"law": "quartic", "K2": 0.5}},
}


def _system(material: dict, control: str = "stress"):
    raw = {
        "name": "red",
        "material": material,
        "drive": {"control": control, "protocol": [{"until": 1.0, "ramp_to": 2.0}]},
        "time": {"t_end": 1.0},
    }
    case = case_from_dict(raw)
    return make_system(case, DriveSignal.from_config(case.drive))


@pytest.mark.parametrize("log_theta", [True, False], ids=["ln-theta", "theta"])
@pytest.mark.parametrize("kind", [EpsFromStress, RateFromStress, None])
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_reduced_jacobian_matches_central_differences(variant, kind, log_theta, rng):
    """ε (`EpsFromStress`) or γ̇ (`RateFromStress`) from the constraint, or neither (the full
    system), with u = ln θ or θ itself (`theta_form`) in the θ slot: σ^e + ηγ̇ = Σ to round-off, the
    other unknowns as given, and the (chain-rule) Jacobian against central differences."""
    canonical = _system({**MATERIAL, **VARIANTS[variant]})
    system = canonical if log_theta else canonical.theta_form()
    lay = system.lay
    if kind is None:
        for _ in range(3):
            y = system.native(
                canonical.pack(rng.uniform(-0.3, 0.3), rng.uniform(0, 0.3), 0.7, rng.uniform(-1, 1))
            )
            t = rng.uniform(0.1, 0.9)
            J, fd = system.jac(t, y), central_jacobian(system.rhs, t, y)
            ns = lay.n_state
            scale = np.max(np.abs(fd[:ns, :ns])) + 1.0
            assert np.max(np.abs(J[:ns, :ns] - fd[:ns, :ns])) < 1e-6 * scale, variant
        return
    red = kind(system)
    for _ in range(3):
        eps, eps_d = rng.uniform(-0.3, 0.3), rng.uniform(0.0, 0.3)
        y = system.native(canonical.pack(eps, eps_d, rng.uniform(0.2, 2.0), rng.uniform(-1.0, 1.0)))
        t = rng.uniform(0.1, 0.9)
        z = red.reduce(y)
        assert len(z) == lay.n - 1
        full = red.expand(t, z)
        kept = np.arange(lay.n) != red.dropped
        assert np.array_equal(full[kept], y[kept])
        s = system.decode(t, full)
        assert system.sigma_e(s)[0] + system.eta * s.gamma_dot == pytest.approx(
            float(system.drive.value(t)), rel=1e-13, abs=1e-15
        )
        J = red.jac(t, z)
        fd = central_jacobian(red.rhs, t, z)
        ns = lay.n_state - 1
        scale = np.max(np.abs(fd[:ns, :ns])) + 1.0
        assert np.max(np.abs(J[:ns, :ns] - fd[:ns, :ns])) < 1e-6 * scale, variant
        assert np.allclose(J[ns:, :ns], fd[ns:, :ns], rtol=1e-4, atol=1e-5 * scale)


def test_reduction_applies_to_stress_control_and_quartic_leaves_it_near_its_peak():
    """Stress control only; quartic ε is the inner-branch root of the cubic (Eq. (19)), and within
    ∂σ^e/∂ε < ½(K₁ − K₂ε_d²) of the branch's peak (static yield) `pick` gives the full system."""
    assert isinstance(reduction(_system(MATERIAL)), EpsFromStress)
    assert reduction(_system(MATERIAL, control="rate")) is None
    system = _system({**MATERIAL, "elasticity": {"law": "quartic", "K2": 2.0}})  # K₁ = 3
    peak = np.sqrt(3.0 / (3 * 2.0))  # 3ε² = K₁/K₂ at ε_d = 0
    for eps, expected in [(0.2, EpsFromStress), (0.9 * peak, type(None))]:
        y = system.pack(eps, 0.0, 1.0, 1e-3)
        assert isinstance(pick(system, y), expected)
    # the root on the inner branch: σ^e(ε) = Σ − ηγ̇ to round-off, ε below the peak
    red = EpsFromStress(system)
    y = system.pack(0.3, 0.0, 1.0, 0.2)
    full = red.expand(0.5, red.reduce(y))
    s = system.decode(0.5, full)
    assert 0 < s.eps < peak
    assert system.sigma_e(s)[0] + system.eta * s.gamma_dot == pytest.approx(
        float(system.drive.value(0.5)), rel=1e-14
    )


def test_pick_eliminates_the_smaller_part_of_the_stress_and_leave_has_hysteresis():
    """γ̇ is eliminated where the viscous stress dominates, ε where the elastic one does; each
    reduction's root function crosses zero only once the other is better by SWITCH."""
    system = _system(MATERIAL)  # K = 3, η = 0.2

    def state(eps, gamma_dot, theta=1.0):
        return system.pack(eps, 0.0, theta, gamma_dot)

    for eps, gd in [(0.0, 1.0), (0.01, 1.0), (0.2, 0.01), (0.1, 1e-30), (0.1, 2.0)]:
        y = state(eps, gd)
        viscous, elastic = stress_parts(system, y)
        assert viscous == pytest.approx(0.2 * gd) and elastic == pytest.approx(3.0 * eps)
        chosen = pick(system, y)
        assert isinstance(chosen, RateFromStress if viscous > 2 * elastic else EpsFromStress)
    # r = |ηγ̇|/|σ^e| = 3: γ̇ eliminated, and neither root function has crossed yet
    y = state(0.1, 4.5)
    assert isinstance(pick(system, y), RateFromStress)
    # r = 1 (Σ = 0: σ^e = −ηγ̇): ε eliminated (q carries no absolute tolerance)
    assert isinstance(pick(system, state(0.1, -1.5)), EpsFromStress)
    assert RateFromStress(system).leave(0.5, y) < 0 and EpsFromStress(system).leave(0.5, y) < 0
    # beyond the hysteresis band on either side, exactly one has
    hi, lo = (
        state(0.01, 1.5 * SWITCH * 3.0 * 0.01 / 0.2),
        state(0.1, 3.0 * 0.1 / (1.5 * SWITCH * 0.2)),
    )
    assert EpsFromStress(system).leave(0.5, hi) > 0 > RateFromStress(system).leave(0.5, hi)
    assert RateFromStress(system).leave(0.5, lo) > 0 > EpsFromStress(system).leave(0.5, lo)


def test_the_step_guard_counts_across_segments():
    """An oscillating stress switches reductions ~4 times per period (40 segments over 10 periods
    here, ~110 steps each, 4412 in all): `time.max_steps` bounds the steps between outputs over all
    segments, not per segment."""
    from tegap import uniform
    from tegap.errors import RunFailure
    from tegap.results import Recorder

    raw = {
        "name": "osc-segments",
        "solver": "uniform",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 3.0},
            "meso": {"r_m": 2.0},
        },
        "drive": {
            "control": "stress",
            "oscillation": {"amplitude": 0.6, "mean": 0.1, "omega": 3.0, "periods": 10},
        },
        "initial": {"eps_e": 0.0, "T_m": 0.1},
        "time": {"rtol": 1e-8, "atol": 1e-14, "max_steps": 600},
        "output": {"times": {"count": 2}},
    }
    with pytest.raises(RunFailure) as err:
        uniform.solve(case_from_dict(raw), Recorder())
    assert err.value.kind == "too_many_steps"
    raw["output"] = {"times": {"count": 200}}  # ≤ 335 steps between outputs (the start): runs
    uniform.solve(case_from_dict(raw), Recorder())
