"""Every shipped case in cases/gap runs (at reduced size) and meets its headline analytic number.

The references are `tegap.model.analytic_gap` (MODEL.md §4 S1–S4); each case is loaded with
`load_case(path, overrides=[...])`, its `sweep:` dropped (one representative point), solved with the gap
solver in memory and measured with `tegap.analysis.run_analysis`, exactly as `tegap run` does.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from tegap import gap
from tegap.analysis import run_analysis
from tegap.config import load_case
from tegap.model import analytic_gap as ag
from tegap.results import Frame, Recorder

CASES = Path(__file__).resolve().parents[2] / "cases" / "gap"

# Cases in cases/gap that other test modules own (the mobile-density solver is not part of this file).
ELSEWHERE = {"density-band.yaml": "tests/verification/test_density_mobile.py"}

Check = Callable[[object, list[Frame], dict], tuple[float, float, float]]


def _lam(case) -> dict[float, float]:
    return dict(case.material.density.lambda1.table)


def _shear_band(case, frames, an) -> tuple[float, float, float]:
    m = case.material
    sig, _ = ag.equal_area_stress(m.K, m.eta, m.relaxation.lambda1, m.relaxation.T0, m.meso.f)
    return an["band_width"]["sigma"], sig, 2e-3


def _nonlocal(case, frames, an) -> tuple[float, float, float]:
    m = case.material
    nd = ag.nonlocal_decay(case.drive.value, m.K, _lam(case)[1.0], m.meso.D, m.meso.r_m, m.meso.f)
    return an["decay_length"]["length"], nd.ell_T, 2e-2


def _narrow(case, frames, an) -> tuple[float, float, float]:
    m = case.material
    p = m.density.profile
    lam = _lam(case)
    sig = ag.narrow_band_stress(p.y2 - p.y1, m.K, lam[0.0], m.K, lam[1.0], m.meso.D, m.meso.r_m)
    return frames[-1].scalars["wall_stress"], sig, 3e-2


def _wave(case, frames, an) -> tuple[float, float, float]:
    m = case.material
    ex = ag.shear_wave(case.drive.oscillation.omega, m.K, m.rho, m.relaxation.tau, m.eta)
    return an["wave"]["phase_speed"], ex["phase_speed"], 1e-2


def _creep(case, frames, an) -> tuple[float, float, float]:
    """γ̇ at y = 0.8 L against the local viscosity-bifurcation rate (σ − K/λ(y))/η (MODEL.md U8)."""
    fr = frames[-1]
    y = np.asarray(fr.y_nodes)
    j = int(np.argmin(np.abs(y - 0.8 * case.gap.L)))
    lam = np.interp(
        np.interp(y[j], case.material.density.profile.y, case.material.density.profile.values),
        *zip(*sorted(_lam(case).items())),
    )
    m = case.material
    return fr.point_data["gamma_dot"][j], (case.drive.value - m.K / lam) / m.eta, 2e-2


# file → (overrides for a reduced run, headline check)
TABLE: dict[str, tuple[list[str], Check]] = {
    "shear-band-width.yaml": (
        ["drive.value=40.0", "time.t_end=400.0", "output.times={count: 5}", "output.vtu=false"],
        _shear_band,
    ),
    "nonlocal-fluidization.yaml": (
        ["gap.elements=80", "time.t_end=60.0", "output.times={count: 4}"],
        _nonlocal,
    ),
    "narrow-band.yaml": (
        ["gap.elements=160", "time.t_end=250.0", "output.times={count: 6}"],
        _narrow,
    ),
    "shear-wave.yaml": (
        [
            "drive.oscillation.omega=2.0",
            "drive.oscillation.periods=10",
            "gap.L=12.0",
            "gap.elements=160",
            "analysis.wave.window=[6.0, 12.0]",
            "output.times={count: 321}",
        ],
        _wave,
    ),
    "creep-banding.yaml": (
        ["gap.elements=100", "time.t_end=200.0", "output.times={count: 5}"],
        _creep,
    ),
}


def test_every_gap_case_is_checked():
    """A new file in cases/gap must get a row in TABLE (or name the module that tests it)."""
    files = {p.name for p in CASES.glob("*.yaml")}
    missing = files - set(TABLE) - set(ELSEWHERE)
    assert not missing, f"cases/gap files without a headline test: {sorted(missing)}"
    assert set(TABLE) <= files, f"TABLE names files that do not exist: {set(TABLE) - files}"


@pytest.mark.parametrize("name", sorted(TABLE))
def test_gap_case_headline(name: str):
    overrides, check = TABLE[name]
    case = load_case(CASES / name, overrides=overrides)
    case = dataclasses.replace(case, sweep=None)
    rec = Recorder()
    fin = gap.solve(case, rec)
    an = run_analysis(case, rec.frames)
    for key, val in an.items():
        assert "error" not in val, f"{name}: analysis.{key} failed: {val}"
    value, expected, rel = check(case, rec.frames, an)
    assert abs(value / expected - 1.0) < rel, f"{name}: {value} vs {expected} (rel {rel})"
    assert abs(fin.energy["residual"]) < 1e-4, fin.energy
