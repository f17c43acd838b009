"""A mobile ρ₂ that takes K(ρ₂) or λ(ρ₂) to 0 stops there, named (fifteenth session). Before, the case
check tested the laws on the initial profile's levels only: the S1 density band with K slope 1.8 (zero
at ρ₂* = 1 − 1/1.8) and a well at ρ₂ = 0.2 demixed to ρ₂ = 0.14 and ran to t_end as "ok", with E_el < 0,
the elastic dissipation −56 and a negative wall stress at a positive wall velocity; a K table's linear
extension to 0 the same (dissipation −33); a λ slope failed later as "convergence tests failed"."""

from __future__ import annotations

import copy
import json
from types import SimpleNamespace

import numpy as np
import pytest

from tegap.cli import main
from tegap.config import case_from_dict
from tegap.errors import RunFailure
from tegap.gap.density import law_zeros
from tegap.gap.problem import build_problem
from tegap.gap.solve import run_problem
from tegap.results import Recorder

BAND = {  # cases/gap/density-band.yaml, coarser and shorter, with a well below K's zero
    "name": "kzero",
    "solver": "gap",
    "material": {
        "K": 1.0,
        "eta": 0.02,
        "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
        "meso": {"r_m": 1.0, "D": 1.0, "f": 1.0},
        "density": {
            "mode": "mobile",
            "profile": {"type": "tanh", "y0": 17.0, "left": 1.3, "right": 0.7, "width": 1.0},
            "K": {"law": "linear", "slope": 1.8},
            "M": 5.0,
            "k_rho": 0.1,
            "w0": {"type": "double_well", "b": 0.1, "rho_a": 0.2, "rho_b": 1.5},
        },
    },
    "gap": {"L": 20.0, "elements": 40, "order": 1},
    "drive": {"control": "rate", "value": 8.0},
    "initial": {"T_m": {"type": "tanh", "y0": 18.0, "left": 0.0, "right": 1.0, "width": 1.0}},
    "time": {"t_end": 20.0, "rtol": 1e-6, "atol": 1e-9},
    "output": {"times": {"count": 5}, "vtu": False},
}


def _with(**density) -> dict:
    raw = copy.deepcopy(BAND)
    raw["material"]["density"].update(density)
    return raw


def _zeros(**density):
    d = case_from_dict(_with(**density)).material.density
    return law_zeros(SimpleNamespace(K_law=d.K, lam_law=d.lambda1))


def test_the_zeros_of_the_laws_are_where_their_factors_vanish():
    (z,) = _zeros()
    assert (z.law, z.side) == ("K", "below")
    assert z.rho2 == pytest.approx(1.0 - 1.0 / 1.8)
    (z,) = _zeros(K={"law": "linear", "slope": -0.5})  # 1 − 0.5(ρ₂ − 1) = 0 at ρ₂ = 3
    assert (z.law, z.side, z.rho2) == ("K", "above", pytest.approx(3.0))
    (z,) = _zeros(K={"law": "linear", "slope": 0.0}, lambda1={"law": "linear", "slope": 2.0})
    assert (z.law, z.side, z.rho2) == ("lambda1", "below", pytest.approx(0.5))
    # a two-point table is its straight line: K = 0.5 + (ρ₂ − 0.7)/0.6 is 0 at ρ₂ = 0.4; rising, so
    # its upper extension never reaches 0
    (z,) = _zeros(K={"law": "table", "values": {0.7: 0.5, 1.3: 1.5}})
    assert (z.law, z.side, z.rho2) == ("K", "below", pytest.approx(0.4))
    # falling: K = 1.5 − (ρ₂ − 0.7)/0.6 is 0 at ρ₂ = 1.6
    (z,) = _zeros(K={"law": "table", "values": {0.7: 1.5, 1.3: 0.5}})
    assert (z.law, z.side, z.rho2) == ("K", "above", pytest.approx(1.6))
    assert _zeros(K={"law": "exponential", "slope": 3.0}) == ()
    lam_table = {"law": "table", "values": {0.0: 12.0, 1.0: 8.0}}  # np.interp: flat beyond
    assert _zeros(K={"law": "linear", "slope": 0.0}, lambda1=lam_table) == ()


