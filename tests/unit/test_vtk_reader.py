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
