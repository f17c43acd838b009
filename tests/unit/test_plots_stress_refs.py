"""The reference rates of the stress-controlled uniform figures (`tegap.plots.stress_refs`), against the
paper's closed forms: the critical state σ = K/λ₁ + ηγ̇ of 1/τ = λ₁T_m (Sec. "Viscosity Bifurcation"),
the hybrid flow curve's larger root of ηλ₁γ̇² − (σλ₁ − K)γ̇ + KT₀ = 0 (MODEL.md S1), and Eq. (39)
γ̇₂ = γ̇ᵢ Σ_f/Σᵢ after a jump from the critical state."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
import yaml

from tegap.plots.stress_refs import stress_references
from tegap.plots.uniform import _reference_rates

CASES = Path(__file__).resolve().parents[2] / "cases" / "uniform"


def _case(name: str, **drive) -> dict:
    raw = yaml.safe_load((CASES / f"{name}.yaml").read_text(encoding="utf-8"))
    raw.pop("sweep", None)
    raw["drive"].update(drive)
    return raw


def _by_kind(case: dict) -> dict[str, float]:
    return {kind: gd for kind, gd, _ in stress_references(case)}


def test_a_jump_from_the_critical_state_gets_eq_39():
    raw = _case("stress-jump")
    m, d = raw["material"], raw["drive"]
    K, eta, lam = m["K"], m["eta"], m["relaxation"]["lambda"]
    gd_i = (d["initial_value"] - K / lam) / eta  # 100 /s
    refs = _by_kind(raw)
    assert "steady" not in refs  # Σ_f = 5 < K/λ₁ = 10: the final state is rest
    assert refs["before"] == pytest.approx(gd_i, rel=1e-9)
    assert refs["after"] == pytest.approx(gd_i + (d["value"] - d["initial_value"]) / eta, rel=1e-9)
    assert refs["fast"] == pytest.approx(gd_i * d["value"] / d["initial_value"], rel=1e-9)


@pytest.mark.parametrize(("sigma", "flows"), [(9.5, False), (10.5, True)])
def test_viscosity_bifurcation_lines_for_n_equal_1(sigma, flows):
    raw = _case("bifurcation-power1", value=sigma)
    m = raw["material"]
    refs = _by_kind(raw)
    if flows:
        expected = (sigma - m["K"] / m["relaxation"]["lambda"]) / m["eta"]  # 50 /s
        assert refs["steady"] == pytest.approx(expected, rel=1e-8)
    else:
        assert "steady" not in refs


def test_the_hybrid_flow_curve_root():
    raw = _case("bifurcation-hybrid", value=10.5)
    m = raw["material"]
    K, eta, lam, T0 = m["K"], m["eta"], m["relaxation"]["lambda1"], m["relaxation"]["T0"]
    b = 10.5 * lam - K
    root = (b + math.sqrt(b * b - 4.0 * eta * lam * K * T0)) / (2.0 * eta * lam)  # 47.913
    assert _by_kind(raw)["steady"] == pytest.approx(root, rel=1e-8)


def test_no_lines_for_rate_control_or_an_unreadable_case():
    assert stress_references(yaml.safe_load((CASES / "overshoot.yaml").read_text())) == []
    assert stress_references({"material": {"K": -1}}) == []
    assert stress_references(None) == []


@pytest.mark.parametrize(
    ("signed", "expected"), [(True, [45.45454545, 100.0]), (False, [45.45454545, 100.0, 500.0])]
)
def test_the_lines_are_drawn_and_a_negative_rate_is_skipped_on_a_log_axis(signed, expected):
    fig, ax = plt.subplots()
    ax.set_yscale("log")
    _reference_rates(ax, _case("stress-jump"), signed=signed)
    drawn = sorted(float(line.get_ydata()[0]) for line in ax.get_lines())
    assert drawn == pytest.approx(expected, rel=1e-8)
    plt.close(fig)
