"""Gap solver plumbing: mesh with jumps and refinement, DOF layout, restart, static-yield event."""

from __future__ import annotations

import numpy as np
import pytest

from tegap import gap
from tegap.config import case_from_dict
from tegap.config.schema import Refine
from tegap.gap.mesh import build_mesh
from tegap.gap.problem import build_problem
from tegap.results import Recorder


def test_mesh_nodes_sorted_with_jumps_and_refinement():
    m = build_mesh(
        10.0, 10, grading=2.0, refine=(Refine(y=5.0, width=2.0, factor=4),), jumps=[3.33]
    )
    assert np.all(np.diff(m.nodes) > 0)
    assert np.any(np.isclose(m.nodes, 3.33)) and m.nodes[0] == 0.0 and m.nodes[-1] == 10.0
    assert np.all(m.mesh.t[1] == m.mesh.t[0] + 1)  # elements numbered left to right


def test_overlapping_refine_windows_take_the_largest_factor():
    """QA 16 L3: windows were applied one after another, so where factors 2 (on [0.4, 0.6]) and 3 (on
    [0.5, 0.7]) overlap the element was split 6 times (10 → 18 elements). By the midpoint rule the
    base elements at 0.45 (factor 2), 0.55 (both: 3) and 0.65 (3) split, the other 7 stay."""
    windows = (Refine(y=0.5, width=0.2, factor=2), Refine(y=0.6, width=0.2, factor=3))
    h = build_mesh(1.0, 10, refine=windows).h
    assert h.size == 7 + 2 + 3 + 3
    assert np.allclose(np.sort(h), np.sort([0.1] * 7 + [0.05] * 2 + [0.1 / 3] * 6))
    assert np.allclose(
        build_mesh(1.0, 10, refine=windows[::-1]).nodes, build_mesh(1.0, 10, refine=windows).nodes
    )


def _case(**kw):
    raw = {
        "name": "plumbing",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "corotational": True,
            "relaxation": {"law": "hybrid", "lambda1": 5.0, "T0": 0.1},
            "meso": {"r_m": 1.0, "D": 0.5},
            "density": {
                "profile": {"type": "step", "y0": 0.37, "left": 1.0, "right": 0.5},
                "K": {"slope": 1.0},
            },
        },
        "gap": {"L": 1.0, "elements": 8, "order": 2},
        "drive": {"control": "rate", "value": 1.0},
        "initial": {"T_m": 0.3, "perturbation": {"amplitude": 0.01, "seed": 3}},
        "time": {"t_end": 2.0, "rtol": 1e-8, "atol": 1e-11},
        "output": {"times": {"every": 0.5}},
    }
    raw.update(kw)
    return case_from_dict(raw)


def test_layout_is_a_permutation_and_frames_have_all_fields():
    P = build_problem(_case())
    lay = P.layout
    idx = np.concatenate(
        [lay.v, lay.theta, lay.eps, lay.eps_d, *lay.acc.values(), list(lay.glob.values())]
    )
    assert np.array_equal(np.sort(idx), np.arange(lay.n))
    assert np.any(np.isclose(P.mesh.nodes, 0.37))
    rec = Recorder()
    gap.solve(_case(), rec)
    f = rec.frames[-1]
    from tegap.results import GAP_COLUMNS, VTU_FIELDS

    assert set(GAP_COLUMNS) <= set(f.scalars)
    assert set(VTU_FIELDS) <= set(f.point_data)
    assert all(len(f.point_data[k]) == len(f.y_nodes) for k in VTU_FIELDS)
    assert set(f.cell_data) >= {
        "gamma_dot",
        "eps_e",
        "eps_d",
        "sigma",
        "sigma_e",
        "rho2",
        "dissipation",
    }
    np.testing.assert_allclose(np.unique(np.round(f.cell_data["rho2"], 12)), [0.5, 1.0])


def test_restart_continues_the_run():
    case = _case()
    saved = {}

    def checkpoint(t, y, yp, meta):
        assert len(meta["layout"]) == 16
        saved[round(t, 9)] = (t, y, yp)

    full = Recorder()
    f_full = gap.solve(case, full, checkpoint=checkpoint)
    part = Recorder()
    f_part = gap.solve(case, part, restart=saved[1.0])
    assert [fr.t for fr in part.frames] == [1.5, 2.0]
    np.testing.assert_allclose(
        part.frames[-1].point_data["v"], full.frames[-1].point_data["v"], rtol=1e-6, atol=1e-9
    )
    assert abs(f_part.energy["residual"]) < 1e-6 and abs(f_full.energy["residual"]) < 1e-6


def test_static_yield_stops_and_is_recorded():
    case = case_from_dict(
        {
            "name": "yield",
            "material": {
                "K": 1.0,
                "eta": 0.1,
                "elasticity": {"law": "quartic", "K2": 1.0},
                "relaxation": {"law": "constant", "tau": 10.0},
                "meso": {"r_m": 1.0},
            },
            "gap": {"L": 1.0, "elements": 4},
            "drive": {"control": "rate", "value": 2.0},
            "time": {"t_end": 5.0},
            "output": {"times": {"every": 0.5}},
        }
    )
    rec = Recorder()
    final = gap.solve(case, rec)
    sy = final.extra["static_yield"]
    assert sy is not None and 0.5 < sy["t"] < 1.0  # ε ≈ t reaches sqrt(1/3) ≈ 0.58
    assert final.final["t"] == sy["t"] and rec.frames[-1].t == sy["t"]
    # the uniform core's keys: on the yield circle ε² + ε_d² = K1/(3K2) (Eq. (18)), homogeneous γ̇ = V/(2L)
    assert np.hypot(sy["eps_e"], sy["eps_d"]) == pytest.approx(np.sqrt(1 / 3), rel=1e-5)
    assert sy["gamma_dot"] == pytest.approx(1.0, rel=1e-9)
    assert sy["sigma"] == pytest.approx(sy["sigma_e"] + 0.1 * 1.0, rel=1e-9)


def test_energy_bookkeeping_layout_and_error_test():
    """Analytic Newton: one accumulator per term, after the fields, in IDA's error test with the
    energy atol's strain and θ carry across the gap (`energy_atol`, QA 14a HIGH-1); the
    difference-quotient layout keeps one per element in the band and every unknown in the error
    test."""
    from tegap.gap.tolerances import atol_vector, energy_atol

    case = _case()
    P = build_problem(case)
    lay = P.layout
    assert not lay.acc_per_element and all(len(i) == 1 for i in lay.acc.values())
    fields = np.concatenate([lay.v, lay.theta, lay.eps, lay.eps_d])
    assert max(int(i[0]) for i in lay.acc.values()) > fields.max()
    a = atol_vector(P)
    energy = lay.field == "energy"
    assert energy.sum() == len(lay.acc) + len(lay.glob)
    mech, meso = energy_atol(P, float(np.max(P.sq.K)))
    assert a[lay.glob["work"]] == mech and a[lay.acc["dissipated_elastic"]][0] == mech
    assert a[lay.acc["dissipated_meso"]][0] == meso and a[lay.glob["flux_upper"]] == meso
    assert np.all(np.isin(a[energy], [mech, meso])) and np.all(a < 1.0)
    D = build_problem(case, accumulators_last=False)
    assert D.layout.acc_per_element
    assert all(len(i) == P.mesh.n_elements for i in D.layout.acc.values())
    assert np.all(atol_vector(D) < 1.0)
