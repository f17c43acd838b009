"""Function spaces, the global DOF layout and the quadrature-point evaluation operators.

Spaces (MODEL.md §5): v, θ continuous P_k (k = `order`); ε, ε_d discontinuous P_{k−1} (P0 for k = 1),
the space of γ̇ = ½v′, so the local strain ODEs (Eq. (12)) stay element-local and ε may jump at a
material interface without ringing. Element-local energy accumulators (one unknown per element and
budget term) sit in the element's block; wall terms (work, wall heat flux) sit next to their wall.

DOF order: every unknown gets a key (position, rank) — vertex dofs at the vertex, element-owned dofs
(DG strain, P2 mid-point v/θ, accumulators) at the element midpoint — and the global vector is sorted
by key. The Jacobian is then banded with a half-bandwidth of about one element block (MODEL.md §6: P2
mid-point dofs come after all vertices in scikit-fem's own numbering).

Evaluation operators: sparse matrices E (points × unknowns) with `E @ y` = a field at the points of a
quadrature, and their weighted transposes `Eᵀ diag(w)` that turn point values into the load vector
∫ f ψ. They are assembled once; the residual only does sparse mat-vecs and pointwise numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import skfem

from tegap.gap.mesh import GapMesh

# rank of each unknown inside its key position (vertex: v, θ; element: ε, ε_d, v_mid, θ_mid, acc…)
_RANK = {"v": 0, "theta": 1, "eps": 2, "eps_d": 3, "v_mid": 4, "theta_mid": 5, "acc": 6}
# cumulative mass Q of a mobile ρ₂ (tegap.gap.density): after everything else at its position
_RANK_Q = {"Q": 100, "Q_mid": 101}
GLOBAL_LOWER = ("flux_lower",)
GLOBAL_UPPER = ("flux_upper", "work", "work_abs", "E0")


def elements_for(order: int) -> tuple[skfem.Element, skfem.Element]:
    """(continuous P_k for v and θ, discontinuous P_{k−1} for ε, ε_d)."""
    if order == 1:
        return skfem.ElementLineP1(), skfem.ElementLineP0()
    if order == 2:
        return skfem.ElementLineP2(), skfem.ElementDG(skfem.ElementLineP1())
    raise ValueError(f"order must be 1 or 2, got {order}")


def lobatto(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodal (Gauss–Lobatto) quadrature on the reference element [0, 1]: trapezoid (P1), Simpson (P2).

    The P2 θ equation uses it for its mass and reaction terms: the mass is then diagonal (lumped) and
    the reaction −r_m h(θ)(θ − f²γ̇²) acts at the θ dofs, which keeps θ ≥ 0 where a consistent P2 mass
    let θ dip below zero (−5e-8 near a shear-wave front); a local θ at P2 (D = 0) is DG P2 on the same
    points (`GapProblem.tbasis`). P1 keeps the consistent mass and Gauss points
    where the healing length is resolved (lumping it cost 4–5x more Jacobian evaluations on the S1
    band) and lumps otherwise (`tegap.gap.problem.lumped_theta_p1`; D = 0 took θ to −4e-3 at a band
    edge).
    """
    if order == 1:
        return np.array([[0.0, 1.0]]), np.array([0.5, 0.5])
    return np.array([[0.0, 0.5, 1.0]]), np.array([1.0, 4.0, 1.0]) / 6.0


def intorder_for(order: int) -> int:
    """Gauss order of the main quadrature: 2 points for P1, 3 for P2 (exact for the mass matrices)."""
    return 2 * order + 1


