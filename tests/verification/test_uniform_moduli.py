"""G′, G″ from time-domain runs by Fourier projection: Eq. (50) (τ constant, exact) and Eq. (60)
(1/τ = λ₁T_m, ω ≫ r_m, approximate; deviation reported, MODEL.md U7)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tegap.config import load_case
from tegap.model import analytic_uniform as au
from tegap.results import Recorder
from tegap.uniform import solve

CASE = Path(__file__).resolve().parents[2] / "cases" / "uniform" / "moduli-amplitude.yaml"


def moduli(*overrides: str, last: int = 4) -> tuple[float, float]:
    case = load_case(CASE, list(overrides))
    rec = Recorder()
    solve(case, rec)
    t = rec.column("t")
    om = case.drive.oscillation.omega
    m = t >= t[-1] - last * 2 * math.pi / om - 1e-9
    return au.moduli_from_signal(t[m], rec.column("gamma")[m], rec.column("sigma")[m], om)


def test_fourier_projection_of_a_known_signal():
    t = np.linspace(0, 6 * math.pi, 601)
    g = 0.3 * np.sin(t) + 0.1
    s = 0.3 * (2.0 * np.sin(t) + 5.0 * np.cos(t)) + 7.0
    assert au.moduli_from_signal(t, g, s, 1.0) == pytest.approx((2.0, 5.0), rel=1e-12)


def test_eq50_jeffreys_moduli_for_constant_tau():
    g_1, g_2 = moduli(
        "material.relaxation={law: constant, tau: 1.0}",
        "drive.oscillation.periods=10",
        "output.times={count: 640}",
    )
    ref = au.moduli_jeffreys(1.0, 100.0, 1.0, 6.0)
    assert g_1 == pytest.approx(ref[0], rel=1e-4)
    assert g_2 == pytest.approx(ref[1], rel=1e-4)


# (rms strain, periods): the start transient decays at 1/τ = λ₁T_m = 2·rms·ω
TABLE = [(0.05, 48), (0.2, 16), (0.5, 10), (1.0, 10), (2.0, 10)]


def test_eq60_deviation_table_small_strain():
    rows = []
    for rms, periods in TABLE:
        amp = rms * math.sqrt(2.0)
        g_1, g_2 = moduli(
            f"drive.oscillation.amplitude={amp}",
            f"initial.T_m={rms}",
            f"drive.oscillation.periods={periods}",
            f"output.times={{count: {64 * periods}}}",
            "time.rtol=1e-7",
        )
        r1, r2 = au.moduli_eq60(rms, 100.0, 2.0, 6.0, 1.0)
        rows.append((rms, g_1, float(r1), g_1 / r1 - 1, g_2, float(r2), g_2 / r2 - 1))
    print("\n rms    G'(sim)    G'(60)    dG'/G'    G''(sim)   G''(60)   dG''/G''")
    for r in rows:
        print(" {:4.2f} {:10.5f} {:9.5f} {:+9.2e} {:10.5f} {:9.5f} {:+9.2e}".format(*r))
    for rms, g_1, _, d1, g_2, _, d2 in rows:
        assert abs(d1) < 0.03 and abs(d2) < 0.03, rms
        if rms == 0.5:
            assert g_1 == pytest.approx(49.994, abs=2e-3)
            assert g_2 == pytest.approx(56.000, abs=2e-3)
        if rms == 2.0:
            assert g_1 == pytest.approx(5.8794, abs=2e-4)


def test_eq60_fails_with_corotational_terms_at_large_amplitude():
    g_1, g_2 = moduli(
        "material.corotational=true",
        "material.meso.r_m=0.01",
        "drive.oscillation.periods=12",
        "output.times={count: 768}",
        "time.rtol=1e-7",
    )
    r1, r2 = au.moduli_eq60(0.5, 100.0, 2.0, 6.0, 1.0)
    print(f"\nco-rotational rms 0.5: G' = {g_1:.4f} ({g_1 / r1 - 1:+.1%}), G'' = {g_2:.4f}")
    assert g_1 == pytest.approx(26.52, abs=0.05)
    assert g_2 == pytest.approx(43.26, abs=0.05)
    assert g_1 / r1 - 1 == pytest.approx(-0.47, abs=0.02)
