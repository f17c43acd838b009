"""Frames (tegap.results.Frame) of the gap solver: history scalars and profiles on the vertices.

Point data on the vertices for every VTU_FIELDS name: v and θ are nodal (θ averaged as the DG fields
where it is discontinuous, `gap.theta_space`, D = 0); the DG fields and the
pointwise derived ones (γ̇, ε, ε_d, σ = σ^e + ηγ̇, σ^e, ρ₂, dissipation) are evaluated at the element
end points and averaged over the (one or two) elements meeting at a vertex. Cell data: element means of
every field (v, θ, T_m included). P2 adds the same point fields at the element midpoints (the
mid-element dofs of v and θ, the DG fields there: continuous inside an element, no averaging).
`dissipation` is the mechanical dissipation density 2ηγ̇² + (2/τ)(σ^eε + σ^e_11ε_d) (MODEL.md §2.7).
band_width: total length of the elements whose mean |γ̇| ≥ threshold × max (half maximum by default).
"""

from __future__ import annotations

import numpy as np

from tegap.gap import density
from tegap.gap.problem import GapProblem, no_flow_rate
from tegap.gap.residual import Residual, point_fields
from tegap.results import GAP_COLUMNS, Frame

EXTRA_COLUMNS = (
    "gamma_dot_max",
    "sigma_mean",
    "E_kin",
    "E_el",
    "E_m",
    "work_in",
)
COLUMNS = GAP_COLUMNS + EXTRA_COLUMNS
DENSITY_COLUMNS = ("mass_rho2", "E_rho")


def columns_for(P: GapProblem) -> tuple[str, ...]:
    """History columns of a problem: a mobile ρ₂ adds its mass ∫ρ₂dy and energy E_ρ."""
    return COLUMNS + DENSITY_COLUMNS if P.mobile else COLUMNS


def _pointwise(P: GapProblem, ps, sc, y: np.ndarray) -> dict:
    f = point_fields(P, ps, sc, y)
    m = P.model
    gd = f["gd"]
    sig_e = f["st"]["sig"]
    diss = m.dissipation(f["e"], f["ed"], f["th"], gd, sc.K, sc.lam)
    return {
        "gamma_dot": gd,
        "eps_e": f["e"],
        "eps_d": f["ed"],
        "sigma_e": sig_e,
        "sigma": sig_e + m.eta * gd,
        "rho2": np.broadcast_to(sc.rho2, gd.shape),
        "dissipation": diss["viscous"] + diss["elastic"],
        "T_m_q": np.sqrt(np.maximum(f["th"], 0.0)),
    }


def band_width(P: GapProblem, gd_cell: np.ndarray, threshold: float) -> float:
    """Length of the region where the element-mean |γ̇| ≥ threshold · max|γ̇|; 0 at rest, i.e. when
    max|γ̇| is round-off of the drive's rate scale (QA 7c: a creep below yield, max|γ̇| = 1.9e-14
    against Σ/η = 2, had a 'band' of the elements where that noise peaked)."""
    a = np.abs(gd_cell)
    top = a.max() if a.size else 0.0
    if top <= no_flow_rate(P):
        return 0.0
    return float(np.sum(P.mesh.h[a >= threshold * top]))