@dataclass(frozen=True)
class Layout:
    """Where each unknown lives in the global vector y.

    `v`, `theta`: global index of each scikit-fem dof of the P_k basis (skfem order);
    `eps`, `eps_d`: the same for the DG basis (`eps_d` empty in small strain);
    `acc[name]`: the energy accumulator of term `name` — one per element (`acc_per_element`) or one
    for the whole gap; `glob[name]`: wall/global scalars;
    `pos`, `field`: position in the gap and field name of every unknown (error messages);
    `v_nodes`, `theta_nodes`: global indices of v and θ at the mesh vertices, in y order.
    """

    n: int
    v: np.ndarray
    theta: np.ndarray
    eps: np.ndarray
    eps_d: np.ndarray
    acc: dict[str, np.ndarray]
    glob: dict[str, int]
    pos: np.ndarray
    field: np.ndarray
    v_nodes: np.ndarray
    theta_nodes: np.ndarray
    Q: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    Q_nodes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    acc_per_element: bool = True
    theta_dg: bool = (
        False  # θ in the DG space of ε (local θ, D = 0): no vertex dofs, theta_nodes empty
    )

    @property
    def v_lower(self) -> int:
        return int(self.v_nodes[0])

    @property
    def v_upper(self) -> int:
        return int(self.v_nodes[-1])


def build_layout(
    gmesh: GapMesh,
    cbasis: skfem.CellBasis,
    dbasis: skfem.CellBasis,
    corotational: bool,
    acc_names: tuple[str, ...],
    mobile: bool = False,
    accumulators_last: bool = False,
    theta_dg: bool = False,
    theta_basis: skfem.CellBasis | None = None,
) -> Layout:
    """Assign global indices by sorting every unknown by (position, rank).

    `mobile`: add the cumulative mass Q ∈ P_k of a mobile ρ₂ (`tegap.gap.density`), ranked after the
    other unknowns at each position (a frozen-ρ₂ layout is unchanged).
    `accumulators_last`: one energy accumulator per term (the gap integral), placed with the wall
    scalars after all field unknowns, instead of one per element and term in its element's block.
    The analytic Newton (`tegap.gap.newton`) substitutes them rather than factoring them, so they
    need not sit in the band, and the factored block is then one contiguous slice; the banded
    difference quotients (a mobile ρ₂) need each element's accumulators inside the band.
    Measured (10⁵ P1 elements, banding transient): the per-element accumulators were 2/5 of IDA's
    unknowns, and IDA's vector operations over them cost more than the whole Newton solve's dgbtrs."""
    nodes = gmesh.nodes
    mid = gmesh.midpoints
    L = gmesh.L
    ne = gmesh.n_elements
    keys_pos: list[np.ndarray] = []
    keys_rank: list[np.ndarray] = []
    tags: list[tuple[str, int]] = []  # (name, count) in the order they are appended

    # continuous dofs: vertex dofs are 0..nv-1 in skfem, P2 mid-point dofs follow (one per element)
    nc = cbasis.N
    nv = len(nodes)
    cpos = np.empty(nc)
    cpos[:nv] = nodes
    crank_v = np.full(nc, _RANK["v"])
    crank_t = np.full(nc, _RANK["theta"])
    if nc > nv:
        # mid-point dof of element e: the third local dof
        emid = cbasis.element_dofs[2]
        cpos[emid] = mid
        crank_v[emid] = _RANK["v_mid"]
        crank_t[emid] = _RANK["theta_mid"]
    for name, rank in (("v", crank_v),) + (() if theta_dg else (("theta", crank_t),)):
        keys_pos.append(cpos)
        keys_rank.append(rank)
        tags.append((name, nc))
    if mobile:
        crank_q = np.full(nc, _RANK_Q["Q"])
        if nc > nv:
            crank_q[cbasis.element_dofs[2]] = _RANK_Q["Q_mid"]
        keys_pos.append(cpos)
        keys_rank.append(crank_q)
        tags.append(("Q", nc))

    # DG dofs: owned by their element
    nd = dbasis.N
    downer = np.empty(nd, dtype=int)
    for i in range(dbasis.element_dofs.shape[0]):
        downer[dbasis.element_dofs[i]] = np.arange(ne)
    dpos = mid[downer]
    dnames = ["eps", "eps_d"] if corotational else ["eps"]
    if theta_dg:  # a DG θ (ε's dofs, or `theta_basis`'s), ranked before ε's, in its element
        tb = dbasis if theta_basis is None else theta_basis
        towner = np.empty(tb.N, dtype=int)
        for i in range(tb.element_dofs.shape[0]):
            towner[tb.element_dofs[i]] = np.arange(ne)
        keys_pos.append(mid[towner])
        keys_rank.append(np.full(tb.N, _RANK["theta"]))
        tags.append(("theta", tb.N))
    for name in dnames:
        keys_pos.append(dpos)
        keys_rank.append(np.full(nd, _RANK[name]))
        tags.append((name, nd))

    end = L * (1 + 1e-12) + 1.0  # after every field unknown
    for k, name in enumerate(acc_names):
        if accumulators_last:
            keys_pos.append(np.array([end]))
            keys_rank.append(np.array([10 + k]))
            tags.append(("acc:" + name, 1))
        else:
            keys_pos.append(mid)
            keys_rank.append(np.full(ne, _RANK["acc"] + k))
            tags.append(("acc:" + name, ne))

    for k, name in enumerate(GLOBAL_LOWER):
        keys_pos.append(np.array([end if accumulators_last else -1.0 - 1e-9 * (k + 1)]))
        keys_rank.append(np.array([5 + k if accumulators_last else k]))
        tags.append(("glob:" + name, 1))
    for k, name in enumerate(GLOBAL_UPPER):
        keys_pos.append(np.array([end]))
        keys_rank.append(np.array([k]))
        tags.append(("glob:" + name, 1))

    pos = np.concatenate(keys_pos)
    rank = np.concatenate(keys_rank)
    order = np.lexsort((rank, pos))  # sorted position → original (concatenated) index
    where = np.empty_like(order)
    where[order] = np.arange(len(order))

    out: dict[str, np.ndarray] = {}
    start = 0
    for name, count in tags:
        out[name] = where[start : start + count]
        start += count
    n = len(pos)
    fld = np.empty(n, dtype=object)
    for name, idx in out.items():
        base = name.split(":")[0]
        fld[idx] = {"acc": "energy", "glob": "energy"}.get(base, name)
    return Layout(
        n=n,
        v=out["v"],
        theta=out["theta"],
        eps=out["eps"],
        eps_d=out.get("eps_d", np.zeros(0, dtype=int)),
        acc={k[4:]: v for k, v in out.items() if k.startswith("acc:")},
        glob={k[5:]: int(v[0]) for k, v in out.items() if k.startswith("glob:")},
        pos=_positions(pos, where, L),
        field=fld,
        v_nodes=out["v"][:nv],
        theta_nodes=np.zeros(0, dtype=int) if theta_dg else out["theta"][:nv],
        Q=out.get("Q", np.zeros(0, dtype=int)),
        Q_nodes=out["Q"][:nv] if "Q" in out else np.zeros(0, dtype=int),
        acc_per_element=not accumulators_last,
        theta_dg=theta_dg,
    )


