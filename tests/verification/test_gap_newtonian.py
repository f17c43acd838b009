"""S5 (MODEL.md §4): Newtonian start-up, ρ∂_t v = (η/2)∂²_y v, against its Fourier series.

K is made irrelevant (K = 1e-6 with τ = 1e-4: σ^e ≈ Kτγ̇ ~ 1e-10); the upper wall jumps from rest to V
at t = 0. Exact: v = Vy/L + Σₙ (2V/nπ)(−1)ⁿ sin(nπy/L) exp(−ν(nπ/L)²t), ν = η/(2ρ).
"""

from __future__ import annotations

import numpy as np

from tegap import gap
from tegap.config import case_from_dict
from tegap.results import Recorder

RHO, ETA, L, V = 1.0, 1.0, 1.0, 1.0


def exact(y: np.ndarray, t: float, terms: int = 400) -> np.ndarray:
    nu = ETA / (2 * RHO)
    n = np.arange(1, terms + 1)[:, None]
    with np.errstate(under="ignore"):
        decay = np.exp(-nu * (n * np.pi / L) ** 2 * t)
        series = (2 * V / (n * np.pi)) * (-1.0) ** n * np.sin(n * np.pi * y[None, :] / L) * decay
        return V * y / L + series.sum(axis=0)


def test_newtonian_startup_fourier_series():
    case = case_from_dict(
        {
            "name": "s5",
            "material": {
                "K": 1e-6,
                "eta": ETA,
                "rho": RHO,
                "relaxation": {"law": "constant", "tau": 1e-4},
                "meso": {"r_m": 1.0},
            },
            "gap": {"L": L, "elements": 40, "order": 2},
            "drive": {
                "control": "rate",
                "protocol": [{"until": 10.0, "value": V}],
                "initial_value": 0.0,
            },
            "time": {"t_end": 0.5, "rtol": 1e-8, "atol": 1e-11},
            "output": {"times": {"list": [0.0, 0.02, 0.05, 0.1, 0.2, 0.5]}},
        }
    )
    rec = Recorder()
    final = gap.solve(case, rec)
    errs = []
    for fr in rec.frames[1:]:
        y = fr.y_nodes
        errs.append(np.max(np.abs(fr.point_data["v"] - exact(y, fr.t))) / V)
    assert max(errs) < 2e-4, errs
    # wall stress σ(L) = (η/2)∂_y v(L) = (ηV/2L)(1 + 2Σₙ exp(−ν(nπ/L)²t))
    n = np.arange(1, 200)
    nu = ETA / (2 * RHO)
    with np.errstate(under="ignore"):
        sig = ETA * V / (2 * L) * (1 + 2 * np.sum(np.exp(-nu * (n * np.pi / L) ** 2 * 0.5)))
    assert abs(final.final["wall_stress"] / sig - 1) < 1e-4
    # the impulsive start is booked as work; the budget closes
    assert abs(final.energy["residual"]) < 1e-4
