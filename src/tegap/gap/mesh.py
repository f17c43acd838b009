"""The 1D gap mesh [0, L] as an immutable value (MODEL.md §5).

Nodes: uniform or geometrically graded (`grading` = last/first element size), elements inside each
`refine` window split `factor` times (the largest factor where windows overlap), and nodes inserted at material jumps (a nearby node is moved onto
the jump instead when it would leave a sliver). Nodes stay sorted, so `MeshLine(nodes)` numbers elements
left to right (MODEL.md §6: refining a MeshLine appends nodes unsorted).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import skfem

SLIVER = 0.2  # a jump closer than this fraction of the local element size moves the node instead


@dataclass(frozen=True)
class GapMesh:
    """Sorted vertices `nodes` (0 … L) and the scikit-fem mesh built on them."""

    nodes: np.ndarray
    mesh: skfem.MeshLine

    @property
    def L(self) -> float:
        return float(self.nodes[-1])

    @property
    def n_elements(self) -> int:
        return len(self.nodes) - 1

    @property
    def h(self) -> np.ndarray:
        return np.diff(self.nodes)

    @property
    def midpoints(self) -> np.ndarray:
        return 0.5 * (self.nodes[1:] + self.nodes[:-1])


def base_nodes(L: float, elements: int, grading: float = 1.0) -> np.ndarray:
    """`elements` + 1 nodes on [0, L]; element sizes grow geometrically by `grading` overall."""
    if grading == 1.0 or elements == 1:
        return np.linspace(0.0, L, elements + 1)
    r = grading ** (1.0 / (elements - 1))
    sizes = r ** np.arange(elements)
    x = np.concatenate([[0.0], np.cumsum(sizes)])
    return L * x / x[-1]


def refine_nodes(nodes: np.ndarray, windows: Iterable) -> np.ndarray:
    """Split every element whose midpoint lies in [y − width/2, y + width/2] (`width` the window's full
    width, centred on `y`) into `factor` equal pieces; where windows overlap the largest factor wins.
    (QA 16: windows were applied one after another, so an overlap of factors 2 and 3 was split 6 times.)
    The element size jumps at a window's edge by its factor: `gap.grading` grades smoothly."""
    nodes = np.asarray(nodes, dtype=float)
    mid = 0.5 * (nodes[1:] + nodes[:-1])
    factor = np.ones(mid.size, dtype=int)
    for w in windows:
        inside = np.abs(mid - w.y) <= 0.5 * w.width
        factor[inside] = np.maximum(factor[inside], int(w.factor))
    extra = [
        a + (b - a) * np.arange(1, k) / k for a, b, k in zip(nodes[:-1], nodes[1:], factor) if k > 1
    ]
    return np.sort(np.concatenate([nodes, *extra])) if extra else nodes


def insert_jumps(nodes: np.ndarray, positions: Iterable[float]) -> np.ndarray:
    """Put a node at every jump position (0 < y < L): move the nearest node if it is very close."""
    nodes = nodes.copy()
    L = nodes[-1]
    for y in positions:
        if not 0.0 < y < L:
            continue
        i = int(np.argmin(np.abs(nodes - y)))
        h_loc = np.diff(nodes)[min(i, len(nodes) - 2)]
        if abs(nodes[i] - y) <= SLIVER * h_loc and 0 < i < len(nodes) - 1:
            nodes[i] = y
        elif abs(nodes[i] - y) > 1e-12 * L:
            nodes = np.sort(np.append(nodes, y))
    return np.unique(nodes)


def build_mesh(
    L: float,
    elements: int,
    *,
    grading: float = 1.0,
    refine: Iterable = (),
    jumps: Iterable[float] = (),
) -> GapMesh:
    """The gap mesh of a case's `gap:` section plus the material jumps."""
    nodes = base_nodes(L, elements, grading)
    nodes = refine_nodes(nodes, refine)
    nodes = insert_jumps(nodes, jumps)
    if np.any(np.diff(nodes) <= 0):
        raise ValueError("mesh nodes are not strictly increasing")
    return GapMesh(nodes=nodes, mesh=skfem.MeshLine(nodes))