def _positions(pos_concat: np.ndarray, where: np.ndarray, L: float) -> np.ndarray:
    p = np.empty_like(pos_concat)
    p[where] = np.clip(pos_concat, 0.0, L)
    return p


def _eval_matrix(basis: skfem.CellBasis, glob: np.ndarray, n: int, grad: bool) -> sp.csr_matrix:
    """Rows: (element, point) pairs; columns: global unknowns; entries: basis values (or y-derivatives)."""
    ne, nq = basis.dx.shape
    rows, cols, vals = [], [], []
    r = np.arange(ne * nq).reshape(ne, nq)
    for i, (phi,) in enumerate(basis.basis):
        data = np.asarray(phi.grad[0]) if grad else np.asarray(phi)
        rows.append(r.ravel())
        cols.append(np.repeat(glob[basis.element_dofs[i]], nq))
        vals.append(data.ravel())
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(ne * nq, n)
    )


@dataclass(frozen=True)
class PointSet:
    """Fields at a set of points per element (a quadrature, or the element end points).

    `V`, `dV`: v and ∂_y v; `T`, `dT`: θ and ∂_yθ; `E`, `Ed`: ε, ε_d (Ed None in small strain);
    `w`: weights × |J| (quadrature sets); `y`: coordinates; `ne`, `nq`: elements and points per element.
    `*_T` are the weighted transposes Eᵀ diag(w) that assemble ∫ f ψ from point values f.
    """

    V: sp.csr_matrix
    dV: sp.csr_matrix
    T: sp.csr_matrix
    dT: sp.csr_matrix
    E: sp.csr_matrix
    Ed: sp.csr_matrix | None
    w: np.ndarray
    y: np.ndarray
    ne: int
    nq: int
    V_T: sp.csr_matrix = field(repr=False, default=None)
    dV_T: sp.csr_matrix = field(repr=False, default=None)
    T_T: sp.csr_matrix = field(repr=False, default=None)
    E_T: sp.csr_matrix = field(repr=False, default=None)
    Ed_T: sp.csr_matrix | None = field(repr=False, default=None)
    # mobile ρ₂ (tegap.gap.density): Q and ρ₂ = ∂_yQ at the points, and Qᵀ diag(w)
    Q: sp.csr_matrix | None = field(repr=False, default=None)
    dQ: sp.csr_matrix | None = field(repr=False, default=None)
    Q_T: sp.csr_matrix | None = field(repr=False, default=None)

    def per_element(self, f: np.ndarray) -> np.ndarray:
        """∫_e f dy for every element (f at the points; point-major sums, which numpy does ~20x
        faster than `.sum(axis=1)` over the short quadrature axis)."""
        fw = (f * self.w).reshape(self.ne, self.nq)
        out = fw[:, 0].copy()
        for k in range(1, self.nq):
            out += fw[:, k]
        return out

    def integral(self, f: np.ndarray) -> float:
        """∫ f dy over the gap (f at the points). Not `np.dot`: OpenBLAS runs a long ddot on a second
        thread that then spins, and two sweep workers on two cores each lost half their core to it."""
        fw = f * self.w
        return float(fw.sum())

    def accumulate(self, f: np.ndarray, per_element: bool) -> np.ndarray | float:
        """∫_e f per element, or ∫ f over the gap: the rate of an energy accumulator
        (`Layout.acc_per_element`)."""
        return self.per_element(f) if per_element else self.integral(f)


