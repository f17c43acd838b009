"""VTU/PVD series: meshio reads the files back, the XML follows VTK's UnstructuredGrid layout, the
.pvd lists every file with its time."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from tegap.io.vtu import VtuSeriesWriter, read_pvd, read_vtu_frame, write_vtu
from tegap.results import VTU_FIELDS, Frame

CELL_FIELDS = ("gamma_dot", "eps_e", "eps_d", "sigma", "sigma_e", "rho2", "dissipation")


def gap_frame(t: float, rng: np.random.Generator, n: int = 9) -> Frame:
    y = np.linspace(0.0, 2.0, n) ** 1.5
    pd = {name: rng.standard_normal(n) for name in VTU_FIELDS}
    cd = {name: rng.standard_normal(n - 1) for name in CELL_FIELDS}
    return Frame(t=t, scalars={"wall_stress": 1.0}, y_nodes=y, point_data=pd, cell_data=cd)


def test_vtu_reads_back_with_meshio(tmp_path, rng):
    f = gap_frame(0.5, rng)
    p = tmp_path / "one.vtu"
    write_vtu(p, f)
    m = meshio.read(p)
    np.testing.assert_array_equal(m.points[:, 0], f.y_nodes)
    assert np.all(m.points[:, 1:] == 0)
    assert m.cells[0].type == "line"
    np.testing.assert_array_equal(m.cells[0].data, np.column_stack([np.arange(8), np.arange(1, 9)]))
    assert list(m.point_data) == list(VTU_FIELDS)
    for k in VTU_FIELDS:
        np.testing.assert_array_equal(m.point_data[k], f.point_data[k])
    for k in CELL_FIELDS:
        np.testing.assert_array_equal(m.cell_data[k][0], f.cell_data[k])
    back = read_vtu_frame(p, 0.5)
    np.testing.assert_array_equal(back.point_data["T_m"], f.point_data["T_m"])
    assert [q.name for q in tmp_path.iterdir()] == ["one.vtu"]


def test_vtu_xml_structure(tmp_path, rng):
    f = gap_frame(0.0, rng, n=5)
    p = tmp_path / "x.vtu"
    write_vtu(p, f)
    root = ET.parse(p).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "UnstructuredGrid"
    piece = root.find("UnstructuredGrid/Piece")
    assert piece is not None
    assert piece.get("NumberOfPoints") == "5" and piece.get("NumberOfCells") == "4"
    assert piece.find("Points/DataArray").get("NumberOfComponents") == "3"
    cells = {a.get("Name") for a in piece.find("Cells").findall("DataArray")}
    assert {"connectivity", "offsets", "types"} <= cells
    pnames = [a.get("Name") for a in piece.find("PointData").findall("DataArray")]
    cnames = [a.get("Name") for a in piece.find("CellData").findall("DataArray")]
    assert pnames == list(VTU_FIELDS)
    assert set(cnames) == set(CELL_FIELDS)


def test_wrong_lengths_rejected(tmp_path, rng):
    f = gap_frame(0.0, rng)
    bad = Frame(t=0.0, scalars={}, y_nodes=f.y_nodes, point_data={"v": np.zeros(3)})
    with pytest.raises(ValueError, match="'v'"):
        write_vtu(tmp_path / "a.vtu", bad)
    bad = Frame(t=0.0, scalars={}, y_nodes=f.y_nodes, cell_data={"sigma": f.y_nodes})
    with pytest.raises(ValueError, match="sigma"):
        write_vtu(tmp_path / "a.vtu", bad)
    with pytest.raises(ValueError):
        write_vtu(tmp_path / "a.vtu", Frame(t=0.0, scalars={}))
    assert list(tmp_path.iterdir()) == []


def test_series_and_pvd(tmp_path, rng):
    w = VtuSeriesWriter(tmp_path)
    times = [0.0, 0.1, 1 / 3, 2.0]
    for t in times:
        w.write(gap_frame(t, rng))
        # after each frame the .pvd lists exactly the files written so far
        assert [e[0] for e in read_pvd(tmp_path / "profiles.pvd")] == times[: len(w.entries)]
    root = ET.parse(tmp_path / "profiles.pvd").getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    ds = root.findall("Collection/DataSet")
    assert [d.get("file") for d in ds] == [f"profiles_{i:04d}.vtu" for i in range(4)]
    assert [float(d.get("timestep")) for d in ds] == times  # full precision
    for d in ds:
        assert meshio.read(tmp_path / d.get("file")).points.shape == (9, 3)


def test_series_resume(tmp_path, rng):
    w = VtuSeriesWriter(tmp_path)
    for t in (0.0, 1.0, 2.0):
        w.write(gap_frame(t, rng))
    w2 = VtuSeriesWriter(tmp_path, resume=True)
    w2.write(gap_frame(1.0, rng))
    w2.write(gap_frame(3.0, rng))
    entries = read_pvd(tmp_path / "profiles.pvd")
    assert [t for t, _ in entries] == [0.0, 1.0, 3.0]
    assert len({f for _, f in entries}) == 3
    for _, f in entries:
        assert (tmp_path / f).exists()


def test_p2_frame_round_trip(tmp_path, rng):
    """A frame with midpoints is written as line3 cells on interleaved points and read back apart."""
    f = gap_frame(1.0, rng, n=6)
    mid = 0.5 * (f.y_nodes[:-1] + f.y_nodes[1:])
    f = Frame(
        t=f.t,
        scalars=f.scalars,
        y_nodes=f.y_nodes,
        point_data=f.point_data,
        cell_data=f.cell_data,
        mid_nodes=mid,
        mid_point_data={k: rng.standard_normal(5) for k in VTU_FIELDS},
    )
    p = tmp_path / "p2.vtu"
    write_vtu(p, f)
    m = meshio.read(p)
    assert m.cells[0].type == "line3" and len(m.points) == 11
    np.testing.assert_array_equal(m.points[0::2, 0], f.y_nodes)
    np.testing.assert_array_equal(m.points[1::2, 0], mid)
    np.testing.assert_array_equal(m.point_data["sigma"][1::2], f.mid_point_data["sigma"])
    back = read_vtu_frame(p, 1.0)
    np.testing.assert_array_equal(back.y_nodes, f.y_nodes)
    np.testing.assert_array_equal(back.mid_nodes, mid)
    for k in VTU_FIELDS:
        np.testing.assert_array_equal(back.point_data[k], f.point_data[k])
        np.testing.assert_array_equal(back.mid_point_data[k], f.mid_point_data[k])
    y, a = back.profile("v")
    assert np.all(np.diff(y) > 0) and a.size == 11


def test_p2_frame_without_midpoint_values_is_rejected(tmp_path, rng):
    f = gap_frame(1.0, rng, n=4)
    f = Frame(
        t=f.t,
        scalars={},
        y_nodes=f.y_nodes,
        point_data=f.point_data,
        mid_nodes=0.5 * (f.y_nodes[:-1] + f.y_nodes[1:]),
        mid_point_data={"v": np.zeros(3)},
    )
    with pytest.raises(ValueError, match="no midpoint values"):
        write_vtu(tmp_path / "bad.vtu", f)
    assert not list(tmp_path.iterdir())
