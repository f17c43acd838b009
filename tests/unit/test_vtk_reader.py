"""The VTU series of a real gap run opens with VTK's own XML reader (what ParaView uses) and with meshio,
with the INTERFACE.md field names, the same values, and a .pvd that lists every file with its time."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader  # vtk is in the test extra

from tegap.config import case_from_dict
from tegap.results import VTU_FIELDS
from tegap.run import run_case

CASE = {
    "name": "vtk-check",
    "material": {
        "K": 1.0,
        "eta": 0.02,
        "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
        "meso": {"r_m": 1.0, "D": 1.0},
    },
    "gap": {"L": 10.0, "elements": 12},
    "drive": {"control": "rate", "value": 4.0},
    "initial": {"T_m": {"type": "tanh", "y0": 8.0, "left": 0.0, "right": 0.5, "width": 1.0}},
    "time": {"t_end": 2.0, "rtol": 1e-6, "atol": 1e-9},
    "output": {"times": {"count": 4}, "plots": False},
}


def test_vtu_series_reads_with_vtk_and_meshio(tmp_path):
    run_case(case_from_dict(CASE), tmp_path, quiet=True)
    pvd = ET.parse(tmp_path / "profiles.pvd").getroot()
    sets = list(pvd.iter("DataSet"))
    assert [float(s.get("timestep")) for s in sets] == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0])
    for ds in sets:
        path = tmp_path / ds.get("file")
        reader = vtkXMLUnstructuredGridReader()
        reader.SetFileName(str(path))
        reader.Update()
        grid = reader.GetOutput()
        assert grid.GetNumberOfPoints() == 13 and grid.GetNumberOfCells() == 12
        pd = grid.GetPointData()
        names = {pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())}
        assert set(VTU_FIELDS) <= names
        mesh = meshio.read(path)
        np.testing.assert_allclose(
            vtk_to_numpy(grid.GetPoints().GetData())[:, 0], mesh.points[:, 0]
        )
        for name in VTU_FIELDS:
            np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray(name)), mesh.point_data[name])
        cd = grid.GetCellData()
        cell_names = {cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays())}
        assert {"gamma_dot", "eps_e", "sigma"} <= cell_names
    # the wall velocity of the last file is the drive
    last = meshio.read(tmp_path / sets[-1].get("file"))
    assert last.point_data["v"][np.argmax(last.points[:, 0])] == pytest.approx(4.0)


def test_p2_series_writes_quadratic_edges_with_the_midpoints(tmp_path):
    """P2: VTK_QUADRATIC_EDGE cells (end, end, mid) on points in y order; the midpoint values are the
    P2 solution's: ½v′ of the element's quadratic v at its midpoint is (v_R − v_L)/(2h), Simpson's rule
    on the nodal θ is the element mean θ (3-point Gauss, exact for a quadratic), σ = σ_e + ηγ̇."""
    case = {**CASE, "name": "vtk-p2", "gap": {"L": 10.0, "elements": 12, "order": 2}}
    run_case(case_from_dict(case), tmp_path, quiet=True)
    sets = list(ET.parse(tmp_path / "profiles.pvd").getroot().iter("DataSet"))
    path = tmp_path / sets[-1].get("file")
    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() == 25 and grid.GetNumberOfCells() == 12
    assert {grid.GetCellType(i) for i in range(12)} == {21}  # VTK_QUADRATIC_EDGE
    m = meshio.read(path)
    y = m.points[:, 0]
    assert np.all(np.diff(y) > 0)
    conn = m.cells[0].data
    np.testing.assert_array_equal(conn[:, 2], 2 * np.arange(12) + 1)
    yl, yr, ym = (y[conn[:, k]] for k in range(3))
    np.testing.assert_allclose(ym, 0.5 * (yl + yr), rtol=0, atol=1e-12)
    h = yr - yl
    pd = m.point_data
    v, th = pd["v"], pd["theta"]
    gd = pd["gamma_dot"][conn[:, 2]]
    np.testing.assert_allclose(gd, (v[conn[:, 1]] - v[conn[:, 0]]) / (2 * h), rtol=1e-9, atol=1e-12)
    simpson = (th[conn[:, 0]] + 4 * th[conn[:, 2]] + th[conn[:, 1]]) / 6
    np.testing.assert_allclose(simpson, m.cell_data["theta"][0], rtol=1e-9, atol=1e-14)
    eta = CASE["material"]["eta"]
    np.testing.assert_allclose(pd["sigma"], pd["sigma_e"] + eta * pd["gamma_dot"], rtol=1e-12)
    np.testing.assert_allclose(pd["T_m"], np.sqrt(np.maximum(th, 0)), rtol=1e-12)
    # the P2 profile is not the P1 one: the midpoints carry information the vertices do not
    assert np.max(np.abs(th[conn[:, 2]] - 0.5 * (th[conn[:, 0]] + th[conn[:, 1]]))) > 1e-6
