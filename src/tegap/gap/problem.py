"""The discretised gap problem of one case, built once as an immutable value.

`build_problem(case)` resolves the geometry (a `gap:` section, or L = 1 with 16 P1 elements for a
uniform-form case, whose drive value γ̇ becomes V = 2γ̇L), builds the mesh with nodes at material jumps,
the bases, the DOF layout, the point sets and the constant operators, and evaluates the frozen ρ₂
profile with its K(ρ₂)/K and λ(ρ₂)/λ scales (`tegap.model.material.density_scale`) at the points.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import skfem

from tegap.config.solver_rules import discontinuous_theta, initial_theta_jumps, profile_max
from tegap.drive import DriveSignal
from tegap.errors import CaseError
from tegap.gap import density, profiles
from tegap.gap.assemble import Operators, assemble, modulus_weighted_strain_rows
from tegap.gap.mesh import GapMesh, build_mesh
from tegap.gap.spaces import (
    Layout,
    PointSet,
    build_layout,
    elements_for,
    intorder_for,
    lobatto,
    point_set,
)
from tegap.model import relaxation
from tegap.model.material import MaterialModel, density_scale

UNIFORM_L = 1.0
UNIFORM_ELEMENTS = 16

# A source hook (method of manufactured solutions): (t, y_points) → {"v", "eps", "eps_d", "theta"}
# arrays at the points, added to the right-hand sides ρ∂_tv = ∂_yσ + s_v, ∂_tε = … + s_ε, …
Sources = Callable[[float, np.ndarray], dict]


@dataclass(frozen=True)
class Scales:
    """Frozen ρ₂ and the material scales at one point set."""

    rho2: np.ndarray
    K: np.ndarray
    lam: np.ndarray


@dataclass(frozen=True)
class GapProblem:
    """Everything the residual needs; immutable once built."""

    case: object
    model: MaterialModel
    mesh: GapMesh
    order: int
    layout: Layout
    ops: Operators
    quad: PointSet  # main quadrature
    ends: PointSet  # element end points (frames, events)
    nodal: PointSet  # θ mass/reaction: Gauss (P1) or Gauss–Lobatto, lumped (P2, unresolved P1)
    sq: Scales  # scales at quad points
    se: Scales  # scales at end points
    drive: DriveSignal
    control: str
    wall_mass: float
    theta_wall: tuple[float | None, float | None]
    acc_names: tuple[str, ...]
    sources: Sources | None
    cbasis: skfem.CellBasis
    dbasis: skfem.CellBasis
    dens: density.DensityData | None = None  # mobile ρ₂ (tegap.gap.density); None: frozen or absent
    mids: PointSet | None = None  # P2: the element midpoints (the mid-element dofs; frames, VTU)
    sm: Scales | None = None  # scales at the midpoints
    tbasis: skfem.CellBasis | None = None  # θ's own basis (DG P2: a local θ at P2), else None

    @property
    def mobile(self) -> bool:
        return self.dens is not None

    def scales(self, ps: PointSet, y: np.ndarray) -> Scales:
        """The material scales at `ps` (the quadrature or the end points): frozen ones, or evaluated
        from the current ρ₂ = ∂_yQ of a mobile density."""
        if self.dens is None:
            if ps is self.mids:
                return self.sm
            return self.sq if ps is self.quad else self.se
        return Scales(*density.point_scales(self, ps, y))

    @property
    def L(self) -> float:
        return self.mesh.L

    @property
    def rho(self) -> float:
        return float(self.model.material.rho)

    @property
    def algebraic(self) -> np.ndarray:
        """Indices of the algebraic unknowns: Dirichlet rows, and v everywhere when ρ = 0."""
        lay = self.layout
        alg = [lay.v_lower]
        if self.control == "rate":
            alg.append(lay.v_upper)
        if self.rho == 0.0:
            alg.extend(lay.v.tolist())
            if self.control == "stress" and self.wall_mass > 0:
                alg.remove(lay.v_upper)
        for k, tw in enumerate(self.theta_wall):
            if tw is not None:
                alg.append(int(lay.theta_nodes[0 if k == 0 else -1]))
        if self.dens is not None:
            alg.extend([self.dens.q0, self.dens.qL])
        return np.unique(np.array(alg, dtype=int))


def _scales(material, y: np.ndarray) -> Scales:
    """The scales of the initial (or frozen) ρ₂ profile at `y`; a mobile ρ₂ reads a K table as
    `tegap.gap.density.smooth_table_scale` does."""
    dens = material.density
    if dens is None:
        one = np.ones_like(y)
        return Scales(one, one, one)
    rho2 = profiles.evaluate(dens.profile, y)
    if dens.mode == "mobile":
        K = density.scale_and_slope(dens.K, rho2, material.K, smooth_table=True)[0]
    else:
        K = density_scale(dens.K, rho2, material.K)
    lam = density_scale(dens.lambda1, rho2, relaxation.prefactor(material.relaxation))
    return Scales(rho2, np.asarray(K, float), np.asarray(lam, float))


def _varies_in_elements(k: np.ndarray, ps: PointSet) -> bool:
    """True when the modulus scale k at the points is not constant inside some element."""
    kk = np.asarray(k, dtype=float).reshape(ps.ne, ps.nq)
    spread = np.max(np.abs(kk - kk[:, :1]))
    return bool(spread > 1e-12 * max(np.max(np.abs(kk)), 1e-300))


def _inward(ps: PointSet) -> np.ndarray:
    """End-point coordinates nudged into their element (a step at a node is read on its own side)."""
    y = ps.y.reshape(ps.ne, ps.nq)
    mid = y.mean(axis=1, keepdims=True)
    return (y + 1e-9 * (mid - y)).ravel()


def geometry(case) -> tuple[float, int, int, float, tuple, float]:
    """(L, elements, order, grading, refine, drive scale) of a gap or uniform-form case."""
    if case.gap is None:
        scale = 2.0 * UNIFORM_L if case.drive.control == "rate" else 1.0
        return UNIFORM_L, UNIFORM_ELEMENTS, 1, 1.0, (), scale
    g = case.gap
    return g.L, g.elements, g.order, g.grading, g.refine, 1.0


def lumped_theta_p1(case, h: np.ndarray) -> bool:
    """Whether a P1 gap lumps the θ mass and reaction (`gap.theta_mass`; Gauss–Lobatto nodes, as P2).

    A consistent P1 mass is not positivity preserving: next to a jump of the source f²γ̇² (a band
    edge, a seeded T_m) M⁻¹ spreads it with alternating signs, and only diffusion over a few elements
    damps that. The θ matrix of an implicit step, M(1/Δt + r_m) + D·S, has off-diagonals
    h(1/Δt + r_m)/6 − D/h: an M-matrix (θ ≥ 0 guaranteed) for long steps only if h ≤ √6·ℓ, with the
    healing length ℓ = sqrt(D/r_m), and for short steps not even then. Measured with θ checked at
    every step (shear-band-width.yaml, ℓ = 1): θ < 0 at h = 2.44, 2.0, 1.82ℓ (41, 50, 55 elements;
    −1e-5 to −3e-5, at the seed edge or the band front), none at h = 1.67ℓ, 1.25ℓ, 1ℓ, 0.5ℓ. `auto`
    lumps where h > ℓ on the coarsest element (D = 0 included: θ is then local, and lumped it stays
    ≥ 0 — the lumped matrix is an M-matrix at every Δt); a resolved healing length keeps the
    consistent mass (more accurate there, and 4x fewer Jacobians on the S1 band) — but not where θ
    starts with a jump (`initial_theta_jumps`: a step or band initial T_m, or a wall T_m unlike the
    initial T_m at its wall): the jump's layer takes short steps, where the consistent mass is no
    M-matrix at any h (QA 14a MED-2: a wall jump at D = 0.1, h = 0.16ℓ took 12 162 steps consistent
    against 1 293 lumped; a band initial T_m at h = 0.8ℓ and a wall jump at h = 0.14ℓ failed with
    θ < 0 under the consistent mass and run lumped)."""
    choice = case.gap.theta_mass if case.gap is not None else "auto"
    if choice != "auto":
        return choice == "lumped"
    if initial_theta_jumps(case):  # a θ jump at t = 0: the short steps of its layer
        return True
    meso = case.material.meso
    healing_sq = meso.D / meso.r_m  # ℓ²
    return bool(healing_sq < float(np.max(h)) ** 2 * (1.0 - 1e-9))  # h = ℓ exactly: consistent


def accumulator_names(material) -> tuple[str, ...]:
    """Element-local energy terms integrated alongside the state (MODEL.md §2.7)."""
    names = ["dissipated_elastic", "dissipated_meso"]
    if material.meso.T1 is not None:
        names.append("heating_lost")
    if material.elasticity.law == "aging":
        names.append("aging_source")
    if material.strain_diffusion > 0:
        names.append("dissipated_strain_diffusion")
    if material.density is not None and material.density.mode == "mobile":
        names.append("dissipated_density")
    return tuple(names)


def build_problem(
    case,
    *,
    sources: Sources | None = None,
    order: int | None = None,
    accumulators_last: bool | None = None,
) -> GapProblem:
    """Discretise one case (see module docstring). `order` overrides `gap.order` (tests).

    `accumulators_last` (default: unless ρ₂ is mobile): energy accumulators after the field
    unknowns, for the analytic Newton (`tegap.gap.newton`); the banded difference quotients of
    a mobile ρ₂ need them in their element's block (`tegap.gap.spaces.build_layout`)."""
    m = case.material
    mobile = m.density is not None and m.density.mode == "mobile"
    if mobile:
        density.check(m)
    if m.rho == 0 and m.eta == 0:
        raise CaseError("rho = 0 needs eta > 0 (v is undetermined otherwise)", path="material.eta")
    L, ne, k, grading, refine, scale = geometry(case)
    k = order or k
    jumps = profiles.jumps(m.density.profile) if m.density is not None else []
    gmesh = build_mesh(L, ne, grading=grading, refine=refine, jumps=jumps)
    ec, ed = elements_for(k)
    io = intorder_for(k)
    cb = skfem.Basis(gmesh.mesh, ec, intorder=io)
    db = skfem.Basis(gmesh.mesh, ed, intorder=io)
    endq = (np.array([[0.0, 1.0]]), np.array([0.5, 0.5]))
    cbe = skfem.CellBasis(gmesh.mesh, ec, quadrature=endq)
    theta_dg = discontinuous_theta(case)  # (tegap.config.solver_rules)
    if k == 1 and (theta_dg or not lumped_theta_p1(case, gmesh.h)):
        # (a DG P0 θ against P1's element-constant γ̇: any quadrature is exact, its mass diagonal)
        # consistent θ mass: measured 4x fewer Jacobians on the S1 band than lumped
        cbn, dbn = cb, db
    else:  # lumped (Gauss–Lobatto) θ mass: a consistent P2 mass let θ dip below 0 at wave fronts
        cbn = skfem.CellBasis(gmesh.mesh, ec, quadrature=lobatto(k))
        dbn = skfem.CellBasis(gmesh.mesh, ed, quadrature=lobatto(k))
    # a local θ at P2 (D = 0): DG P2, lumped by Simpson as the continuous P2 θ (its mass diagonal and
    # positive, its heating at the nodes, exact for P2's γ̇²); a DG P1 θ in ε's space had either a
    # consistent mass (θ < 0, QA 11c) or, lumped with the heating on the Gauss points, h² with 2–5×
    # P1's error on smooth flows (QA 12b), where this one agrees with the continuous θ to 1e-7
    et = skfem.ElementDG(skfem.ElementLineP2()) if theta_dg and k == 2 else None
    tb = skfem.Basis(gmesh.mesh, et, intorder=io) if et is not None else None

    def tb_at(quadrature):  # θ's DG P2 basis at another point set (None: θ in ε's or v's space)
        return None if et is None else skfem.CellBasis(gmesh.mesh, et, quadrature=quadrature)

    dbe = skfem.CellBasis(gmesh.mesh, ed, quadrature=endq)
    midq = (np.array([[0.5]]), np.array([1.0]))
    acc = accumulator_names(m)
    if accumulators_last is None:
        accumulators_last = not mobile
    lay = build_layout(
        gmesh,
        cb,
        db,
        m.corotational,
        acc,
        mobile=mobile,
        accumulators_last=accumulators_last,
        theta_dg=theta_dg,
        theta_basis=tb,
    )
    tbn = tb_at(lobatto(k))
    ops = assemble(
        cb,
        db,
        dbe,
        tbn if tbn is not None else (dbn if theta_dg else cbn),
        lay,
        gmesh.h,
        rho=m.rho,
        eta=m.eta,
        D=m.meso.D,
        D_e=m.strain_diffusion,
    )
    quad = point_set(cb, db, lay, tbasis=tb)
    sq = _scales(m, quad.y)
    if m.density is not None and not mobile and _varies_in_elements(sq.K, quad):
        kbar = quad.per_element(sq.K) / gmesh.h
        owner = np.empty(db.N, dtype=int)
        for i in range(db.element_dofs.shape[0]):
            owner[db.element_dofs[i]] = np.arange(gmesh.n_elements)
        owner_mean = kbar[np.concatenate([owner, owner[: len(lay.eps_d)]])]
        ops, quad = modulus_weighted_strain_rows(
            ops, quad, sq.K, lay, owner_mean, float(m.strain_diffusion)
        )
    ends = point_set(cbe, dbe, lay, weighted=False, tbasis=tb_at(endq))
    mids = None
    if k == 2:  # the mid-element dofs, written to the VTU frames beside the vertices
        cbm = skfem.CellBasis(gmesh.mesh, ec, quadrature=midq)
        dbm = skfem.CellBasis(gmesh.mesh, ed, quadrature=midq)
        mids = point_set(cbm, dbm, lay, weighted=False, tbasis=tb_at(midq))
    dens = None
    if mobile:  # consistent P_k mass on the Q rows: ∫∂_tQ φ (tegap.gap.density)
        from tegap.gap.assemble import embed, mass

        dens = density.build(m, gmesh, cb, db, dbe, quad, ends, lay)
        Mq = embed(skfem.asm(mass, cb), lay.Q, lay.Q, lay.n)
        ops = replace(ops, M=(ops.M + Mq).tocsr())
    return GapProblem(
        case=case,
        model=MaterialModel(m),
        mesh=gmesh,
        order=k,
        layout=lay,
        ops=ops,
        quad=quad,
        ends=ends,
        nodal=quad if cbn is cb else point_set(cbn, dbn, lay, tbasis=tbn),
        tbasis=tb,
        sq=sq,
        se=_scales(m, _inward(ends)),
        drive=DriveSignal.from_config(case.drive, scale),
        control=case.drive.control,
        wall_mass=float(case.drive.wall_mass),
        theta_wall=(m.meso.wall_T_m.lower, m.meso.wall_T_m.upper),
        acc_names=acc,
        sources=sources,
        cbasis=cb,
        dbasis=db,
        dens=dens,
        mids=mids,
        sm=_scales(m, mids.y) if mids is not None else None,
    )


