"""The DAE residual F(t, y, ẏ) = M ẏ + K y − f(y) of the gap problem (MODEL.md §2, §5).

Rows (weak forms in `tegap.gap.assemble`):
    v:  ∫ρ ∂_tv φ + ∫(σ^e + ηγ̇) ∂_yφ − ∫ s_v φ = [σφ]₀ᴸ                       (Eq. (1))
    ε:  ∫∂_tε ψ − ∫[γ̇(1 − 2ε_d) − ε/τ(θ)]ψ + D_e a_DG(ε, ψ) = 0             (Eq. (12); (3a))
    ε_d: ∫∂_tε_d ψ − ∫[2γ̇ε − ε_d/τ(θ)]ψ + D_e a_DG(ε_d, ψ) = 0
    θ:  ∫∂_tθ φ + D∫∂_yθ ∂_yφ + ∫ r_m h(θ)(θ − f²γ̇²) φ = wall flux            (Eq. (6)/(8), (41))
Walls: v(0) = 0; rate control v(L) = V(t) (algebraic rows, ∂_t v there taken from the drive);
stress control σ(L) = Σ(t) natural, with wall mass m_w ∂_tV = Σ − σ(L); prescribed T_m: θ = T_m² rows.
The wall stress σ(L) is the consistent reaction (the v(L) row before it is replaced), so the discrete
power balance holds to round-off. Energy accumulators (MODEL.md §2.7, docs/ARCHITECTURE.md):
The θ mass and reaction use the point set `P.nodal` (P1: the Gauss quadrature, consistent mass, unless
the healing length is unresolved; P2: the Gauss–Lobatto points, lumped mass, see
`tegap.gap.spaces.lobatto`; a local θ at P2 is DG P2 on the same points), and so do E_m and the
meso terms. Accumulators:
    ∂_t q = ∫ D per term (over each element for the banded difference quotients, over the gap
    for the analytic Newton),  ∂_t W = V σ(L),  ∂_t Q_wall = ½A · (θ-row reaction).
All pointwise physics comes from `MaterialModel` at the quadrature points.
A mobile ρ₂ (`tegap.gap.density`) adds the cumulative-mass rows ∫∂_tQ φ + M∫μ₂∂_yφ = 0 with
Q(0) = 0, Q(L) = mass, evaluates K(ρ₂), λ(ρ₂) from the current ρ₂ = ∂_yQ (`P.scales`), and adds
E_ρ = ∫w₀ + ½k_ρ(∂ρ₂)² to the energy and ∫M(∂_yμ₂)² to the dissipation.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from tegap.gap import density
from tegap.gap.problem import GapProblem
from tegap.gap.spaces import PointSet
from tegap.model import strain


class FieldError(FloatingPointError):
    """A non-finite unknown met in the residual: which one."""

    def __init__(self, index: int, t: float) -> None:
        self.index = index
        self.t = t
        super().__init__(f"non-finite unknown {index} at t = {t}")


def point_fields(P: GapProblem, ps: PointSet, sc, y: np.ndarray) -> dict:
    """γ̇, θ, ε, ε_d, σ^e (dict of model.stress), 1/τ and d(1/τ)/dθ at the points of `ps`."""
    gd = 0.5 * (ps.dV @ y)
    th = ps.T @ y
    e = ps.E @ y
    ed = ps.Ed @ y if ps.Ed is not None else np.zeros_like(e)
    st = P.model.stress(e, ed, th, sc.K)
    g, dg = P.model.inv_tau(th, sc.lam)
    return {"gd": gd, "th": th, "e": e, "ed": ed, "st": st, "g": g, "dg": dg}


def _block_inverse(M: sp.csr_matrix, blocks: np.ndarray) -> sp.csr_matrix:
    """M⁻¹ of a block-diagonal M (each row of `blocks` one block's indices; together all of them)."""
    nb, m = blocks.shape
    if np.unique(blocks).size != M.shape[0] or blocks.size != M.shape[0]:
        raise AssertionError("the strain blocks do not cover the strain unknowns once")
    r = np.repeat(blocks, m, axis=1).ravel()
    c = np.tile(blocks, (1, m)).ravel()
    dense = np.asarray(M[r, c]).reshape(nb, m, m)
    if abs(abs(M).sum() - np.abs(dense).sum()) > 1e-12 * abs(M).sum():
        raise AssertionError("the strain mass is not block-diagonal by element")
    return sp.csr_matrix((np.linalg.inv(dense).ravel(), (r, c)), shape=M.shape)


class Residual:
    """Callable residual for IDA (`res` filled in place), plus the wall diagnostics it computes."""

    def __init__(self, P: GapProblem) -> None:
        self.P = P
        # the wall drive as the current integrator leg sees it (`Stepper.run` sets P.drive.until(leg
        # end): its left limit at the leg's end, so the leg's last step does not see the next value)
        self.drive = P.drive
        lay = P.layout
        self.v0, self.vL = lay.v_lower, lay.v_upper
        self.theta_dir = [
            (int(lay.theta_nodes[0 if k == 0 else -1]), tw * tw, name)
            for k, (tw, name) in enumerate(zip(P.theta_wall, ("flux_lower", "flux_upper")))
            if tw is not None
        ]
        self.half_A = 0.5 * P.model.capacity
        self.corot = P.model.corotational
        self.D_e = float(P.model.material.strain_diffusion)
        if self.D_e > 0:
            idx = np.concatenate([lay.eps, lay.eps_d])
            owner = np.empty(P.dbasis.N, dtype=int)
            for i in range(P.dbasis.element_dofs.shape[0]):
                owner[P.dbasis.element_dofs[i]] = np.arange(P.mesh.n_elements)
            self.sd_idx = idx
            self._strain_diffusion_operators()
        self.q_dir = [P.dens.q0, P.dens.qL] if P.mobile else []
        # stacked operators: one mat-vec to the points, one back to the rows (docs: module docstring)
        q, qn = P.quad, P.nodal
        self._nodal_is_quad = qn is q
        self._npt = q.ne * q.nq
        fwd = [q.dV, q.T, q.E] + ([q.Ed] if q.Ed is not None else [])
        if not self._nodal_is_quad:
            fwd += [qn.dV, qn.T]
        self._fwd = sp.vstack(fwd).tocsr()
        bwd = [P.ops.M, P.ops.K, q.dV_T, -q.E_T] + ([-q.Ed_T] if self.corot else [])
        self._bwd = sp.hstack(bwd + [-qn.T_T]).tocsr()
        self._buf = np.zeros(self._bwd.shape[1])  # reused by every evaluation
        self.last: dict = {}  # wall diagnostics of the latest evaluation (sigma_L)
        self.calls = 0  # residual evaluations requested by IDA (one per Newton iteration)

    # ------------------------------------------------------------------ pieces
    def modified_rates(self, t: float, yp: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """ẏ with the Dirichlet rows' rates taken from the drive (v(0): 0, v(L): V′(t), θ: 0);
        written into `out` if given."""
        if out is None:
            ypm = np.array(yp, dtype=float, copy=True)
        else:
            ypm = out
            ypm[...] = yp
        ypm[self.v0] = 0.0
        if self.P.control == "rate":
            ypm[self.vL] = self.drive.rate(t)
        for i, _, _ in self.theta_dir:
            ypm[i] = 0.0
        for i in self.q_dir:
            ypm[i] = 0.0
        return ypm

    def fields(self, y: np.ndarray, sq) -> tuple[dict, np.ndarray, np.ndarray]:
        """`point_fields` at the main quadrature by one stacked mat-vec (σ^e, 1/τ without partials),
        plus γ̇ and θ at the nodal points (the same arrays for P1, whose nodal set is the quadrature)."""
        P = self.P
        u = self._fwd @ y
        npt = self._npt
        gd = 0.5 * u[:npt]
        th = u[npt : 2 * npt]
        e = u[2 * npt : 3 * npt]
        k = 3
        if P.quad.Ed is not None:
            ed = u[3 * npt : 4 * npt]
            k = 4
        else:
            ed = np.zeros_like(e)
        if self._nodal_is_quad:
            gdn, thn = gd, th
        else:
            nn = P.nodal.ne * P.nodal.nq
            o = k * npt
            gdn = 0.5 * u[o : o + nn]
            thn = u[o + nn : o + 2 * nn]
        st = P.model.stress(e, ed, th, sq.K, partials=False)
        g, _ = P.model.inv_tau(th, sq.lam, derivative=False)
        f = {"gd": gd, "th": th, "e": e, "ed": ed, "st": st, "g": g}
        return f, gdn, thn

    def evaluate(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, dict]:
        """The residual and the wall diagnostics (σ(L), power in, wall heat fluxes)."""
        P = self.P
        q, m, lay = P.quad, P.model, P.layout
        if not np.isfinite(y).all():
            raise FieldError(int(np.argmin(np.isfinite(y))), t)
        n = lay.n
        buf = self._buf  # the stacked vector [ẏ, y, σ^e, ε-rates, (ε_d-rates,) θ-reaction]
        ypm = self.modified_rates(t, yp, out=buf[:n])
        buf[n : 2 * n] = y
        sq = P.scales(q, y)
        f, gdn, thn = self.fields(y, sq)
        gd, th, e, ed, st, g = f["gd"], f["th"], f["e"], f["ed"], f["st"], f["g"]
        re, rd = strain.rates(e, ed, gd, g, self.corot)
        qn = P.nodal  # θ mass/reaction quadrature (Gauss for P1, lumped Gauss–Lobatto for P2)
        reac, _, _ = m.theta_local(thn, gdn, derivatives=False)
        s = None
        if P.sources is not None:
            s = P.sources(t, q.y)
            re = re + s.get("eps", 0.0)
            rd = rd + s.get("eps_d", 0.0)
            if "theta" in s:
                reac = reac + P.sources(t, qn.y)["theta"]
        o = 2 * n
        for part in [st["sig"], re] + ([rd] if self.corot else []) + [reac]:
            buf[o : o + len(part)] = part
            o += len(part)
        r = self._bwd @ buf
        if s is not None and "v" in s:
            r -= q.V_T @ s["v"]
        mu2 = None
        if P.mobile:
            mu2 = density.residual_rows(P, r, y, f, s.get("Q") if s is not None else None)

        # walls
        sigma_L = float(r[self.vL])
        drive = float(self.drive.value(t))
        if P.control == "rate":
            r[self.vL] = y[self.vL] - drive
            power = drive * sigma_L
        else:
            r[self.vL] += P.wall_mass * yp[self.vL] - drive
            power = float(y[self.vL]) * drive
        r[self.v0] = y[self.v0]
        fluxes = {"flux_lower": 0.0, "flux_upper": 0.0}
        for i, val, name in self.theta_dir:
            fluxes[name] = self.half_A * float(r[i])
            r[i] = y[i] - val

        # energy accumulators: ∂_t q = ∫_e D per element, or ∫ D over the gap (Layout.acc_per_element)
        diss = m.dissipation(e, ed, th, gd, sq.K, sq.lam, stress=st, g=g)
        acc = lay.acc
        pe = lay.acc_per_element

        def rate_of(name, value):
            idx = acc[name]
            r[idx] = yp[idx] - value

        rate_of("dissipated_elastic", q.accumulate(diss["elastic"], pe))
        dn = diss if self._nodal_is_quad else m.meso_dissipation(thn, gdn)
        rate_of("dissipated_meso", qn.accumulate(dn["meso"], pe))
        if "heating_lost" in acc:
            rate_of("heating_lost", qn.accumulate(dn["heating_lost"], pe))
        if "aging_source" in acc:
            src = m.aging_source(e, ed, th, q.T @ ypm, sq.K)
            rate_of("aging_source", q.accumulate(src, pe))
        if "dissipated_strain_diffusion" in acc:
            rate_of("dissipated_strain_diffusion", self.strain_diffusion_power(y, st))
        if "dissipated_density" in acc:
            per = density.dissipation_per_element(P, mu2, ypm)
            rate_of("dissipated_density", per if pe else float(np.sum(per)))
        gl = lay.glob
        r[gl["work"]] = yp[gl["work"]] - power
        r[gl["work_abs"]] = yp[gl["work_abs"]] - abs(power)
        r[gl["flux_lower"]] = yp[gl["flux_lower"]] - fluxes["flux_lower"]
        r[gl["flux_upper"]] = yp[gl["flux_upper"]] - fluxes["flux_upper"]
        r[gl["E0"]] = yp[gl["E0"]]
        self.last["sigma_L"] = sigma_L
        return r, {"sigma_L": sigma_L, "power": power, "drive": drive, **fluxes}

    def _strain_diffusion_operators(self) -> None:
        """z = M_s⁻¹(D_e k̄ a_DG y) at the points, built once: M_s the strain block of M (DG:
        element blocks, inverted one by one), D_e k̄ a_DG the strain rows of K (no other term there;
        k̄ the modulus-weighted rows' element mean, else 1). See `strain_diffusion_power`."""
        P, lay = self.P, self.P.layout
        q, idx = P.quad, self.sd_idx
        n, k = lay.n, len(idx)
        rows = P.ops.K[idx].tocsr()
        local = P.dbasis.element_dofs.T  # (elements, dofs per element) in DG numbering
        blocks = [local] + ([local + len(lay.eps)] if len(lay.eps_d) else [])
        Minv = _block_inverse(P.ops.M[idx][:, idx].tocsr(), np.concatenate(blocks))
        Z = (sp.csr_matrix((np.ones(k), (idx, np.arange(k))), shape=(n, k)) @ Minv @ rows).tocsr()
        self.sd_Ez = (q.E @ Z).tocsr()
        self.sd_Edz = (q.Ed @ Z).tocsr() if q.Ed is not None else None

    def strain_diffusion_power(self, y: np.ndarray, stress: dict) -> np.ndarray | float:
        """The power of +D_e∂²ε against the elastic energy, per accumulator (element, or the gap).

        The strain rows are M_s ε̇ = … − D_e k̄ a_DG ε, so the term's share of dE_el/dt = Σ_i
        (∂E_el/∂ε_i) ε̇_i is −bᵀM_s⁻¹(D_e k̄ a_DG y), b_i = ∫ ∂w/∂ε ψ_i (∂w/∂ε = 2σ^e, ∂w/∂ε_d = 2σ^e_11,
        MODEL.md §2.3): −∫ (2σ^e z_ε + 2σ^e_11 z_d) with z = M_s⁻¹(D_e k̄ a_DG y) at the points. With K
        constant in an element, M_s⁻¹b = 2Kε and this is the linear form 2D_e K ε a_DG(ε); quartic and
        aging elasticity need the general one (QA 10a: with 2Kε the budget was 3.8e-5 / −1.4e-5 off at
        any mesh and tolerance)."""
        f = 2.0 * stress["sig"] * (self.sd_Ez @ y)
        if self.sd_Edz is not None:
            f += 2.0 * stress["sig_d"] * (self.sd_Edz @ y)
        return self.P.quad.accumulate(f, self.P.layout.acc_per_element)

    def __call__(self, t: float, y: np.ndarray, yp: np.ndarray, res: np.ndarray) -> None:
        r, _ = self.evaluate(t, y, yp)
        res[:] = r
        self.calls += 1

    # ------------------------------------------------------------------ energy
    def energies(self, y: np.ndarray) -> dict:
        """E_kin = ½ρ vᵀM v + ½m_wV², E_el = ∫w_el, E_m = ∫½Aθ (MODEL.md §2.7), E_ρ (mobile ρ₂)."""
        P = self.P
        q = P.quad
        sq = P.scales(q, y)
        f = point_fields(P, q, sq, y)
        v = y
        # vᵀMv by a product and a sum, not a BLAS dot (see `tegap.gap.spaces.PointSet.integral`)
        vMv = float(np.sum(v * (P.ops.Mv @ v)))
        e_kin = 0.5 * P.rho * vMv + 0.5 * P.wall_mass * float(y[self.vL]) ** 2
        e_el = float(np.sum(q.w * P.model.elastic_energy(f["e"], f["ed"], f["th"], sq.K)))
        e_m = float(np.sum(P.nodal.w * P.model.meso_energy(P.nodal.T @ y)))
        out = {"E_kin": e_kin, "E_el": e_el, "E_m": e_m, "E": e_kin + e_el + e_m}
        if P.mobile:
            out["E_rho"] = density.energy(P, y)
            out["E"] += out["E_rho"]
        return out

    def budget(self, y: np.ndarray) -> dict:
        """Every term of the energy budget and its relative residual (docs/ARCHITECTURE.md)."""
        P = self.P
        lay = P.layout
        en = self.energies(y)
        terms = {name: float(np.sum(y[idx])) for name, idx in lay.acc.items()}
        gl = lay.glob
        work = float(y[gl["work"]])
        heat = float(y[gl["flux_lower"]] + y[gl["flux_upper"]])
        E0 = float(y[gl["E0"]])
        sign = {
            "dissipated_elastic": -1.0,
            "dissipated_meso": -1.0,
            "heating_lost": -1.0,
            "dissipated_strain_diffusion": -1.0,
            "dissipated_density": -1.0,
            "aging_source": 1.0,
        }
        balance = work + heat + sum(sign[k] * v for k, v in terms.items())
        absolute = en["E"] - E0 - balance
        dissipated = sum(v for k, v in terms.items() if sign[k] < 0)
        scale = max(
            abs(E0),
            abs(en["E"]),
            float(y[gl["work_abs"]]) + abs(heat),
            abs(dissipated),
            abs(terms.get("aging_source", 0.0)),
        )
        absolute = float(absolute)
        rel = absolute / scale if scale > 0 else 0.0
        return {
            "residual": rel,
            "residual_abs": absolute,
            "work_in": work,
            "work_abs": float(y[gl["work_abs"]]),
            "wall_heat_in": heat,
            **terms,
            **en,
            "E0": E0,
        }
