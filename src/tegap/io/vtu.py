"""Gap profiles as a ParaView time series: `profiles_NNNN.vtu` (meshio) + `profiles.pvd`.

Each gap `Frame` becomes a 1D line mesh: points (y, 0, 0), cells "line" between consecutive nodes
(P2: "line3", with the midpoints), point data on the nodes and cell data per element with the INTERFACE.md names (`VTU_FIELDS`, then any
extra fields of the frame). Both files are written atomically; the .pvd collection is rewritten after
every frame so it always lists exactly the .vtu files that are complete on disk.
"""

from __future__ import annotations

import logging
import os
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np

from tegap.io.atomic import FlushPolicy, atomic_write_text, commit, discard, temp_path
from tegap.results import VTU_FIELDS, Frame, interleave

log = logging.getLogger(__name__)


def _ordered(names: list[str]) -> list[str]:
    known = [n for n in VTU_FIELDS if n in names]
    return known + [n for n in names if n not in VTU_FIELDS]


def frame_mesh(frame: Frame) -> meshio.Mesh:
    """The meshio line mesh of a gap frame (raises ValueError on missing nodes or wrong lengths).

    P1 frames: cells "line" (VTK_LINE) between consecutive vertices. P2 frames (with `mid_nodes`):
    cells "line3" (VTK_QUADRATIC_EDGE: end, end, mid), points in y order — vertices and midpoints
    interleaved — so ParaView draws the quadratic fields and a spreadsheet or pandas reads a sorted
    profile. Cell data: one value per element either way."""
    if frame.y_nodes is None:
        raise ValueError(f"frame at t = {frame.t:g} has no y_nodes (not a gap frame)")
    y = np.asarray(frame.y_nodes, dtype=float).ravel()
    n = y.size
    if n < 2:
        raise ValueError(f"frame at t = {frame.t:g}: need at least 2 nodes, got {n}")
    quadratic = frame.mid_nodes is not None
    if quadratic:
        mid = np.asarray(frame.mid_nodes, dtype=float).ravel()
        y = interleave(y, mid)
        e = 2 * np.arange(n - 1)
        cells = np.column_stack([e, e + 2, e + 1]).astype(np.int64)
    else:
        cells = np.column_stack([np.arange(n - 1), np.arange(1, n)]).astype(np.int64)
    points = np.zeros((y.size, 3))
    points[:, 0] = y
    point_data = {}
    for name in _ordered(list(frame.point_data)):
        a = np.asarray(frame.point_data[name], dtype=float).ravel()
        if a.size != n:
            raise ValueError(f"point field {name!r}: {a.size} values for {n} nodes")
        if quadratic:
            if name not in frame.mid_point_data:
                raise ValueError(f"point field {name!r} has no midpoint values")
            a = interleave(a, np.asarray(frame.mid_point_data[name], dtype=float).ravel())
        point_data[name] = a
    cell_data = {}
    for name in _ordered(list(frame.cell_data)):
        a = np.asarray(frame.cell_data[name], dtype=float).ravel()
        if a.size != n - 1:
            raise ValueError(f"cell field {name!r}: {a.size} values for {n - 1} elements")
        cell_data[name] = [a]
    kind = "line3" if quadratic else "line"
    return meshio.Mesh(points, [(kind, cells)], point_data=point_data, cell_data=cell_data)


def write_vtu(path: str | os.PathLike[str], frame: Frame) -> None:
    """Write one frame as a .vtu file, atomically (meshio writes a temp file, then os.replace)."""
    mesh = frame_mesh(frame)
    tmp = temp_path(path)
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        commit(tmp, path)
    except BaseException:
        discard(tmp)
        raise


def pvd_text(entries: list[tuple[float, str]]) -> str:
    """ParaView collection XML for (time, file name) pairs."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, name in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0", file=name)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def read_pvd(path: str | os.PathLike[str]) -> list[tuple[float, str]]:
    """(time, file name) pairs of a .pvd collection, in file order."""
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep", "nan")), d.get("file", "")) for d in root.iter("DataSet")]


class VtuSeriesWriter:
    """Write gap frames as `<basename>_NNNN.vtu` and keep `<basename>.pvd` listing them.

    With `resume=True` an existing .pvd is read back: its entries are kept, numbering continues, and
    the first new frame drops entries at or after its time (their .vtu files are overwritten or left
    unreferenced).
    """

    def __init__(
        self, out_dir: str | os.PathLike[str], basename: str = "profiles", *, resume: bool = False
    ) -> None:
        self.out_dir = Path(out_dir)
        self.basename = basename
        self.entries: list[tuple[float, str]] = []
        self._trim_on_next = False
        self._policy = FlushPolicy()  # the .pvd grows by one line per frame: see FlushPolicy
        self._pending = False
        self.out_dir.mkdir(parents=True, exist_ok=True)
        if resume and self.pvd_path.exists():
            self.entries = [
                (t, f) for t, f in read_pvd(self.pvd_path) if (self.out_dir / f).exists()
            ]
            self._trim_on_next = True

    @property
    def pvd_path(self) -> Path:
        return self.out_dir / f"{self.basename}.pvd"

    def _name(self, index: int) -> str:
        return f"{self.basename}_{index:04d}.vtu"

    def write(self, frame: Frame) -> Path:
        """Write the frame's .vtu and (see `flush`) the .pvd; returns the .vtu path."""
        if self._trim_on_next:
            self.entries = [(t, f) for t, f in self.entries if t < frame.t]
            self._trim_on_next = False
        used = {f for _, f in self.entries}
        index = len(self.entries)
        while self._name(index) in used:
            index += 1
        name = self._name(index)
        path = self.out_dir / name
        write_vtu(path, frame)
        self.entries.append((float(frame.t), name))
        self._pending = True
        if self._policy.due():
            self.flush()
        log.debug("wrote %s (t = %g)", path, frame.t)
        return path

    def flush(self) -> None:
        """Rewrite the .pvd if frames were added since it was last written."""
        if self._pending:
            started = time.monotonic()
            atomic_write_text(self.pvd_path, pvd_text(self.entries))
            self._pending = False
            self._policy.flushed(started)

    # Observer-style alias
    frame = write


def read_vtu_frame(path: str | os.PathLike[str], t: float) -> Frame:
    """Read a .vtu written by `write_vtu` back into a Frame (scalars empty; P2: vertices and
    midpoints apart again)."""
    mesh = meshio.read(path, file_format="vtu")
    point_data = {k: np.asarray(v, dtype=float) for k, v in mesh.point_data.items()}
    cell_data = {k: np.asarray(v[0], dtype=float) for k, v in mesh.cell_data.items()}
    y = np.asarray(mesh.points[:, 0], dtype=float)
    block = mesh.cells[0] if mesh.cells else None
    if block is None or block.type != "line3":
        return Frame(t=float(t), scalars={}, y_nodes=y, point_data=point_data, cell_data=cell_data)
    conn = np.asarray(block.data)
    vert = np.append(conn[:, 0], conn[-1, 1])
    mids = conn[:, 2]
    return Frame(
        t=float(t),
        scalars={},
        y_nodes=y[vert],
        point_data={k: a[vert] for k, a in point_data.items()},
        cell_data=cell_data,
        mid_nodes=y[mids],
        mid_point_data={k: a[mids] for k, a in point_data.items()},
    )