# |γ̇| below this fraction of the drive's rate scale is round-off (no flow, no band)
ROUND_OFF_RATE = 1e-9


def no_flow_rate(P: GapProblem) -> float:
    """max|γ̇| at or below which a frame has no flow (history.csv band_width 0, no band events):
    max(ROUND_OFF_RATE, rtol)·rate_scale, the floor `tegap.analysis.band` uses (rtol·S). Rates within
    the integrator's relative error of the drive's rate are its noise: with 1e-9·S alone a creep at rest
    under Σ/η = 2, rtol 1e-7, had a 'band' of 5.0 where the tolerance-level γ̇ ~ 2e-9 peaked."""
    return max(ROUND_OFF_RATE, float(P.case.time.rtol)) * rate_scale(P)


def rate_scale(P: GapProblem) -> float:
    """The drive's shear-rate scale: max V/(2L) under rate control, max Σ/η under stress control; with
    no drive the rate the initial stress K·max|ε(0)| drives (QA 13b: a stopped gap had the scale 0, so
    round-off rates counted as flow and the band-edge roots chased noise: a relaxation written in h and
    mm failed at h = 4e-15, and the step counts depended on the length unit)."""
    mag = P.drive.magnitude()
    if P.control == "rate":
        scale = mag / (2.0 * P.mesh.L)
    else:
        scale = _stress_rate(P, mag)
    if not (math.isfinite(scale) and scale > 0):
        scale = _stress_rate(P, float(P.model.K) * profile_max(P.case.initial.eps_e))
    return scale if math.isfinite(scale) else 0.0


