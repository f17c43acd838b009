"""A mobile ρ₂ that demixes explosively says so when the run fails (QA 14a cases3/040: a uniform
ρ₂ = 1.08 under a rate ramp went to ρ₂ = −0.63 and γ̇ = 1160 within 0.014 s; IDA said only that its
convergence tests failed, naming T_m)."""

from __future__ import annotations

import pytest

from tegap.config import case_from_dict
from tegap.errors import RunFailure
from tegap.gap.problem import build_problem
from tegap.gap.solve import run_problem
from tegap.results import Recorder


def test_a_runaway_demixing_names_the_negative_density():
    raw = {
        "name": "rz040",
        "material": {
            "K": 28.8,
            "eta": 0.02834,
            "relaxation": {"law": "constant", "tau": 0.226},
            "meso": {"r_m": 1.569},
            "strain_diffusion": 0.09525,
            "density": {
                "mode": "mobile",
                "M": 2.614,
                "k_rho": 0.2703,
                "profile": {
                    "type": "tanh",
                    "y0": 0.6733,
                    "left": 1.2,
                    "right": 0.8,
                    "width": 0.1204,
                },
                "K": {"law": "linear", "slope": 0.8708},
                "w0": {"type": "double_well", "b": 0.1, "rho_a": 0.5, "rho_b": 1.5},
            },
        },
        "drive": {
            "control": "rate",
            "protocol": [{"until": 0.8837, "ramp_to": 0.2538}, {"until": 1.846, "ramp_to": 14.6}],
            "initial_value": 3.236,
        },
        "initial": {
            "T_m": 0.6211,
            "perturbation": {"amplitude": 0.001, "seed": 3, "field": "eps_e"},
        },
        "time": {"rtol": 1e-7, "atol": 1e-10, "t_end": 1.5},
        "output": {"times": {"count": 3}, "vtu": False},
        "gap": {"L": 0.9453, "elements": 12, "order": 1},
    }
    with pytest.raises(RunFailure) as exc:
        run_problem(build_problem(case_from_dict(raw)), Recorder())
    msg = str(exc.value)
    assert "structure density ρ₂ = ∂_yQ went below 0 (outside the model)" in msg, msg
    assert 1.4 < exc.value.t < 1.45
