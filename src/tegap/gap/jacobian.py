"""Analytic Jacobian J = ∂F/∂y + c_j ∂F/∂ẏ of the gap residual (`tegap.gap.residual`), as a plan.

Every non-constant block of J has the form Lᵀ diag(d) R: a fixed evaluation operator R (unknowns →
quadrature points), a pointwise partial d = ∂f/∂u from `MaterialModel` / `tegap.model.strain`, and a
fixed weighted transpose L (points → rows), e.g. the momentum row's ∂σ^e/∂ε block is
∫ (∂σ^e/∂ε) ψ ∂_yφ = dV_Tᵀ diag(s_e) E. `JacobianPlan` multiplies these products out *once* into
triplets (row, column, coefficient, point) and stores them per destination slot in two sparse
matrices Gy, Gp (∂F/∂y, ∂F/∂ẏ): a Jacobian evaluation is then one concatenation of the pointwise
partials d and two mat-vecs — no sparse products, no re-assembly.

Row replacements of the residual are part of the plan: Dirichlet rows (v(0), v(L) under rate control,
prescribed θ) become unit rows; the wall power ∂_tW = Vσ(L) copies the v(L) row of the un-replaced
Jacobian (times −V), the wall heat flux ∂_tQ = ½A·(θ-row reaction) copies the θ row (times −½A);
energy accumulators get −∫ ∂D/∂u (D_el = 2g(σ^eε + σ^e_11ε_d), D_m = βhθ, the lost heating
2η(1−h)γ̇², the aging source s K′θ̇, the strain-diffusion power 2D_eKε·a_DGε).

`jacobian(R, t, y, ẏ, c_j)` returns a scipy CSR matrix (slots = the unique entries; checked against
finite differences in the tests); `tegap.gap.newton` gives the plan a destination map whose slots are
the places in LAPACK band storage of IDA's Newton matrix. A mobile ρ₂ (`tegap.gap.density`) is not
covered: it has banded difference quotients instead (`tegap.gap.fd_newton`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from tegap.gap.residual import Residual, point_fields
from tegap.model import strain


def product_triplets(L: sp.spmatrix, Rm: sp.spmatrix):
    """Triplets of L diag(d) R for any d: (rows, cols, coef, point) with value coef·d[point].

    L is (rows × points), R (points × columns); every pair of a nonzero in column p of L and one in
    row p of R gives one triplet."""
    Lc = sp.csc_matrix(L)
    Lc.sum_duplicates()
    Rr = sp.csr_matrix(Rm)
    Rr.sum_duplicates()
    cl = np.diff(Lc.indptr)
    cr = np.diff(Rr.indptr)
    if len(cl) and cl.min() == cl.max() and cr.min() == cr.max():
        return _uniform_product_triplets(Lc, Rr, int(cl[0]), int(cr[0]))
    return _general_product_triplets(Lc, Rr, cl, cr)


def _uniform_product_triplets(Lc: sp.csc_matrix, Rr: sp.csr_matrix, cl: int, cr: int):
    """`product_triplets` when every column of L has cl nonzeros and every row of R cr (the same
    element at every point), by broadcasting over (points, cl, cr): the general path's triplets in
    its order, without its per-triplet integer division and modulo."""
    npts = len(Lc.indptr) - 1
    Li = Lc.indptr[:-1, None] + np.arange(cl)  # (points, cl): L's nonzeros of each point
    Ri = Rr.indptr[:-1, None] + np.arange(cr)
    shape = (npts, cl, cr)
    i32 = np.int32
    rows = np.broadcast_to(Lc.indices[Li].astype(i32)[:, :, None], shape).ravel()
    cols = np.broadcast_to(Rr.indices[Ri].astype(i32)[:, None, :], shape).ravel()
    coef = (Lc.data[Li][:, :, None] * Rr.data[Ri][:, None, :]).ravel()
    point = np.broadcast_to(np.arange(npts, dtype=i32)[:, None, None], shape).ravel()
    return rows, cols, coef, point


def _general_product_triplets(Lc: sp.csc_matrix, Rr: sp.csr_matrix, cl, cr):
    """`product_triplets` for any nonzero counts cl (per column of L) and cr (per row of R)."""
    cnt = cl * cr
    total = int(cnt.sum())
    point = np.repeat(np.arange(len(cnt)), cnt)
    start = np.cumsum(cnt) - cnt
    k = np.arange(total) - np.repeat(start, cnt)
    crp = np.repeat(cr, cnt)
    ia = Lc.indptr[point] + k // np.maximum(crp, 1)
    jb = Rr.indptr[point] + k % np.maximum(crp, 1)
    i32 = np.int32
    return (
        Lc.indices[ia].astype(i32, copy=False),
        Rr.indices[jb].astype(i32, copy=False),
        Lc.data[ia] * Rr.data[jb],
        point.astype(i32),
    )


def _unique_entries(rows: np.ndarray, cols: np.ndarray, n: int, near: int = 64):
    """Unique (row, column) pairs and each triplet's index among them. Entries within `near` of the
    diagonal (all of them in tegap's layout) are numbered by a linear-time lookup of their band
    position; any others by sorting."""
    d = rows - cols
    is_near = np.abs(d) <= near
    all_near = bool(is_near.all())
    dn, cn = (d, cols) if all_near else (d[is_near], cols[is_near])
    kl = int(max(dn.max(initial=0), 0))
    ku = int(max(-dn.min(initial=0), 0))
    ld = kl + ku + 1
    pos = (ku + dn) + cn * ld
    mark = np.zeros(ld * n, dtype=bool)
    mark[pos] = True
    band_u = np.flatnonzero(mark)
    number = np.cumsum(mark, dtype=np.int64) - 1
    if all_near:
        return band_u % ld - ku + band_u // ld, band_u // ld, number[pos]
    inv = np.empty(len(rows), dtype=np.int64)
    inv[is_near] = number[pos]
    far_u, far_inv = np.unique(rows[~is_near] * n + cols[~is_near], return_inverse=True)
    inv[~is_near] = len(band_u) + far_inv
    cu = np.concatenate([band_u // ld, far_u % n])
    ru = np.concatenate([band_u % ld - ku + band_u // ld, far_u // n])
    return ru, cu, inv


def _csc(pieces: list[tuple], n_rows: int, n_cols: int) -> sp.csc_matrix:
    """The matrix of the triplets (rows, values, columns) of `pieces`, built column by column:
    the columns are non-decreasing across the pieces in the plan's order, so no sort is needed
    (checked; sorted stably otherwise). Duplicate entries are kept: a product sums them."""
    if not pieces:
        return sp.csc_matrix((n_rows, n_cols))
    rows = np.concatenate([p[0] for p in pieces])
    vals = np.concatenate([p[1] for p in pieces])
    cols = np.concatenate([p[2] for p in pieces])
    if len(cols) > 1 and np.any(cols[1:] < cols[:-1]):
        order = np.argsort(cols, kind="stable")
        rows, vals, cols = rows[order], vals[order], cols[order]
    indptr = np.zeros(n_cols + 1, dtype=np.int64)
    np.cumsum(np.bincount(cols, minlength=n_cols), out=indptr[1:])
    return sp.csc_matrix((vals, rows, indptr), shape=(n_rows, n_cols))


def _const_triplets(A: sp.spmatrix):
    c = sp.coo_matrix(A)
    c.sum_duplicates()
    return c.row.astype(np.int32), c.col.astype(np.int32), c.data


def _d(x) -> sp.dia_matrix:
    return sp.diags(np.asarray(x, dtype=float))


def _rows_to(S: sp.spmatrix, rows: np.ndarray, n: int) -> sp.csr_matrix:
    """Re-index the rows of S (k → rows[k]) in an n-row matrix."""
    c = sp.coo_matrix(S)
    return sp.csr_matrix((c.data, (rows[c.row], c.col)), shape=(n, S.shape[1]))


@dataclass
class _Group:
    """Triplets of one pointwise partial `key` (None: constant) in the y or ẏ part."""

    key: str | None
    part: str  # "y" or "yp"
    rows: np.ndarray
    cols: np.ndarray
    coef: np.ndarray
    point: np.ndarray | None
    npoints: int  # length of the pointwise partial (0: constant)


class JacobianPlan:
    """The Jacobian of one problem's residual as precomputed triplets (module docstring)."""

    def __init__(self, R: Residual, destination=None) -> None:
        """`destination(rows, cols) -> (slot of each triplet, number of slots)` places the values
        where the consumer wants them (`tegap.gap.newton`: straight into band storage); default:
        one slot per unique (row, column) entry, `self.rows`, `self.cols`."""
        P = R.P
        if P.mobile:
            raise ValueError("no analytic Jacobian for a mobile ρ₂ (tegap.gap.density)")
        self.R = R
        self.P = P
        q, lay = P.quad, P.layout
        qn = P.nodal
        n = lay.n
        self.n = n
        Ed = q.Ed
        hdV, hdVn = 0.5 * q.dV, 0.5 * qn.dV
        fixed = [R.v0] + ([R.vL] if P.control == "rate" else []) + [i for i, _, _ in R.theta_dir]
        keep = np.ones(n)
        keep[fixed] = 0.0
        self.keep = keep
        groups: list[_Group] = []

        def prod(key, L, Rm, part="y"):
            r, c, k, p = product_triplets(L, Rm)
            groups.append(_Group(key, part, r, c, k, p, Rm.shape[0]))

        def const(A, part):
            r, c, k = _const_triplets(A)
            groups.append(_Group(None, part, r, c, k, None, 0))

        # ---- the un-replaced Jacobian J0 (momentum, strain, θ rows; mass and stiffness)
        const(P.ops.K, "y")
        const(P.ops.M @ _d(keep), "yp")
        prod("s_e", q.dV_T, q.E)
        prod("s_th", q.dV_T, q.T)
        prod("-e_e", q.E_T, q.E)
        prod("-e_gd", q.E_T, hdV)
        prod("-e_g", q.E_T, q.T)
        if Ed is not None:
            prod("s_d", q.dV_T, Ed)
            prod("-e_d", q.E_T, Ed)
            prod("-d_e", q.Ed_T, q.E)
            prod("-d_d", q.Ed_T, Ed)
            prod("-d_gd", q.Ed_T, hdV)
            prod("-d_g", q.Ed_T, q.T)
        prod("-re_th", qn.T_T, qn.T)
        prod("-re_gd", qn.T_T, hdVn)
        n0 = len(groups)

        # ---- energy accumulators: −∫_e ∂D/∂u, rows = the accumulator of the element (or of the gap)
        ne = P.mesh.n_elements
        na = ne if lay.acc_per_element else 1
        elem_q = np.repeat(np.arange(ne) if lay.acc_per_element else np.zeros(ne, int), q.nq)
        elem_n = np.repeat(np.arange(ne) if lay.acc_per_element else np.zeros(ne, int), qn.nq)

        def S(ps_w, elem, name):
            Se = sp.csr_matrix((ps_w, (elem, np.arange(len(elem)))), shape=(na, len(elem)))
            return _rows_to(Se, lay.acc[name], n)

        Sq = S(q.w, elem_q, "dissipated_elastic")
        prod("-del_e", Sq, q.E)
        prod("-del_th", Sq, q.T)
        if Ed is not None:
            prod("-del_d", Sq, Ed)
        prod("-dme_th", S(qn.w, elem_n, "dissipated_meso"), qn.T)
        if "heating_lost" in lay.acc:
            Sh = S(qn.w, elem_n, "heating_lost")
            prod("-hl_th", Sh, qn.T)
            prod("-hl_gd", Sh, hdVn)
        if "aging_source" in lay.acc:
            Sa = S(q.w, elem_q, "aging_source")
            prod("-ag_e", Sa, q.E)
            prod("-ag_th", Sa, q.T)
            prod("-ag_p", Sa, q.T @ _d(keep), part="yp")
            if Ed is not None:
                prod("-ag_d", Sa, Ed)
        if "dissipated_strain_diffusion" in lay.acc:  # −∫ (2σ^e z_ε + 2σ^e_11 z_d), z linear in y
            Ssd = S(q.w, elem_q, "dissipated_strain_diffusion")
            prod("-sd_e", Ssd, q.E)
            prod("-sd_th", Ssd, q.T)
            prod("-sd_z", Ssd, R.sd_Ez)
            if Ed is not None:
                prod("-sd_d", Ssd, Ed)
                prod("-sd_zd", Ssd, R.sd_Edz)

        # ---- one coefficient vector d = [1, partials in key order, runtime copies]; every triplet is
        # coef·d[index], so J's values are two sparse mat-vecs Gy d, Gp d.
        # The triplets run to 10⁷ at 10⁵ elements: int32 indices and one concatenation per array
        # (the row copies and unit rows are gathered from the groups first).
        keys: list[str] = []
        offset: dict[str, int] = {}
        D = 1
        for g in groups:
            if g.key is not None and g.key not in offset:
                offset[g.key] = D
                keys.append(g.key)
                D += g.npoints
        self._keys = keys
        self._offset = offset
        self._npoints = {g.key: g.npoints for g in groups if g.key is not None}

        # ---- row replacements (Dirichlet rows → unit rows) and row copies (wall work and heat)
        replaced = np.zeros(n, dtype=bool)
        units = [R.v0] + ([R.vL] if P.control == "rate" else []) + [i for i, _, _ in R.theta_dir]
        replaced[units] = True
        gl = lay.glob
        copies = []  # (source row of the un-replaced J0, target row, name of the runtime factor)
        if P.control == "rate":
            copies += [(R.vL, gl["work"], "-V"), (R.vL, gl["work_abs"], "-|V|")]
        copies += [(i, gl[name], "-A/2") for i, _, name in R.theta_dir]

        def didx_of(g: _Group) -> np.ndarray:
            if g.key is None:
                return np.zeros(len(g.rows), dtype=np.int32)
            return (offset[g.key] + g.point).astype(np.int32, copy=False)

        # chunks (rows, cols, coef, didx, is_yp), ordered so that within each part the coefficient
        # indices never decrease: the constant ones (index 0) first, the runtime copies last. Gy and Gp
        # are then built column by column with no sort (`_csc`).
        lead: list[tuple] = []  # index 0: constant matrices, unit rows, the wall mass
        body: list[tuple] = []  # the pointwise partials, in offset order
        tail: list[tuple] = []  # the row copies (wall work and heat) and the stress-control entries
        copy_src = {src: [] for src, _, _ in copies}  # J0 triplets of each copied row
        for k, g in enumerate(groups):
            didx = didx_of(g)
            coef = g.coef
            if k < n0:  # J0: the copies read the un-replaced coefficients; replaced rows → 0
                for src in copy_src:
                    sel = np.flatnonzero(g.rows == src)
                    copy_src[src].append((g.cols[sel], coef[sel], didx[sel], g.part == "yp"))
                hit = replaced[g.rows]
                if hit.any():  # they keep their entries with coefficient 0 (cheaper than dropping)
                    coef = np.where(hit, 0.0, coef)
            (lead if g.key is None else body).append((g.rows, g.cols, coef, didx, g.part == "yp"))
        u = np.array(units, dtype=np.int32)
        lead.append((u, u, np.ones(len(u)), np.zeros(len(u), dtype=np.int32), False))
        nxt = D
        self._copies = []
        for src, target, fac in copies:
            for cols_s, coef_s, didx_s, is_yp in copy_src[src]:
                m = len(cols_s)
                tail.append(
                    (
                        np.full(m, target, dtype=np.int32),
                        cols_s,
                        coef_s,
                        (nxt + np.arange(m)).astype(np.int32),
                        is_yp,
                    )
                )
                self._copies.append((didx_s, fac))
                nxt += m
        if P.control == "stress":  # ∂_tW = V(L)Σ: −Σ and −sign(W')Σ at (W, V(L)), (|W|, V(L))
            w = np.array([gl["work"], gl["work_abs"]], dtype=np.int32)
            tail.append(
                (
                    w,
                    np.full(2, R.vL, dtype=np.int32),
                    np.ones(2),
                    np.array([nxt, nxt + 1], dtype=np.int32),
                    False,
                )
            )
            nxt += 2
            if P.wall_mass > 0:  # m_w ∂_tV on the v(L) row
                vl = np.array([R.vL], dtype=np.int32)
                lead.append((vl, vl, np.array([P.wall_mass]), np.zeros(1, dtype=np.int32), True))
        chunks = lead + body + tail
        del lead, body, tail
        rows = np.concatenate([c[0] for c in chunks])
        cols = np.concatenate([c[1] for c in chunks])
        if destination is None:
            self.rows, self.cols, inv = _unique_entries(rows, cols, n)
            nu = len(self.rows)
        else:
            inv, nu = destination(rows, cols)
            self.rows = self.cols = None
        del rows, cols
        if max(nu, nxt) >= 2**31:
            raise ValueError(f"{n} unknowns: too many for the int32 Jacobian plan")
        inv = inv.astype(np.int32, copy=False)
        parts: dict[bool, list] = {False: [], True: []}
        start = 0
        for _, _, coef, didx, is_yp in chunks:
            parts[is_yp].append((inv[start : start + len(coef)], coef, didx))
            start += len(coef)
        del chunks, inv
        # ∂F/∂y and ∂F/∂ẏ values of the slots: Gy d, Gp d (duplicates summed by the products)
        # Gy as CSR: its product, once per Jacobian, took 22 ms in CSC form and 9 ms in CSR at 10⁵
        # P1 elements (the conversion is one counting pass)
        self.Gy, self.Gp = _csc(parts[False], nu, nxt).tocsr(), _csc(parts[True], nu, nxt)
        self._nu = nu
        self._n_base = D
        # d is rewritten in place at every evaluation: at 10⁵ P1 elements it holds 2·10⁶ numbers, and
        # building it by two concatenations took 25 ms of a 45 ms evaluation (fresh pages each time)
        self._d = np.zeros(nxt)

    # ------------------------------------------------------------------ evaluation
    def coefficients(self, t: float, y: np.ndarray, yp: np.ndarray) -> dict[str, np.ndarray]:
        """The pointwise partials the plan's groups are keyed by."""
        R, P = self.R, self.P
        q, m, lay = P.quad, P.model, P.layout
        qn = P.nodal
        ypm = R.modified_rates(t, yp)
        f = point_fields(P, q, P.sq, y)
        gd, th, e, ed, st, g, dg = (f[k] for k in ("gd", "th", "e", "ed", "st", "g", "dg"))
        sj = strain.jacobian(e, ed, gd, g, R.corot)
        gdn, thn = 0.5 * (qn.dV @ y), qn.T @ y
        _, dre_th, dre_gd = m.theta_local(thn, gdn)
        c: dict[str, np.ndarray] = {
            "s_e": st["s_e"],
            "s_th": st["s_th"],
            "-e_e": -sj["e_e"],
            "-e_gd": -sj["e_gd"],
            "-e_g": -sj["e_g"] * dg,
            "-re_th": -dre_th,
            "-re_gd": -dre_gd,
        }
        if q.Ed is not None:
            c.update(
                {
                    "s_d": st["s_d"],
                    "-e_d": -sj["e_d"],
                    "-d_e": -sj["d_e"],
                    "-d_d": -sj["d_d"],
                    "-d_gd": -sj["d_gd"],
                    "-d_g": -sj["d_g"] * dg,
                }
            )
        sig, sig_d = st["sig"], st["sig_d"]
        s_e, s_d, sd_d, s_th, sd_th = (st[k] for k in ("s_e", "s_d", "sd_d", "s_th", "sd_th"))
        c["-del_e"] = -2 * g * (s_e * e + sig + s_d * ed)
        c["-del_d"] = -2 * g * (s_d * e + sd_d * ed + sig_d)
        c["-del_th"] = -(2 * dg * (sig * e + sig_d * ed) + 2 * g * (s_th * e + sd_th * ed))
        T1 = m.material.meso.T1
        if T1 is None:
            c["-dme_th"] = np.full_like(thn, -m.beta)
        else:
            T1s = T1 * T1
            c["-dme_th"] = -m.beta * (thn * thn + 2 * thn * T1s) / (thn + T1s) ** 2
            h = thn / (thn + T1s)
            dh = T1s / (thn + T1s) ** 2
            c["-hl_th"] = 2 * m.eta * dh * gdn * gdn
            c["-hl_gd"] = -4 * m.eta * (1 - h) * gdn
        if "aging_source" in lay.acc:
            _, dK = m.modulus(th, P.sq.K)
            el = m.material.elasticity
            d2K = -el.alpha / el.T1**2 * dK
            thdot = q.T @ ypm
            s = e * e + ed * ed
            c["-ag_e"] = -2 * e * dK * thdot
            c["-ag_d"] = -2 * ed * dK * thdot
            c["-ag_th"] = -s * d2K * thdot
            c["-ag_p"] = -s * dK
        if "dissipated_strain_diffusion" in lay.acc:  # `Residual.strain_diffusion_power`
            ze = R.sd_Ez @ y
            zd = R.sd_Edz @ y if R.sd_Edz is not None else 0.0
            c["-sd_e"] = -2 * (s_e * ze + s_d * zd)
            c["-sd_th"] = -2 * (s_th * ze + sd_th * zd)
            c["-sd_z"] = -2 * sig
            if q.Ed is not None:
                c["-sd_d"] = -2 * (s_d * ze + sd_d * zd)
                c["-sd_zd"] = -2 * sig_d
        return c

    def values(
        self, t: float, y: np.ndarray, yp: np.ndarray, sigma_L: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(∂F/∂y values, ∂F/∂ẏ values) per slot (default: on (self.rows, self.cols));
        J = first + c_j·second.

        `sigma_L`: the wall stress at (t, y, ẏ) if known (only its sign enters, through ∂|W|/∂u);
        None evaluates the residual once."""
        d = self.coefficient_vector(t, y, yp, sigma_L)
        return self.Gy @ d, self.Gp @ d

    @property
    def n_slots(self) -> int:
        """Number of destination slots (the rows of Gy and Gp)."""
        return self._nu

    def coefficient_vector(
        self, t: float, y: np.ndarray, yp: np.ndarray, sigma_L: float | None = None
    ) -> np.ndarray:
        """d with J's slot values = (Gy d, Gp d) (see `values`): [1, the partials in key order, the
        row copies]. The plan's own buffer, overwritten by the next call."""
        R, P = self.R, self.P
        c = self.coefficients(t, y, yp)
        d = self._d
        d[0] = 1.0
        for k in self._keys:
            o = self._offset[k]
            d[o : o + self._npoints[k]] = c[k]  # a number broadcasts
        drive = float(R.drive.value(t))
        if P.control == "rate":
            if sigma_L is None:
                sigma_L = float(R.evaluate(t, y, yp)[1]["sigma_L"])
            sgn = float(np.sign(drive * sigma_L))
        else:
            sgn = float(np.sign(float(y[R.vL]) * drive))
        factor = {"-V": -drive, "-|V|": -sgn * drive, "-A/2": -R.half_A}
        o = self._n_base
        for idx, f in self._copies:
            np.multiply(d[idx], factor[f], out=d[o : o + len(idx)])
            o += len(idx)
        if P.control == "stress":
            d[o : o + 2] = (-drive, -sgn * drive)
        return d

    def matrix(self, t: float, y: np.ndarray, yp: np.ndarray, cj: float) -> sp.csr_matrix:
        """J as a CSR matrix (duplicates summed)."""
        if self.rows is None:
            raise ValueError("this plan writes to a custom destination, not (row, column) entries")
        vy, vp = self.values(t, y, yp)
        return sp.csr_matrix((vy + cj * vp, (self.rows, self.cols)), shape=(self.n, self.n))


def jacobian(R: Residual, t: float, y: np.ndarray, yp: np.ndarray, cj: float) -> sp.csr_matrix:
    """The Jacobian of R.evaluate at (t, y, ẏ) as a sparse (banded) matrix."""
    if R.P.mobile:
        raise ValueError("no analytic Jacobian for a mobile ρ₂: it uses difference quotients")
    plan = getattr(R, "_jacobian_plan", None)
    if plan is None:
        plan = JacobianPlan(R)
        R._jacobian_plan = plan
    return plan.matrix(t, y, yp, cj)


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
