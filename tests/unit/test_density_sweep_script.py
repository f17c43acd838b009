"""scripts/density_sweep.py builds every family's case (QA 8b: the convex family's overrides were
refused once the double well's keys under `quadratic` became an error, so the documented command
crashed before writing anything). Building the cases only: the sweep itself takes minutes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from tegap.config import load_case

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "density_sweep.py"


def _module():
    spec = importlib.util.spec_from_file_location("density_sweep", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("family", ["double_well", "convex"])
def test_every_family_case_loads(family):
    mod = _module()
    case = load_case(mod.CASE, mod.FAMILIES[family] + ["drive.value=8.0", "time.t_end=10.0"])
    w0 = case.material.density.w0
    assert w0.type == ("quadratic" if family == "convex" else "double_well")
