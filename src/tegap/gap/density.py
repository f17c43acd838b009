"""Mobile structure density ρ₂ (MODEL.md §2.6; paper Sec. "Shear Band", Eq. (26a), (EQ37)).

Equation (conserved Onsager diffusion, zero-flux walls):

    ∂_t ρ₂ = ∂_y (M ∂_y μ₂),   μ₂ = ∂w/∂ρ₂ |_{s_m, ε, ε_d},
    w = s_m²/(2A(ρ₂)) + w_el(ε, ε_d; K(ρ₂)) + w₀(ρ₂) + ½k_ρ(∂_yρ₂)².

Chemical potential. The state variables of TE are (s, s_m, ρ_α, g_i, ε^e_ij) (paper, Glossary), so μ₂ is
the derivative at fixed meso-*entropy* s_m = A T_m, not at fixed T_m. With ½A T_m² = s_m²/(2A):

    ∂/∂ρ₂ [s_m²/(2A)]|_{s_m} = −s_m² A′/(2A²) = −½A′(ρ₂) θ,     θ = T_m²

(at fixed T_m one would get +½A′θ, the wrong sign; the paper's Eq. (26a) writes −T_m²A′, a factor 2
off for its own w = ½s_m²/A). The elastic term is s·∂K₁/∂ρ₂ with s = ε² + ε_d² for both the linear
w_el = K s and the quartic w_el = K₁s − ½K₂s² of Eq. (19) (K₂ does not depend on ρ₂), and the rest is
w₀′(ρ₂) − k_ρ ∂²_yρ₂. λ(ρ₂) is kinetic (it sets τ, hence ε^c) and does not enter μ₂.

A(ρ₂) non-constant (`A_slope ≠ 0`) is rejected: with T_m = s_m/A, θ = s_m²/A² acquires
−2θ(A′/A)∂_tρ₂ and r_m = 2β/A, D = κ/A become ρ₂-dependent — a model extension MODEL.md does not fix.
So the meso term −½A′θ is zero here; it is documented for whoever adds A(ρ₂).

Discretisation: the cumulative mass Q(y, t) = ∫₀^y ρ₂ dy′ is the unknown (continuous P_k, like v, θ):

    ρ₂ = ∂_yQ ∈ DG P_{k−1}   (the space of ε and of a frozen ρ₂),
    ∫ ∂_tQ φ = −∫ M μ₂ ∂_yφ     for φ ∈ P_k with φ(0) = φ(L) = 0     (∂_tQ = M∂_yμ₂, j = −∂_tQ)
    Q(0) = 0, Q(L) = m (the initial mass): algebraic Dirichlet rows.

The mass ∫ρ₂ = Q(L) − Q(0) is a constant of the discrete problem *by construction*, whatever the
Newton iteration does (a ρ₂-formulation conserves mass only through the row sums of IDA's
finite-difference Newton matrix, which are not exact: drift ~ the Newton tolerance per step).
μ₂ ∈ DG P_{k−1} is the L2 projection of the variational derivative, element-local and therefore
eliminated inside the residual (no algebraic unknowns):

    ∫ μ₂ ψ = ∫ [s K₁′(ρ₂) + w₀′(ρ₂)] ψ + k_ρ a_DG(ρ₂, ψ)      (a_DG: SIPG, `tegap.gap.assemble.sipg`)

Discrete energy law: with E_ρ = ∫w₀ + ½k_ρ a_DG(ρ₂, ρ₂) and the same quadrature everywhere,
d/dt(E_el + E_ρ)|_ρ₂ = ∫μ₂ ∂_y∂_tQ = −∫ (∂_tQ)²/M ≡ −∫ M(∂_yμ₂)² (the `dissipated_density`
accumulator), exactly for the semi-discrete system. A stationary state has ∫μ₂ ∂_yφ = 0 for all
φ ∈ P_k⁰, i.e. μ₂ uniform (Eq. (26a)).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from tegap.errors import CaseError
from tegap.gap import profiles
from tegap.gap.assemble import sipg
from tegap.gap.spaces import _eval_matrix


# ------------------------------------------------------------------------------------------ laws
@functools.lru_cache(maxsize=32)
def _smooth_table(table: tuple, base: float):
    """(PCHIP of the table's values / base, its derivative, end values, end slopes)."""
    from scipy.interpolate import PchipInterpolator

    xs = np.array([a for a, _ in table], dtype=float)
    ys = np.array([b for _, b in table], dtype=float) / base
    f = PchipInterpolator(xs, ys, extrapolate=False)
    df = f.derivative()
    ends = (float(xs[0]), float(xs[-1]))
    return f, df, ends, (float(ys[0]), float(ys[-1])), (float(df(xs[0])), float(df(xs[-1])))


def smooth_table_scale(
    table: tuple, rho2: np.ndarray, base: float
) -> tuple[np.ndarray, np.ndarray]:
    """A tabulated K(ρ₂)/K as a C¹ function of a *mobile* ρ₂, and its derivative: the monotone cubic
    (PCHIP) through the table's points, extended linearly with its end slopes.

    μ₂ reads s·∂K₁/∂ρ₂ (module docstring), so a piecewise-linear table — the frozen density's
    reading, `tegap.model.material.density_scale` — makes μ₂ jump at every knot (and at the ends,
    where np.interp turns flat). A ρ₂ that reaches a knot is then held there (the flux reverses
    across it) and IDA crawls: QA 15, 7 of 70 random mobile cases, all with a knot inside the ρ₂
    range, ran into the 60 s limit on both the old and the new Newton; with a kink-free table every
    one ran in 1–3 s. PCHIP keeps the table's values at its points and its monotonicity between
    them; a two-point table stays the straight line through its points."""
    f, df, (x0, x1), (y0, y1), (s0, s1) = _smooth_table(table, float(base))
    r = np.clip(rho2, x0, x1)
    value = np.where(
        rho2 < x0, y0 + s0 * (rho2 - x0), np.where(rho2 > x1, y1 + s1 * (rho2 - x1), f(r))
    )
    slope = np.where(rho2 < x0, s0, np.where(rho2 > x1, s1, df(r)))
    return value, slope


def scale_and_slope(
    law, rho2: np.ndarray, base: float, smooth_table: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """p(ρ₂)/p and its ρ₂-derivative for a `DensityLaw` (see `tegap.model.material.density_scale`);
    `smooth_table`: a table as `smooth_table_scale` (K of a mobile ρ₂), else piecewise linear."""
    rho2 = np.asarray(rho2, dtype=float)
    if law.law == "linear":
        return 1.0 + law.slope * (rho2 - 1.0), np.full(rho2.shape, float(law.slope))
    if law.law == "exponential":
        v = np.exp(law.slope * (rho2 - 1.0))
        return v, law.slope * v
    if smooth_table:
        return smooth_table_scale(tuple(law.table), rho2, base)
    xs = np.array([a for a, _ in law.table], dtype=float)
    ys = np.array([b for _, b in law.table], dtype=float) / base
    slopes = np.diff(ys) / np.diff(xs)
    k = np.clip(np.searchsorted(xs, rho2, side="right") - 1, 0, len(slopes) - 1)
    inside = (rho2 >= xs[0]) & (rho2 <= xs[-1])
    return np.interp(rho2, xs, ys), np.where(inside, slopes[k], 0.0)


def w0(spec, rho2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(w₀, w₀′): quadratic ½a(ρ₂ − ρ̄)² or double well b(ρ₂ − ρ_a)²(ρ₂ − ρ_b)²."""
    r = np.asarray(rho2, dtype=float)
    if spec.type == "quadratic":
        d = r - spec.rho_bar
        return 0.5 * spec.a * d * d, spec.a * d
    da, db = r - spec.rho_a, r - spec.rho_b
    return spec.b * da * da * db * db, 2.0 * spec.b * da * db * (da + db)


# ------------------------------------------------------------------------------------- operators
@dataclass(frozen=True)
class DensityData:
    """Constant operators and parameters of a mobile ρ₂ (DG arrays in the DG basis numbering).

    `G`: y → DG coefficients of ρ₂ = ∂_yQ;  `Pq`: point values at the main quadrature → DG
    coefficients (L2 projection Md⁻¹EᵀW);  `MA`: Md⁻¹ a_DG;  `Adg`: a_DG;  `B`: ∫ψ_j ∂_yφ_i
    (global rows × DG);  `Eq`, `Ee`: DG values at the quadrature / element end points.
    """

    mass: float
    M: float
    k_rho: float
    w0: object
    K_law: object
    lam_law: object
    lam_base: float
    G: sp.csr_matrix
    Pq: sp.csr_matrix
    MA: sp.csr_matrix
    Adg: sp.csr_matrix
    B: sp.csr_matrix
    Eq: sp.csr_matrix
    Ee: sp.csr_matrix
    q0: int
    qL: int


def check(material) -> None:
    """Reject what the mobile model does not define (see module docstring)."""
    d = material.density
    if d.A_slope != 0.0:
        raise CaseError(
            "a mobile density with A(ρ₂) non-constant is not implemented: T_m = s_m/A would need "
            "its own θ equation (−2θA′∂_tρ₂/A, r_m and D depending on ρ₂); use A_slope: 0",
            path="material.density.A_slope",
            value=d.A_slope,
            has_value=True,
            allowed="0",
        )


def initial_mass_profile(profile, mesh, y_dofs: np.ndarray, sub: int = 32) -> np.ndarray:
    """Q(y) = ∫₀^y ρ₂⁰ at the dof positions y_dofs (composite 5-point Gauss on `sub` pieces of each
    element; mesh nodes sit at the profile's jumps, so a step is integrated exactly)."""
    nodes = mesh.nodes
    fine = np.concatenate(
        [a + (b - a) * np.arange(2 * sub) / (2 * sub) for a, b in zip(nodes[:-1], nodes[1:])]
        + [nodes[-1:]]
    )
    xg, wg = np.polynomial.legendre.leggauss(5)
    a, b = fine[:-1], fine[1:]
    pts = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * xg[None, :]
    piece = 0.5 * (b - a) * (profiles.evaluate(profile, pts.ravel()).reshape(pts.shape) @ wg)
    cum = np.concatenate([[0.0], np.cumsum(piece)])
    return np.interp(y_dofs, fine, cum)


def build(material, gmesh, cbasis, dbasis, dend, quad, ends, layout) -> DensityData:
    """Assemble the constant ρ₂ operators once (`quad`, `ends`: the problem's point sets)."""
    from tegap.model import relaxation

    d = material.density
    nd = dbasis.N
    Eq = _eval_matrix(dbasis, np.arange(nd), nd, False)
    Ee = _eval_matrix(dend, np.arange(nd), nd, False)
    W = sp.diags(quad.w)
    Md = (Eq.T @ W @ Eq).tocsr()
    Minv = sp.lil_matrix((nd, nd))
    for e in range(dbasis.element_dofs.shape[1]):
        dofs = dbasis.element_dofs[:, e]
        Minv[np.ix_(dofs, dofs)] = np.linalg.inv(Md[dofs][:, dofs].toarray())
    Minv = Minv.tocsr()
    Pq = (Minv @ Eq.T @ W).tocsr()
    G = (Pq @ quad.dQ).tocsr()
    Adg = sipg(dbasis, dend, gmesh.h) if d.k_rho > 0 else sp.csr_matrix((nd, nd))
    B = (quad.dQ.T @ W @ Eq).tocsr()
    y_c = cbasis.doflocs[0]
    Qc = initial_mass_profile(d.profile, gmesh, y_c)
    return DensityData(
        mass=float(Qc[np.argmax(y_c)]),
        M=float(d.M),
        k_rho=float(d.k_rho),
        w0=d.w0,
        K_law=d.K,
        lam_law=d.lambda1,
        lam_base=relaxation.prefactor(material.relaxation),
        G=G,
        Pq=Pq,
        MA=(Minv @ Adg).tocsr(),
        Adg=Adg.tocsr(),
        B=B,
        Eq=Eq,
        Ee=Ee,
        q0=int(layout.Q_nodes[0]),
        qL=int(layout.Q_nodes[-1]),
    )


def initial_Q(P) -> np.ndarray:
    """Q at the continuous dofs (skfem order) from the initial `density.profile`."""
    dens = P.model.material.density
    Q = initial_mass_profile(dens.profile, P.mesh, P.cbasis.doflocs[0])
    Q[np.argmin(P.cbasis.doflocs[0])] = 0.0
    Q[np.argmax(P.cbasis.doflocs[0])] = P.dens.mass
    return Q


# ------------------------------------------------------------------------------------- pointwise
def point_scales(P, ps, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ρ₂, K(ρ₂)/K, λ(ρ₂)/λ) at the points of `ps` from the current Q."""
    D = P.dens
    rho2 = ps.dQ @ y
    K, _ = scale_and_slope(D.K_law, rho2, P.model.K, smooth_table=True)
    lam, _ = scale_and_slope(D.lam_law, rho2, D.lam_base)
    return rho2, K, lam


@dataclass(frozen=True)
class LawZero:
    """Where a density law's factor p(ρ₂)/p reaches 0: at ρ₂ = `rho2` (dimensionless), the factor
    ≤ 0 on the `side` ("below" or "above") of it; `how` says which reading gives the zero."""

    law: str  # "K" or "lambda1"
    rho2: float
    side: str
    how: str


def law_zeros(D) -> tuple[LawZero, ...]:
    """The zeros of K(ρ₂)/K and λ(ρ₂)/λ a mobile ρ₂ can reach (`DensityData` D).

    Both factors must stay > 0: K ≤ 0 makes the elastic energy and the elastic dissipation
    (2K/τ)(ε² + ε_d²) of MODEL.md §2.7 negative, λ ≤ 0 the relaxation rate. The case check tests
    them on the initial profile's levels only, and a mobile ρ₂ moves. A linear law is 0 at
    ρ₂* = 1 − 1/slope; a K table (read as `smooth_table_scale`: monotone between its positive
    values) only on its linear extension, at x₀ − K₀/s₀ (s₀ > 0) or x₁ − K₁/s₁ (s₁ < 0); an
    exponential never, nor a λ table (np.interp is flat beyond its ends)."""
    out = []
    for name, law in (("K", D.K_law), ("lambda1", D.lam_law)):
        if law.law == "linear" and law.slope != 0.0:
            side = "below" if law.slope > 0.0 else "above"
            out.append(LawZero(name, 1.0 - 1.0 / law.slope, side, "its linear law's zero"))
        elif law.law == "table" and name == "K":
            _, _, (x0, x1), (y0, y1), (s0, s1) = _smooth_table(tuple(law.table), 1.0)
            how = "the zero of its table's linear extension,"
            if s0 > 0.0:
                out.append(LawZero(name, x0 - y0 / s0, "below", how))
            if s1 < 0.0:
                out.append(LawZero(name, x1 - y1 / s1, "above", how))
    return tuple(out)


AT_ZERO = 1e-9  # a margin (in ρ₂, relative to max(1, |ρ₂*|)) this small is at the zero already


def law_margin(P, zeros: tuple[LawZero, ...], y: np.ndarray) -> tuple[float, LawZero, float, float]:
    """How far the current ρ₂ = ∂_yQ is from the nearest of `zeros` (> 0 inside the model), that
    zero, and the point's y and ρ₂. ρ₂ is read at the quadrature points and at every element's two
    ends (from inside): at P2 ρ₂ is linear in an element, so its extremes sit at the ends, and the
    Gauss points alone let a frame show K < 0 at the wall (QA 17 F7: factor −0.003)."""
    rho2 = np.concatenate([P.quad.dQ @ y, P.ends.dQ @ y])
    where = np.concatenate([P.quad.y, P.ends.y])
    lo, hi = int(np.argmin(rho2)), int(np.argmax(rho2))
    best = None
    for z in zeros:
        i = lo if z.side == "below" else hi
        gap = rho2[i] - z.rho2 if z.side == "below" else z.rho2 - rho2[i]
        if best is None or gap < best[0]:
            best = (float(gap), z, float(where[i]), float(rho2[i]))
    return best


def chemical_potential(P, y: np.ndarray, fields: dict) -> tuple[np.ndarray, np.ndarray]:
    """(μ₂ DG coefficients, ρ₂ DG coefficients). `fields`: `point_fields` at the main quadrature."""
    D = P.dens
    q = P.quad
    rho2 = q.dQ @ y
    _, dKs = scale_and_slope(D.K_law, rho2, P.model.K, smooth_table=True)
    dK1, _ = P.model.modulus(fields["th"], dKs)  # ∂K₁/∂ρ₂ (K₁ is linear in its density scale)
    s = fields["e"] ** 2 + fields["ed"] ** 2
    _, dw0 = w0(D.w0, rho2)
    rc = D.G @ y
    mu = D.Pq @ (s * dK1 + dw0)
    if D.k_rho > 0:
        mu = mu + D.k_rho * (D.MA @ rc)
    return mu, rc


def residual_rows(P, r: np.ndarray, y: np.ndarray, fields: dict, src) -> np.ndarray:
    """Add the Q rows (M_Q ∂_tQ is in ops.M) and set the wall rows, in place; returns μ₂ (DG)."""
    D = P.dens
    mu, _ = chemical_potential(P, y, fields)
    r += D.M * (D.B @ mu)
    if src is not None:
        r -= P.quad.Q_T @ src
    r[D.q0] = y[D.q0]
    r[D.qL] = y[D.qL] - D.mass
    return mu


def dissipation_per_element(P, mu: np.ndarray, ypm: np.ndarray) -> np.ndarray:
    """−∫_e μ₂ ∂_y∂_tQ per element: sums to ∫(∂_tQ)²/M = ∫M(∂_yμ₂)² on a solution of the Q rows.

    Written linear in ∂_tQ on purpose: the quadratic form ∫(∂_tQ)²/M made IDA's consistent-initial-
    value line search fail for P2. It is also exactly the ρ₂-rate of E_el + E_ρ (module docstring), so
    the budget closes whatever the Newton residual of the Q rows.
    """
    q = P.quad
    return -q.per_element((P.dens.Eq @ mu) * (q.dQ @ ypm))


def energy(P, y: np.ndarray) -> float:
    """E_ρ = ∫w₀(ρ₂) + ½k_ρ a_DG(ρ₂, ρ₂)."""
    D = P.dens
    rho2 = P.quad.dQ @ y
    e = float(np.sum(P.quad.w * w0(D.w0, rho2)[0]))
    if D.k_rho > 0:
        rc = D.G @ y
        e += 0.5 * D.k_rho * float(rc @ (D.Adg @ rc))
    return e


def mass(P, y: np.ndarray) -> float:
    """∫ρ₂ dy at the main quadrature (= Q(L) − Q(0) up to round-off)."""
    return float(np.sum(P.quad.w * (P.quad.dQ @ y)))


def mu_at_ends(P, y: np.ndarray, fields: dict) -> np.ndarray:
    """μ₂ at the element end points (frames)."""
    mu, _ = chemical_potential(P, y, fields)
    return P.dens.Ee @ mu


def bandwidth(P) -> int:
    """Half-bandwidth of the Q rows: ∂_tQ_i couples through μ₂ (and a_DG) to the neighbours."""
    D = P.dens
    q = P.quad
    dep = abs(q.dQ) + abs(q.T) + abs(q.E)
    if q.Ed is not None:
        dep = dep + abs(q.Ed)
    mu_dep = abs(D.Pq) @ dep
    if D.k_rho > 0:
        mu_dep = mu_dep + abs(D.MA) @ abs(D.G)
    pat = (abs(D.B) @ mu_dep).tocoo()
    if pat.nnz == 0:
        return 0
    return int(np.max(np.abs(pat.row - pat.col)))
