"""Constant operators of the gap problem, assembled once with scikit-fem (MODEL.md §5).

Weak forms (paper Eq. (1), (12), (6)/(8); MODEL.md §2):
    momentum   ∫ ρ ∂_t v φ + ∫ σ ∂_y φ = [σ φ]₀ᴸ,    σ = σ^e + ηγ̇,  γ̇ = ½∂_y v
    strain     ∫ ∂_t ε ψ = ∫ [γ̇(1 − 2ε_d) − ε/τ] ψ − D_e a_DG(ε, ψ)      (ε, ε_d in DG P_{k−1})
    meso       ∫ ∂_t θ φ + D ∫ ∂_yθ ∂_yφ = −∫ r_m h(θ)(θ − f²γ̇²) φ + [D ∂_yθ φ]₀ᴸ
The linear parts are the named forms below; σ^e, 1/τ(θ) and the θ reaction are evaluated at the
quadrature points (`tegap.gap.residual`). a_DG is the symmetric interior-penalty form (two-point flux
for P0), zero flux at the walls.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
import skfem
from skfem import BilinearForm

from tegap.gap.spaces import Layout


@BilinearForm
def mass(u, v, w):
    """∫ u v."""
    return u * v


@BilinearForm
def stiffness(u, v, w):
    """∫ ∂_y u ∂_y v."""
    return u.grad[0] * v.grad[0]


@BilinearForm
def coupling(u, v, w):
    """∫ ψ ∂_y φ (trial ψ ∈ DG, test φ ∈ P_k): the linear-elastic stress term ∫ Kε ∂_yφ / K."""
    return u * v.grad[0]


def embed(A: sp.spmatrix, rows: np.ndarray, cols: np.ndarray, n: int) -> sp.csr_matrix:
    """Place a matrix in skfem numbering into the global (interleaved) numbering."""
    A = sp.coo_matrix(A)
    return sp.csr_matrix((A.data, (rows[A.row], cols[A.col])), shape=(n, n))


def sipg(dbasis: skfem.CellBasis, dend: skfem.CellBasis, h: np.ndarray) -> sp.csr_matrix:
    """Interior-penalty DG Laplacian a_DG(u, ψ) in the DG basis numbering (zero flux at the walls).

    a = Σ_e ∫ u′ψ′ − Σ_f ({u′}[ψ] + {ψ′}[u]) + Σ_f (s/h_f)[u][ψ]. P0: s = 1, h_f = distance of the
    element centres (the two-point flux D(ε_{e+1} − ε_e)/h_f); P1: s = 8, h_f = the smaller element.
    `dend` is the DG basis evaluated at the element end points (point 0: left, 1: right).
    """
    nloc = dbasis.element_dofs.shape[0]
    ne = len(h)
    A = skfem.asm(stiffness, dbasis) if nloc > 1 else sp.csr_matrix((dbasis.N, dbasis.N))
    A = sp.lil_matrix(A)
    if ne < 2:
        return A.tocsr()
    val = np.array([np.asarray(phi) for (phi,) in dend.basis])  # (nloc, ne, 2)
    der = np.array([np.asarray(phi.grad[0]) for (phi,) in dend.basis])
    pen, hf = (1.0, 0.5 * (h[:-1] + h[1:])) if nloc == 1 else (8.0, np.minimum(h[:-1], h[1:]))
    rows, cols, vals = [], [], []
    for f in range(ne - 1):
        e, g = f, f + 1
        dofs = np.concatenate([dbasis.element_dofs[:, e], dbasis.element_dofs[:, g]])
        jump = np.concatenate([val[:, e, 1], -val[:, g, 0]])
        avg = 0.5 * np.concatenate([der[:, e, 1], der[:, g, 0]])
        loc = -(np.outer(jump, avg) + np.outer(avg, jump)) + (pen / hf[f]) * np.outer(jump, jump)
        rows.append(np.repeat(dofs, len(dofs)))
        cols.append(np.tile(dofs, len(dofs)))
        vals.append(loc.ravel())
    F = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(dbasis.N, dbasis.N),
    )
    return (A.tocsr() + F).tocsr()


@dataclass(frozen=True)
class Operators:
    """Constant global matrices (N × N, interleaved numbering).

    `M`: mass of every equation (ρ M_v on v rows, lumped M_θ, M_ε, identity on accumulators);
    `K`: linear stiffness ((η/2) S_v on v rows, D S_θ on θ rows, D_e a_DG on ε rows);
    `Mv`: unit-density v mass (kinetic energy); `Adg`: a_DG on ε rows only (strain-diffusion power);
    `C`: ∫ψ ∂_yφ (v rows × ε columns), the linear-elastic stress operator, kept for checks.
    """

    M: sp.csr_matrix
    K: sp.csr_matrix
    Mv: sp.csr_matrix
    Adg: sp.csr_matrix
    C: sp.csr_matrix


def assemble(
    cbasis: skfem.CellBasis,
    dbasis: skfem.CellBasis,
    dend: skfem.CellBasis,
    cnodal: skfem.CellBasis,
    layout: Layout,
    h: np.ndarray,
    *,
    rho: float,
    eta: float,
    D: float,
    D_e: float,
) -> Operators:
    """Assemble the constant operators once."""
    n = layout.n
    Mc = skfem.asm(mass, cbasis)
    # θ's mass on its nodal quadrature (Gauss–Lobatto: lumped, tegap.gap.spaces.lobatto); `cnodal` is
    # θ's basis there: P_k, or ε's DG P_{k−1} for a local θ (layout.theta_dg, D = 0: no stiffness)
    Mn = skfem.asm(mass, cnodal)
    Sc = skfem.asm(stiffness, cbasis)
    Md = skfem.asm(mass, dbasis)
    Adg_loc = sipg(dbasis, dend, h) if D_e > 0 else sp.csr_matrix((dbasis.N, dbasis.N))
    C_loc = skfem.asm(coupling, dbasis, cbasis)  # rows: test (P_k), cols: trial (DG)

    v, th, e, ed = layout.v, layout.theta, layout.eps, layout.eps_d
    Mv = embed(Mc, v, v, n)
    M = rho * Mv + embed(Mn, th, th, n) + embed(Md, e, e, n)
    K = 0.5 * eta * embed(Sc, v, v, n)
    if not layout.theta_dg:
        K = K + D * embed(Sc, th, th, n)
    Adg = embed(Adg_loc, e, e, n)
    if len(ed):
        M = M + embed(Md, ed, ed, n)
        Adg = Adg + embed(Adg_loc, ed, ed, n)
    K = K + D_e * Adg
    others = np.concatenate(
        [*layout.acc.values(), np.array(list(layout.glob.values()), dtype=int)]
    ).astype(int)
    M = M + sp.csr_matrix((np.ones(len(others)), (others, others)), shape=(n, n))
    Cg = sp.coo_matrix(C_loc)
    C = sp.csr_matrix((Cg.data, (v[Cg.row], e[Cg.col])), shape=(n, n))
    return Operators(M=M.tocsr(), K=K.tocsr(), Mv=Mv, Adg=Adg.tocsr(), C=C)


def modulus_weighted_strain_rows(
    ops: Operators, quad, k_scale: np.ndarray, layout: Layout, owner_mean: np.ndarray, D_e: float
) -> tuple[Operators, object]:
    """The ε, ε_d rows tested with the frozen modulus scale k(y) = K(ρ₂(y))/K (dimensionless):

        ∫ k ∂_t ε ψ = ∫ k [γ̇(1 − 2ε_d) − ε/τ] ψ − D_e k̄_e a_DG(ε, ψ),      k̄_e: k's element mean.

    With ψ = 2Kε (in the test space) this is d/dt ∫ K k (ε² + ε_d²) = ∫ 2σ^e γ̇ − (2Kk/τ)(ε² + ε_d²) at
    the quadrature points, so the discrete energy budget of MODEL.md §2.7 closes for a modulus that
    varies inside an element (a tanh or tabulated ρ₂ profile; with P1's element-constant ε the plain
    rows left an O(h²) residual that no tolerance could reduce). Where k is constant in each element
    (uniform, step and band profiles, nodes at the jumps) the rows are only rescaled; the caller keeps
    the plain ones there. Returns (operators, point set) with M's strain block, D_e a_DG's rows and
    the point set's E_T, Ed_T replaced."""
    W = sp.diags(quad.w * k_scale)
    strain = np.concatenate([layout.eps, layout.eps_d]).astype(int)
    n = layout.n
    keep = np.ones(n)
    keep[strain] = 0.0
    Keep = sp.diags(keep)
    Mk = quad.E.T @ W @ quad.E
    E_T = (W @ quad.E).T.tocsr()
    Ed_T = None
    if quad.Ed is not None:
        Mk = Mk + quad.Ed.T @ W @ quad.Ed
        Ed_T = (W @ quad.Ed).T.tocsr()
    M = (Keep @ ops.M + Mk).tocsr()
    K = ops.K
    if D_e > 0:
        row = np.ones(n)
        row[strain] = owner_mean
        K = (ops.K + D_e * (sp.diags(row - 1.0) @ ops.Adg)).tocsr()
    return replace(ops, M=M, K=K), replace(quad, E_T=E_T, Ed_T=Ed_T)