def make_frame(P: GapProblem, R: Residual, t: float, y: np.ndarray, yp: np.ndarray) -> Frame:
    """The frame at time t from the IDA state (y, ẏ)."""
    lay = P.layout
    _, wall = R.evaluate(t, y, yp)
    ends = _pointwise(P, P.ends, P.scales(P.ends, y), y)
    quad = _pointwise(P, P.quad, P.scales(P.quad, y), y)
    if P.mobile:
        fq = point_fields(P, P.quad, P.scales(P.quad, y), y)
        ends["mu2"] = density.mu_at_ends(P, y, fq)
        quad["mu2"] = P.dens.Eq @ density.chemical_potential(P, y, fq)[0]
    ne = P.mesh.n_elements
    h = P.mesh.h
    L = P.L

    names = ("gamma_dot", "eps_e", "eps_d", "sigma", "sigma_e", "rho2", "dissipation")
    if P.mobile:
        names = names + ("mu2",)
    cell = {}
    for name in names:
        cell[name] = P.quad.per_element(quad[name]) / h
    # the nodal fields' element means too, so every VTU_FIELDS name is point and cell data
    cell["v"] = P.quad.per_element(P.quad.V @ y) / h
    th_q = P.quad.T @ y
    cell["theta"] = P.quad.per_element(th_q) / h
    cell["T_m"] = P.quad.per_element(quad["T_m_q"]) / h
    nv = ne + 1
    count = np.zeros(nv)
    count[:-1] += 1
    count[1:] += 1

    def vertex_mean(at_ends) -> np.ndarray:  # element-end values → the mean at each vertex
        val = np.asarray(at_ends).reshape(ne, 2)
        acc = np.zeros(nv)
        acc[:-1] += val[:, 0]
        acc[1:] += val[:, 1]
        return acc / count

    point = {name: vertex_mean(ends[name]) for name in names}
    point["v"] = y[lay.v_nodes].copy()
    if lay.theta_dg:  # a local θ (D = 0) in ε's DG space: averaged at the vertices, as ε
        point["theta"] = vertex_mean(P.ends.T @ y)
    else:
        point["theta"] = y[lay.theta_nodes].copy()
    point["T_m"] = np.sqrt(np.maximum(point["theta"], 0.0))

    mid_nodes, mid = None, {}
    if P.mids is not None:
        mid_nodes, mid = _midpoints(P, y, names)

    bud = R.budget(y)
    V = float(y[lay.v_upper])
    threshold = 0.5
    bw = P.case.analysis.band_width
    if bw is not None:
        threshold = bw.threshold
    scalars = {
        "t": float(t),
        "wall_velocity": V,
        "wall_stress": wall["sigma_L"],
        "apparent_rate": V / L,
        "eps_e_mean": float(np.sum(P.quad.w * quad["eps_e"]) / L),
        "T_m_mean": float(np.sum(P.quad.w * quad["T_m_q"]) / L),
        "band_width": band_width(P, cell["gamma_dot"], threshold),
        "energy_residual": bud["residual"],
        "gamma_dot_max": float(np.max(np.abs(cell["gamma_dot"]))),
        "sigma_mean": float(np.sum(P.quad.w * quad["sigma"]) / L),
        "E_kin": bud["E_kin"],
        "E_el": bud["E_el"],
        "E_m": bud["E_m"],
        "work_in": bud["work_in"],
    }
    if P.mobile:
        scalars["mass_rho2"] = density.mass(P, y)
        scalars["E_rho"] = bud["E_rho"]
    return Frame(
        t=float(t),
        scalars=scalars,
        y_nodes=P.mesh.nodes.copy(),
        point_data=point,
        cell_data=cell,
        mid_nodes=mid_nodes,
        mid_point_data=mid,
    )


def _midpoints(P: GapProblem, y: np.ndarray, names: tuple[str, ...]) -> tuple[np.ndarray, dict]:
    """(midpoint coordinates, point fields there) of a P2 problem."""
    ps = P.mids
    vals = _pointwise(P, ps, P.scales(ps, y), y)
    if P.mobile:
        fq = point_fields(P, P.quad, P.scales(P.quad, y), y)
        ends_mu = density.mu_at_ends(P, y, fq).reshape(ps.ne, 2)
        vals["mu2"] = ends_mu.mean(axis=1)  # μ₂ ∈ DG P1 at P2: linear in the element
    out = {name: np.asarray(vals[name], dtype=float).copy() for name in names}
    out["v"] = ps.V @ y
    out["theta"] = ps.T @ y
    out["T_m"] = np.sqrt(np.maximum(out["theta"], 0.0))
    return ps.y.copy(), out