def point_set(
    cbasis: skfem.CellBasis,
    dbasis: skfem.CellBasis,
    layout: Layout,
    weighted: bool = True,
    tbasis: skfem.CellBasis | None = None,
) -> PointSet:
    """Evaluation operators of the bases (sharing one quadrature): v in `cbasis`, ε in `dbasis`, θ
    in `tbasis` if given (a DG P2 θ), else in ε's DG space (`layout.theta_dg`) or in P_k."""
    n = layout.n
    V = _eval_matrix(cbasis, layout.v, n, False)
    dV = _eval_matrix(cbasis, layout.v, n, True)
    if tbasis is None:
        tbasis = dbasis if layout.theta_dg else cbasis  # θ in P_k, or ε's DG P_{k−1} (D = 0)
    T = _eval_matrix(tbasis, layout.theta, n, False)
    dT = _eval_matrix(tbasis, layout.theta, n, True)
    E = _eval_matrix(dbasis, layout.eps, n, False)
    Ed = _eval_matrix(dbasis, layout.eps_d, n, False) if len(layout.eps_d) else None
    w = cbasis.dx.ravel().copy()
    y = np.asarray(cbasis.global_coordinates()[0]).ravel().copy()
    ne, nq = cbasis.dx.shape
    kw = {}
    if weighted:
        W = sp.diags(w)
        kw = {
            "V_T": (W @ V).T.tocsr(),
            "dV_T": (W @ dV).T.tocsr(),
            "T_T": (W @ T).T.tocsr(),
            "E_T": (W @ E).T.tocsr(),
            "Ed_T": (W @ Ed).T.tocsr() if Ed is not None else None,
        }
    if len(layout.Q):
        kw["Q"] = _eval_matrix(cbasis, layout.Q, n, False)
        kw["dQ"] = _eval_matrix(cbasis, layout.Q, n, True)
        if weighted:
            kw["Q_T"] = (sp.diags(w) @ kw["Q"]).T.tocsr()
    return PointSet(V, dV, T, dT, E, Ed, w, y, ne, nq, **kw)
