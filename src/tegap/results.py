"""Results as immutable values, passed from solvers to observers (writers, plots, analysis).

A solver calls `observer.start(meta)`, then `observer.frame(f)` at every output time, and returns a
`Final`; the driver (`tegap.run`) adds the analyses and calls `observer.finish(final)`, or
`observer.fail(failure)` when the solver raised after the frames it got through.
Nothing here imports a solver, meshio or matplotlib.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

# Uniform runs: one row per output time (INTERFACE.md history.csv columns first, then extras).
UNIFORM_COLUMNS = ("t", "gamma_dot", "sigma", "eps_e", "eps_d", "T_m")
UNIFORM_EXTRA = ("theta", "sigma_e", "N1", "gamma", "energy_residual")
# Gap runs.
GAP_COLUMNS = (
    "t",
    "wall_velocity",
    "wall_stress",
    "apparent_rate",
    "eps_e_mean",
    "T_m_mean",
    "band_width",
    "energy_residual",
)
# summary.json sections whose numbers become sweep.csv columns `section.key` (theta_min: the lowest θ
# of all steps, with when and where; theta_first_negative on a failed point; beyond_yield of a quartic
# flow curve). Every other column of sweep.csv but index/folder/status/reason is a swept key path.
SWEEP_RESULT_SECTIONS = (
    "final",
    "analysis",
    "energy",
    "stats",
    "theta_min",
    "theta_first_negative",
    "static_yield",
    "beyond_yield",
)
# VTU field names (INTERFACE.md): each is point data (vertices) and cell data (element means).
VTU_FIELDS = (
    "v",
    "gamma_dot",
    "eps_e",
    "eps_d",
    "T_m",
    "theta",
    "sigma",
    "sigma_e",
    "rho2",
    "dissipation",
)


@dataclass(frozen=True)
class Frame:
    """The state at one output time.

    `scalars`: the history row (uniform: UNIFORM_COLUMNS + extras; gap: GAP_COLUMNS + extras).
    Gap runs also carry `y_nodes` (mesh vertices, increasing), `point_data` (name → array on y_nodes,
    every VTU_FIELDS name) and `cell_data` (name → array per element: the DG fields gamma_dot, eps_e,
    eps_d, sigma, sigma_e, rho2, dissipation as element means).
    P2 runs add `mid_nodes` (the element midpoints, increasing) and `mid_point_data` (the same names
    there: v and θ are the mid-element dofs, the DG fields their value at the midpoint); analyses read
    the vertices, the VTU files and the profile plots both (`profile`).
    """

    t: float
    scalars: dict[str, float]
    y_nodes: np.ndarray | None = None
    point_data: dict[str, np.ndarray] = field(default_factory=dict)
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)
    mid_nodes: np.ndarray | None = None
    mid_point_data: dict[str, np.ndarray] = field(default_factory=dict)

    def profile(self, name: str) -> tuple[np.ndarray, np.ndarray] | None:
        """(y, values) of a point field on every node written, vertices and midpoints interleaved in
        y order; None if the frame has no such field."""
        a = self.point_data.get(name)
        if a is None or self.y_nodes is None:
            return None
        y = np.asarray(self.y_nodes, dtype=float)
        a = np.asarray(a, dtype=float)
        m = self.mid_point_data.get(name)
        if self.mid_nodes is None or m is None:
            return y, a
        return interleave(y, np.asarray(self.mid_nodes, float)), interleave(a, np.asarray(m, float))


def interleave(vertex: np.ndarray, mid: np.ndarray) -> np.ndarray:
    """[x₀, m₀, x₁, m₁, …, x_n]: vertex values (n + 1) with the n mid-element values between them."""
    if vertex.size != mid.size + 1:
        raise ValueError(
            f"{vertex.size} vertex values need {vertex.size - 1} midpoints, got {mid.size}"
        )
    out = np.empty(vertex.size + mid.size)
    out[0::2] = vertex
    out[1::2] = mid
    return out


@dataclass(frozen=True)
class RunMeta:
    """What observers need before the first frame."""

    case: Any  # tegap.config.Case
    solver: str  # "uniform" | "gap" | "flow_curve"
    columns: tuple[str, ...]


@dataclass(frozen=True)
class Final:
    """After the last frame: summary pieces the solver knows (INTERFACE.md summary.json)."""

    final: dict[str, float]
    energy: dict[str, float]
    stats: dict[str, float]
    extra: dict[str, Any] = field(default_factory=dict)


class Observer(Protocol):
    def start(self, meta: RunMeta) -> None: ...
    def frame(self, frame: Frame) -> None: ...
    def finish(self, final: Final) -> None: ...
    def fail(self, failure: Exception) -> None: ...


class Recorder:
    """An observer that keeps every frame in memory (tests, analysis, plots)."""

    def __init__(self) -> None:
        self.meta: RunMeta | None = None
        self.frames: list[Frame] = []
        self.final: Final | None = None
        self.failure: Exception | None = None

    def start(self, meta: RunMeta) -> None:
        self.meta = meta

    def frame(self, frame: Frame) -> None:
        self.frames.append(frame)

    def finish(self, final: Final) -> None:
        self.final = final

    def fail(self, failure: Exception) -> None:
        self.failure = failure

    def column(self, name: str) -> np.ndarray:
        return np.array([f.scalars[name] for f in self.frames])


class Fanout:
    """Send every event to several observers, in order."""

    def __init__(self, *observers: Observer) -> None:
        self.observers = observers

    def start(self, meta: RunMeta) -> None:
        for o in self.observers:
            o.start(meta)

    def frame(self, frame: Frame) -> None:
        for o in self.observers:
            o.frame(frame)

    def finish(self, final: Final) -> None:
        for o in self.observers:
            o.finish(final)

    def fail(self, failure: Exception) -> None:
        for o in self.observers:
            o.fail(failure)