def _stress_rate(P: GapProblem, sigma: float) -> float:
    """The shear rate a stress drives: σ/η, or the elastic wave's σ/√(ρK)/(2L) without η."""
    eta = P.model.material.eta
    if eta > 0:
        return sigma / eta
    rho, K = float(P.model.material.rho), float(P.model.K)
    return sigma / math.sqrt(rho * K) / (2.0 * P.mesh.L) if rho > 0 and K > 0 else 0.0


def layout_signature(P: GapProblem) -> str:
    """A short hash of where every unknown sits in y (`tegap.gap.spaces.Layout`). Checkpoints record it;
    `tegap.run` refuses to resume a state written with another layout (another tegap version, or a
    discretisation that changed), which would otherwise be read as garbage of the right length."""
    lay = P.layout
    h = hashlib.sha1(f"n={lay.n};".encode())
    parts = {"v": lay.v, "theta": lay.theta, "eps": lay.eps, "eps_d": lay.eps_d, "Q": lay.Q}
    parts.update({f"acc:{k}": v for k, v in lay.acc.items()})
    parts["glob"] = np.array([lay.glob[k] for k in sorted(lay.glob)])
    for name, idx in parts.items():
        h.update(name.encode())
        h.update(np.asarray(idx, dtype=np.int64).tobytes())
    return h.hexdigest()[:16]
