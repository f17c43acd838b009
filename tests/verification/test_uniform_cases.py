"""Every shipped case in cases/uniform runs (at reduced size) and meets its headline closed form."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tegap.config import load_case
from tegap.model import analytic_uniform as au
from tegap.results import Recorder
from tegap.uniform import flow_curve, solve

CASES = Path(__file__).resolve().parents[2] / "cases" / "uniform"


def _fig4(rec, fin, case):
    e = rec.column("eps_e")
    return (np.max(e), 0.145424, 2e-3) if case.initial.T_m == 1.0 else (np.min(e), 0.055258, 2e-3)


def _jump(rec, fin, case):
    e, _ = au.jump_corotational(fin.final["t"], 0.1, case.drive.value, 1.0)
    return fin.final["eps_e"], float(e), 1e-7


def _inversion(rec, fin, case):
    return fin.final["eps_e"], au.relax_small_strain(1.0, 0.0, 0.1, 0.2), 1e-7


def _flow(rec, fin, case):
    gd = rec.column("gamma_dot")
    return (
        rec.column("sigma")[-1],
        float(au.hybrid_flow_curve(gd[-1], 1e7, 0.05, 4e-6, 1e-5)),
        1e-12,
    )


def _moduli(rec, fin, case):
    t, om = rec.column("t"), case.drive.oscillation.omega
    m = t >= t[-1] - 2 * 2 * math.pi / om - 1e-9
    g_1, _ = au.moduli_from_signal(t[m], rec.column("gamma")[m], rec.column("sigma")[m], om)
    return g_1, float(au.moduli_eq60(0.5, 100.0, 2.0, 6.0, 1.0)[0]), 1e-3


def _bif_power(rec, fin, case):
    return rec.column("gamma_dot")[-1] / rec.column("T_m")[-1], 9.5 / 10.0, 1e-3


def _bif_hybrid(rec, fin, case):
    return fin.final["gamma_dot"], 47.9129, 2e-3


def _stress_jump(rec, fin, case):
    return fin.final["eps_e"], au.stress_jump_intermediate(11.0, 5.0, 0.1, 100.0)[0], 1e-5


def _aging(rec, fin, case):
    t_end = fin.final["t"]
    return fin.final["T_m"] ** 2 / 1e-4, float(au.aging_decay_exact(t_end, 0.01, 1.0, 1.0)[0]), 1e-6


def _static(rec, fin, case):
    return fin.extra["static_yield"]["sigma_e"], au.static_yield(1.0, 2.0)["sigma_Y"], 1e-8


# file → (overrides for a reduced run, headline (value, expected, rel))
TABLE = {
    "overshoot.yaml": (["time.t_end=0.5", "output.times={count: 500}"], _fig4),
    "polymer-jump.yaml": (["time.t_end=3.0", "output.times={count: 30}"], _jump),
    "rate-inversion.yaml": (["time.t_end=1.0"], _inversion),
    "flow-curve.yaml": (["flow_curve.rates={log: {from: 1.0e-8, count: 15}}"], _flow),
    "moduli-amplitude.yaml": (
        ["drive.oscillation.periods=8", "output.times={count: 512}", "time.rtol=1e-7"],
        _moduli,
    ),
    "bifurcation-power1.yaml": (["output.times={log: {from: 1.0, count: 40}}"], _bif_power),
    "bifurcation-hybrid.yaml": (["time.t_end=5000", "output.times={count: 20}"], _bif_hybrid),
    "stress-jump.yaml": ([], _stress_jump),
    "aging.yaml": (["time.t_end=1000", "output.times={count: 10}"], _aging),
    "static-yield.yaml": (["output.times={count: 40}"], _static),
}


def test_every_case_file_is_covered():
    assert sorted(p.name for p in CASES.glob("*.yaml")) == sorted(TABLE)


@pytest.mark.parametrize("name", sorted(TABLE))
def test_case_runs_and_meets_headline(name):
    overrides, headline = TABLE[name]
    case = load_case(CASES / name, overrides)
    assert case.name and case.description
    rec = Recorder()
    fin = (flow_curve if case.flow_curve is not None else solve)(case, rec)
    assert fin is not None and rec.frames
    value, expected, rel = headline(rec, fin, case)
    assert value == pytest.approx(expected, rel=rel), name
    assert fin.energy["residual"] < 100 * case.time.rtol  # budget closes to the tolerance
    assert set(fin.stats) >= {"steps", "rhs_evals", "jac_evals", "wall_time_s"}
