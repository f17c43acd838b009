"""S4 (MODEL.md §4): elastic shear waves travel at c = sqrt(K/2ρ) (factor 2 from γ̇ = ½∂_y v).

Wall velocity V = a sin(ωt) at y = L, η = 0, τ = 1000 (ωτ ≫ 1, negligible damping, decay length
2cτ ≫ L). The phase of v at two points, from a lock-in fit over two periods before any reflection from
y = 0 comes back, gives the phase speed c = ωΔy/Δφ.
"""

from __future__ import annotations

import math

import numpy as np

from tegap import gap
from tegap.config import case_from_dict
from tegap.results import Recorder

K, RHO, OMEGA = 2.0, 1.0, 2 * math.pi


def test_shear_wave_phase_speed():
    case = case_from_dict(
        {
            "name": "s4",
            "material": {
                "K": K,
                "eta": 0.0,
                "rho": RHO,
                "relaxation": {"law": "constant", "tau": 1000.0},
                "meso": {"r_m": 1.0},
            },
            "gap": {"L": 10.0, "elements": 100, "order": 2},
            "drive": {
                "control": "rate",
                "oscillation": {"amplitude": 0.01, "omega": OMEGA, "phase": -math.pi / 2},
                "initial_value": 0.0,
            },
            "time": {"t_end": 4.0, "rtol": 1e-7, "atol": 1e-11},
            "output": {"times": {"every": 0.02}},
        }
    )
    rec = Recorder()
    gap.solve(case, rec)
    t = rec.column("t")
    y = rec.frames[0].y_nodes
    v = np.array([f.point_data["v"] for f in rec.frames])
    win = t >= 2.0 - 1e-9
    basis = np.column_stack([np.sin(OMEGA * t[win]), np.cos(OMEGA * t[win])])

    def phase(yy):
        j = int(np.argmin(np.abs(y - yy)))
        a, b = np.linalg.lstsq(basis, v[win, j], rcond=None)[0]
        return math.atan2(b, a), y[j]

    p1, y1 = phase(9.0)
    p2, y2 = phase(8.6)
    dphi = (p1 - p2) % (2 * math.pi)
    c_meas = OMEGA * (y1 - y2) / dphi
    c = math.sqrt(K / (2 * RHO))
    assert abs(c_meas / c - 1) < 0.01, c_meas