@pytest.mark.parametrize(
    "density, law, rho_star",
    [
        ({}, "K", 1.0 - 1.0 / 1.8),
        ({"K": {"law": "table", "values": {0.7: 0.5, 1.3: 1.5}}}, "K", 0.4),
        (
            {"K": {"law": "linear", "slope": 1.0}, "lambda1": {"law": "linear", "slope": 1.8}},
            "lambda1",
            1.0 - 1.0 / 1.8,
        ),
    ],
)
def test_a_run_that_takes_a_law_to_zero_stops_there(density, law, rho_star):
    P = build_problem(case_from_dict(_with(**density)))
    with pytest.raises(RunFailure) as exc:
        run_problem(P, Recorder())
    f = exc.value
    assert f.kind == "outside_model" and f.field == "rho2"
    assert 0.0 < f.t < BAND["time"]["t_end"]
    assert f"material.density.{law} must stay > 0" in f.reason
    assert f"ρ₂* = {rho_star:.4g}" in f.reason, f.reason
    assert 0.0 <= f.y <= BAND["gap"]["L"]


def test_the_cli_exits_3_and_keeps_the_record(tmp_path):
    case = tmp_path / "kzero.json"  # JSON is YAML
    case.write_text(json.dumps(BAND))
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out), "--quiet"]) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert summary["failure"]["kind"] == "outside_model"
    rows = np.genfromtxt(out / "history.csv", delimiter=",", names=True)
    # the record ends at the root, the last state inside the model, where the wall stress is that
    # of a positive modulus (E_el ≥ 0 over the run; before, it went to −0.04 and the stress < 0)
    assert rows["t"][-1] == pytest.approx(summary["failure"]["t"])
    assert np.all(rows["E_el"] >= 0.0) and rows["wall_stress"][-1] > 0.0


def test_a_law_zero_the_run_never_reaches_changes_nothing():
    """The shipped band's K slope 1 is 0 at ρ₂ = 0, which its wells (0.5, 1.5) keep far away."""
    raw = _with(
        K={"law": "linear", "slope": 1.0},
        w0={"type": "double_well", "b": 0.1, "rho_a": 0.5, "rho_b": 1.5},
    )
    final, _ = run_problem(build_problem(case_from_dict(raw)), Recorder())
    assert final.final["t"] == pytest.approx(BAND["time"]["t_end"])


def test_a_resume_from_the_stop_stops_there_again(tmp_path):
    """QA 17 F1: the checkpoint is the state at the root, where IDA finds no root again, so
    `--resume` ran on through K < 0 (factor −0.028 in the kept frames) to a second stop at t = 3.608."""
    case = tmp_path / "kzero.json"
    raw = copy.deepcopy(BAND)
    raw["output"]["times"] = {"count": 20}  # a checkpoint every 1.0
    case.write_text(json.dumps(raw))
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out), "--quiet"]) == 3
    first_summary = json.loads((out / "summary.json").read_text())
    first = first_summary["failure"]
    assert main(["run", str(case), "--out", str(out), "--quiet", "--resume"]) == 3
    again_summary = json.loads((out / "summary.json").read_text())
    again = again_summary["failure"]
    # the counters of a resumed failure cover the whole run (QA 17 F6: 230 of 247 steps)
    assert again_summary["stats"]["steps"] >= first_summary["stats"]["steps"]
    assert again["kind"] == "outside_model" and again["t"] == pytest.approx(first["t"])
    rows = np.genfromtxt(out / "history.csv", delimiter=",", names=True)
    assert rows["t"][-1] == pytest.approx(first["t"]) and np.all(rows["E_el"] >= 0.0)


def test_at_p2_the_stop_holds_at_the_element_ends(tmp_path):
    """QA 17 F7: at P2 ρ₂ is linear in an element and the root read it at the Gauss points only, so
    the kept frame had ρ₂ = 0.44276 at the wall, below ρ₂* = 0.4444 (K factor −0.003)."""
    import meshio

    raw = copy.deepcopy(BAND)
    raw["gap"]["order"] = 2
    raw["output"]["vtu"] = True
    case = tmp_path / "kzero2.json"
    case.write_text(json.dumps(raw))
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out), "--quiet"]) == 3
    last = sorted(out.glob("profiles_*.vtu"))[-1]
    rho2 = meshio.read(last).point_data["rho2"]
    assert rho2.min() >= (1.0 - 1.0 / 1.8) - 1e-9


def test_check_notes_a_zero_at_rho2_0():
    """QA 18 LOW-3: K slope 1 is 0 at ρ₂ = 0; the note assumed a zero at 0 is never passed, but a
    demixing ρ₂ dips to it and the run stops there (exit 3), without a note from check."""
    from tegap.config.solver_rules import case_notes

    notes = case_notes(case_from_dict(_with(K={"law": "linear", "slope": 1.0})))
    assert any("is 0 at ρ₂ = 0," in n and "stops at it" in n for n in notes), notes
