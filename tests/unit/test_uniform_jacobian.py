"""The uniform system's Jacobian vs central finite differences of its right-hand side."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.drive import DriveSignal
from tegap.uniform.core import make_system
from tests.unit.fd import central_jacobian

BASE = {
    "name": "jac",
    "material": {
        "K": 3.0,
        "eta": 0.2,
        "relaxation": {"law": "power", "n": 1.0, "lambda": 2.0},
        "meso": {"r_m": 1.5, "f": 1.3},
    },
    "drive": {"control": "rate", "protocol": [{"until": 1.0, "ramp_to": 2.0}]},
    "time": {"t_end": 1.0},
}


def _case(**changes):
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    raw["material"] = dict(BASE["material"])
    for key, val in changes.items():
        node = raw
        parts = key.split(".")
        for p in parts[:-1]:
            node[p] = dict(node.get(p, {}))
            node = node[p]
        node[parts[-1]] = val
    return case_from_dict(raw)


VARIANTS = {
    "rate-small": {},
    "rate-corot": {"material.corotational": True},
    "rate-hybrid-corot": {
        "material.corotational": True,
        "material.relaxation": {"law": "hybrid", "lambda1": 2.0, "T0": 0.3},
    },
    "rate-aging-meso41": {
        "material.elasticity": {"law": "aging", "Delta": 0.7, "alpha": 1.2, "T1": 0.8},
        "material.meso": {"r_m": 1.5, "T1": 0.6},
    },
    "stress-small": {"drive.control": "stress"},
    "stress-corot-hb": {
        "drive.control": "stress",
        "material.corotational": True,
        "material.relaxation": {"law": "herschel_bulkley", "lambda1": 2.0, "T0": 0.5, "n": 0.5},
    },
    "stress-quartic-corot": {
        "drive.control": "stress",
        "material.corotational": True,
        "material.elasticity": {"law": "quartic", "K2": 2.0},
    },
    "stress-aging": {
        "drive.control": "stress",
        "material.elasticity": {"law": "aging", "Delta": 0.7, "alpha": 1.2, "T1": 0.8},
    },
}


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_jacobian_matches_central_differences(variant, rng):
    case = _case(**VARIANTS[variant])
    system = make_system(case, DriveSignal.from_config(case.drive))
    lay = system.lay
    for _ in range(3):
        eps, eps_d = rng.uniform(-0.3, 0.3), rng.uniform(0.0, 0.3)
        theta = rng.uniform(0.2, 2.0)
        y = system.pack(eps, eps_d, theta, rng.uniform(-1.0, 1.0))
        y[lay.q0 :] = rng.uniform(0, 1, len(y) - lay.q0)
        t = rng.uniform(0.1, 0.9)
        J = system.jac(t, y)
        fd = central_jacobian(system.rhs, t, y)
        ns = lay.n_state
        scale = np.max(np.abs(fd[:ns, :ns])) + 1.0
        assert np.max(np.abs(J[:ns, :ns] - fd[:ns, :ns])) < 1e-6 * scale, variant
        # quadrature rows: forward differences inside jac
        assert np.allclose(J[ns:, :ns], fd[ns:, :ns], rtol=1e-4, atol=1e-5 * scale)
        # quadratures do not feed back
        assert np.all(J[:, ns:] == 0.0)


def test_complement_invariant_is_preserved():
    case = _case(**VARIANTS["rate-corot"])
    system = make_system(case, DriveSignal.from_config(case.drive))
    y = system.pack(0.2, 0.1, 1.0, None)
    f = system.rhs(0.3, y)
    assert f[system.lay.d] + f[system.lay.c] == pytest.approx(0.0, abs=1e-15)
