"""The uniform core reports bad states as RunFailure (never clips silently)."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.drive import DriveSignal
from tegap.errors import RunFailure
from tegap.uniform.core import make_system
from tegap.uniform.integrate import check_state

RAW = {
    "name": "fail",
    "material": {
        "K": 1.0,
        "eta": 0.1,
        "relaxation": {"law": "power", "n": 1.0, "lambda": 2.0},
        "meso": {"r_m": 1.0},
        "corotational": True,
    },
    "drive": {"control": "rate", "value": 1.0},
    "time": {"t_end": 1.0},
}


def _system():
    case = case_from_dict(RAW)
    return make_system(case, DriveSignal.from_config(case.drive))


def test_negative_theta_is_a_failure():
    sy = _system()
    y = sy.pack(0.1, 0.0, 1.0, None)
    y[sy.lay.th] = -1e-6
    with pytest.raises(RunFailure) as exc:
        check_state(sy, 0.5, y, 1e-12)
    assert exc.value.field == "theta" and exc.value.t == 0.5
    y[sy.lay.th] = -1e-13  # round-off below the atol scale is accepted
    check_state(sy, 0.5, y, 1e-12)


def test_nan_names_the_field():
    sy = _system()
    y = sy.pack(0.1, 0.0, 1.0, None)
    y[sy.lay.d] = np.nan
    with pytest.raises(RunFailure) as exc:
        check_state(sy, 0.25, y, 1e-12)
    assert exc.value.field == "eps_d"
