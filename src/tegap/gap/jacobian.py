"""Analytic banded Jacobian J = ∂F/∂y + c_j ∂F/∂ẏ of the gap residual (`tegap.gap.residual`).

IDA runs with SUNDIALS' banded difference quotients (MODEL.md §6); this analytic form is kept for the
finite-difference check (tests) and for a custom Newton. It is assembled from the same evaluation
operators: a pointwise partial ∂f/∂u at the quadrature points becomes Eᵀ diag(w ∂f/∂u) E_u. Partials
come from `MaterialModel` (stress, d(1/τ)/dθ, θ reaction) and `tegap.model.strain.jacobian`; the
energy densities' partials (D_el = 2g(σ^eε + σ^e_11ε_d), D_m = βhθ, 2η(1−h)γ̇², sK′θ̇) are written here.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from tegap.gap.residual import Residual, point_fields
from tegap.model import strain


def _d(x) -> sp.dia_matrix:
    return sp.diags(np.asarray(x, dtype=float))


def jacobian(R: Residual, t: float, y: np.ndarray, yp: np.ndarray, cj: float) -> sp.csr_matrix:
    """The Jacobian of R.evaluate at (t, y, ẏ) as a sparse (banded) matrix."""
    P = R.P
    if P.mobile:
        raise NotImplementedError("analytic Jacobian of a mobile ρ₂: see tegap.gap.density")
    q, m, lay = P.quad, P.model, P.layout
    n = lay.n
    ypm = R.modified_rates(t, yp)
    f = point_fields(P, q, P.sq, y)
    gd, th, e, ed, st, g, dg = (f[k] for k in ("gd", "th", "e", "ed", "st", "g", "dg"))
    Ed = q.Ed if q.Ed is not None else sp.csr_matrix((len(gd), n))
    hdV = 0.5 * q.dV
    sj = strain.jacobian(e, ed, gd, g, R.corot)
    qn = P.nodal
    gdn, thn = 0.5 * (qn.dV @ y), qn.T @ y
    hdVn = 0.5 * qn.dV
    _, dre_th, dre_gd = m.theta_local(thn, gdn)

    # columns of ẏ that the residual overrides (Dirichlet rows take their rate from the drive)
    fixed = [R.v0] + ([R.vL] if P.control == "rate" else []) + [i for i, _, _ in R.theta_dir]
    keep = np.ones(n)
    keep[fixed] = 0.0
    Mcol = P.ops.M @ _d(keep)

    J0 = cj * Mcol + P.ops.K
    J0 = J0 + q.dV_T @ (_d(st["s_e"]) @ q.E + _d(st["s_d"]) @ Ed + _d(st["s_th"]) @ q.T)
    J0 = J0 - q.E_T @ (
        _d(sj["e_e"]) @ q.E + _d(sj["e_d"]) @ Ed + _d(sj["e_gd"]) @ hdV + _d(sj["e_g"] * dg) @ q.T
    )
    if R.corot:
        J0 = J0 - q.Ed_T @ (
            _d(sj["d_e"]) @ q.E
            + _d(sj["d_d"]) @ Ed
            + _d(sj["d_gd"]) @ hdV
            + _d(sj["d_g"] * dg) @ q.T
        )
    J0 = (J0 - qn.T_T @ (_d(dre_th) @ qn.T + _d(dre_gd) @ hdVn)).tocsr()

    rows: dict[int, sp.csr_matrix] = {}

    def unit(i: int, val: float = 1.0) -> sp.csr_matrix:
        return sp.csr_matrix(([val], ([0], [i])), shape=(1, n))

    rows[R.v0] = unit(R.v0)
    row_L = J0[R.vL]
    drive = float(P.drive.value(t))
    if P.control == "rate":
        rows[R.vL] = unit(R.vL)
        dpower = drive * row_L
        power = drive * float(R.evaluate(t, y, yp)[1]["sigma_L"])
    else:
        rows[R.vL] = row_L + unit(R.vL, cj * P.wall_mass)
        dpower = unit(R.vL, drive)
        power = float(y[R.vL]) * drive
    flux_rows = {}
    for i, _, name in R.theta_dir:
        flux_rows[name] = R.half_A * J0[i]
        rows[i] = unit(i)

    # element-sum operator: (ne × points) with the quadrature weights
    ne, nq = q.ne, q.nq
    S = sp.csr_matrix(
        (q.w, (np.repeat(np.arange(ne), nq), np.arange(ne * nq))), shape=(ne, ne * nq)
    )
    nqn = qn.nq
    Sn = sp.csr_matrix(
        (qn.w, (np.repeat(np.arange(ne), nqn), np.arange(ne * nqn))), shape=(ne, ne * nqn)
    )
    sig, sig_d = st["sig"], st["sig_d"]
    s_e, s_d, sd_d, s_th, sd_th = st["s_e"], st["s_d"], st["sd_d"], st["s_th"], st["sd_th"]
    acc_blocks: dict[str, sp.csr_matrix] = {}
    acc_blocks["dissipated_elastic"] = S @ (
        _d(2 * g * (s_e * e + sig + s_d * ed)) @ q.E
        + _d(2 * g * (s_d * e + sd_d * ed + sig_d)) @ Ed
        + _d(2 * dg * (sig * e + sig_d * ed) + 2 * g * (s_th * e + sd_th * ed)) @ q.T
    )
    T1 = m.material.meso.T1
    if T1 is None:
        dhth = np.ones_like(thn)
    else:
        dhth = (thn * thn + 2 * thn * T1 * T1) / (thn + T1 * T1) ** 2
    acc_blocks["dissipated_meso"] = Sn @ (_d(m.beta * dhth) @ qn.T)
    if "heating_lost" in lay.acc:
        h = thn / (thn + T1 * T1)
        dh = T1 * T1 / (thn + T1 * T1) ** 2
        acc_blocks["heating_lost"] = Sn @ (
            _d(-2 * m.eta * dh * gdn * gdn) @ qn.T + _d(4 * m.eta * (1 - h) * gdn) @ hdVn
        )
    if "aging_source" in lay.acc:
        _, dK = m.modulus(th, P.sq.K)
        el = m.material.elasticity
        d2K = -el.alpha / el.T1**2 * dK
        thdot = q.T @ ypm
        s = e * e + ed * ed
        acc_blocks["aging_source"] = S @ (
            _d(2 * e * dK * thdot) @ q.E
            + _d(2 * ed * dK * thdot) @ Ed
            + _d(s * d2K * thdot) @ q.T
            + cj * (_d(s * dK) @ q.T @ _d(keep))
        )
    if "dissipated_strain_diffusion" in lay.acc:
        i = R.sd_idx
        ae = P.ops.Adg @ y
        c = 2.0 * R.D_e * R.sd_K
        sel = sp.csr_matrix(
            (np.ones(len(i)), (R.sd_owner, np.arange(len(i)))), shape=(P.mesh.n_elements, len(i))
        )
        Pi = sp.csr_matrix((np.ones(len(i)), (np.arange(len(i)), i)), shape=(len(i), n))
        acc_blocks["dissipated_strain_diffusion"] = sel @ (
            _d(c * ae[i]) @ Pi + _d(c * y[i]) @ (Pi @ P.ops.Adg)
        )

    J = J0.tolil()
    for i, row in rows.items():
        J[i] = row
    for name, idx in lay.acc.items():
        block = (-acc_blocks[name]).tolil()
        for k, r in enumerate(idx):
            J[r] = block[k]
            J[r, r] = J[r, r] + cj
    gl = lay.glob
    J[gl["work"]] = -dpower + unit(gl["work"], cj)
    J[gl["work_abs"]] = -np.sign(power) * dpower + unit(gl["work_abs"], cj)
    for name in ("flux_lower", "flux_upper"):
        base = unit(gl[name], cj)
        J[gl[name]] = base - flux_rows[name] if name in flux_rows else base
    J[gl["E0"]] = unit(gl["E0"], cj)
    return J.tocsr()


def half_bandwidths(J: sp.spmatrix) -> tuple[int, int]:
    """(lower, upper) half-bandwidths of a sparse matrix."""
    c = sp.coo_matrix(J)
    c = sp.coo_matrix((c.data[c.data != 0], (c.row[c.data != 0], c.col[c.data != 0])), c.shape)
    if c.nnz == 0:
        return 0, 0
    d = c.row - c.col
    return int(max(d.max(), 0)), int(max(-d.min(), 0))


def banded(J: sp.spmatrix, lband: int, uband: int) -> np.ndarray:
    """LAPACK banded storage ab[uband + i − j, j] = J[i, j] (scipy.linalg.solve_banded)."""
    c = sp.coo_matrix(J)
    ab = np.zeros((lband + uband + 1, J.shape[1]))
    ab[uband + c.row - c.col, c.col] = c.data
    return ab
