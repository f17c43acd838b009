"""IDA's Newton linear algebra with tegap's own banded difference quotients (a mobile ρ₂).

A mobile ρ₂ (`tegap.gap.density`) has no analytic Jacobian plan (`tegap.gap.jacobian`). IDA's own
banded difference quotient does not serve it: IDA perturbs y_j by δ_j and ẏ_j by c_j δ_j *at once*,
with δ_j ≥ 1/ewt_j = rtol|y_j| + atol_j. A residual row bilinear in y and ẏ — the density
dissipation −∫_e μ₂(Q) ∂_y∂_tQ of each element's accumulator, the aging source s K′θ̇ — then
carries c_j δ_j² (∂μ₂/∂Q)(∂_yφ_j) besides its derivative, and ∂μ₂/∂Q is the fourth-order
k_ρ a_DG operator. Measured (QA 14a MED-3, P2, 40 elements, rtol 1e-5): 7.6 times the row's largest
entry in an accumulator row. The accumulators' Newton corrections then missed IDA's convergence
test step after step (19 P2 elements: 3 355 steps to t = 0.09, 52 residual calls per step, a
Jacobian at nearly every step; at 40 elements max_steps at t = 2e-9).

Here ∂F/∂y and ∂F/∂ẏ are two separate difference quotients. ∂F/∂y perturbs y only, by
max(√u·max(|y_j|, |ẏ_j|/c_j, the largest |y| of its field), atol_j) (the field's scale keeps a y_j
near 0 from an increment lost in the residual's round-off). F is linear in ẏ, so ∂F/∂ẏ is exact
whatever the increment. Both structures are known from the residual's operators (`state_pattern`,
`rate_pattern`; tests check them against dense differences), so the columns are grouped by them
(Curtis–Powell–Reid, scipy's `group_columns`): columns of one group share no row. Measured on the
test variants: ∂F/∂y in 15–27 calls where the band needs kl + ku + 1 = 29–49, ∂F/∂ẏ in 7–10; a
Jacobian then costs 0.8 of IDA's own quotient (24 calls against 29 at P1, 40 elements), and QA 14a's
mobile cases that IDA ran take the same time (0.91 s against 0.96 s, 0.54 against 0.55; 694 steps
of the sheared density band in 0.36 s against 0.31 s in 674). Both parts are kept in band storage,
so a new c_j is a new factorisation (`dgbtrf`), not a new Jacobian.

They enter through IDA's Krylov interface, like the analytic Jacobian (`tegap.gap.newton`): the
preconditioner is the LU of A = ∂F/∂y + c_j ∂F/∂ẏ (`dgbtrs`), J v its banded product (`dgbmv`), so
GMRES converges in one iteration and the Newton matrix is this difference quotient at the current
c_j. Rows are scaled as in `BandNewton._row_scaling` (momentum rows by 1/η) so that LAPACK's
partial pivoting does not depend on the case's units.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg.blas import dgbmv
from scipy.linalg.lapack import dgbtrf, dgbtrs

try:  # CPR column grouping, what scipy's least_squares uses (private: a band grouping stands in)
    from scipy.optimize._numdiff import group_columns
except ImportError:  # pragma: no cover - depends on the scipy release
    group_columns = None

from tegap.gap.newton import NewtonStats, exact_preconditioner_options
from tegap.gap.residual import Residual

_SQRT_EPS = float(np.sqrt(np.finfo(float).eps))


def _wall_copies(R: Residual) -> sp.csr_matrix:
    """Rows × rows: the wall power V·σ(L) and the wall heat fluxes read the momentum row at v(L) and
    the θ rows at prescribed walls before those rows are replaced (`Residual.evaluate`)."""
    lay, n = R.P.layout, R.P.layout.n
    copies = [(lay.glob["work"], R.vL), (lay.glob["work_abs"], R.vL)]
    copies += [(lay.glob[name], i) for i, _, name in R.theta_dir]
    dst = [d for d, _ in copies]
    src = [s for _, s in copies]
    return sp.csr_matrix((np.ones(len(copies)), (dst, src)), shape=(n, n))


def _element_rows(R: Residual, names, per_element: sp.spmatrix) -> sp.csr_matrix:
    """Rows of the per-element accumulators `names`, each with the columns its element has in
    `per_element` (elements × unknowns)."""
    lay, n = R.P.layout, R.P.layout.n
    if not lay.acc_per_element:
        raise ValueError("banded difference quotients need one accumulator per element")
    c = per_element.tocoo()
    out = sp.csr_matrix((n, n))
    for name in names:
        rows = np.asarray(lay.acc[name])[c.row]
        out = out + sp.csr_matrix((np.ones(c.nnz), (rows, c.col)), shape=(n, n))
    return out


def _owner(ps) -> sp.csr_matrix:
    """Elements × points of a point set (point p lies in element p // nq)."""
    npt = ps.ne * ps.nq
    return sp.csr_matrix((np.ones(npt), (np.arange(npt) // ps.nq, np.arange(npt))))


def rate_pattern(R: Residual) -> sp.csr_matrix:
    """The structure of ∂F/∂ẏ (a superset): the ẏ columns of the residual's assembly (mass rows), the
    diagonal (each accumulator's and wall scalar's own rate, the wall mass), the wall power and heat
    rows (`_wall_copies`), and the accumulators bilinear in a rate — the density dissipation
    −∫_e μ₂ ∂_y∂_tQ and the aging source s K′θ̇ read ∂_tQ and θ̇ at their element's points
    (`tegap.gap.residual.Residual.evaluate`)."""
    P = R.P
    lay, q = P.layout, P.quad
    mass = abs(R._bwd[:, : lay.n]).tocsr()
    pat = mass + _wall_copies(R) @ mass + sp.identity(lay.n, format="csr")
    read = [name for name in ("dissipated_density", "aging_source") if name in lay.acc]
    if read:
        points = abs(q.T) + (abs(q.dQ) if q.dQ is not None else 0)
        pat = pat + _element_rows(R, read, _owner(q) @ points)
    return pat.tocsr()


def _point_dependence(ps) -> sp.csr_matrix:
    """Points × unknowns: every unknown a point's values read (the pointwise physics at a point uses
    all its fields, and K(ρ₂), λ(ρ₂) through ρ₂ = ∂_yQ)."""
    mats = [ps.V, ps.dV, ps.T, ps.dT, ps.E, ps.Ed, ps.dQ]
    return sum(abs(m) for m in mats if m is not None).tocsr()


def state_pattern(R: Residual) -> sp.csr_matrix:
    """The structure of ∂F/∂y (a superset), from the residual's operators
    (`tegap.gap.residual.Residual.evaluate`, `tegap.gap.density.residual_rows`):

    * field rows: the stacked assembly `_bwd` of [ẏ, y, σ^e, ε-rates, (ε_d-rates,) θ-reaction],
      each point term reading every unknown of its point;
    * Q rows: M·B μ₂, μ₂ = Pq(s K₁′ + w₀′) + k_ρ MA G y;
    * Dirichlet rows (v walls under rate control, prescribed θ, Q(0), Q(L)): their own unknown;
    * an element's accumulators: its points (main and nodal), its strain-diffusion neighbours and the
      μ₂ its density dissipation reads; the wall power and heat: the v(L) and θ rows they copy."""
    P = R.P
    lay, q, qn = P.layout, P.quad, P.nodal
    n = lay.n
    main = _point_dependence(q)
    nodal = main if qn is q else _point_dependence(qn)
    blocks = [sp.csr_matrix((n, n)), sp.identity(n, format="csr"), main, main]
    if R.corot:
        blocks.append(main)
    blocks.append(nodal)
    core = (abs(R._bwd) @ sp.vstack(blocks)).tocsr()
    ident = sp.identity(n, format="csr")
    rows = core
    if P.mobile:
        D = P.dens
        mu = abs(D.Pq) @ main
        if D.k_rho > 0:
            mu = mu + abs(D.MA) @ abs(D.G)
        rows = rows + abs(D.B) @ mu
    else:
        mu = None
    keep = np.ones(n)
    dirichlet = [R.v0] + ([R.vL] if P.control == "rate" else []) + [i for i, _, _ in R.theta_dir]
    dirichlet += list(R.q_dir)
    keep[dirichlet] = 0.0
    rows = sp.diags(keep) @ rows
    if lay.acc:  # accumulators: everything their element's points read
        reach = main
        if R.D_e > 0:
            reach = reach + abs(R.sd_Ez) + (abs(R.sd_Edz) if R.sd_Edz is not None else 0)
        if mu is not None:
            reach = reach + abs(D.Eq) @ mu
        rows = rows + _element_rows(R, lay.acc, _owner(q) @ reach + _owner(qn) @ nodal)
    return (rows + _wall_copies(R) @ core + ident).tocsr()


def column_groups(pattern: sp.csr_matrix) -> np.ndarray:
    """A group number per column such that columns of one group share no row of `pattern`: scipy's
    CPR grouping, or (without it) columns the pattern's own bandwidth apart."""
    if group_columns is not None:
        return np.asarray(group_columns(pattern))
    c = pattern.tocoo()
    width = int(np.max(np.abs(c.row - c.col))) * 2 + 1 if c.nnz else 1
    return np.arange(pattern.shape[1]) % width


class BandDifferenceNewton:
    """Banded difference-quotient ∂F/∂y, ∂F/∂ẏ for IDA's GMRES (see the module docstring).

    `band` = (kl, ku): the residual's half-bandwidths (`tegap.gap.stepper.bandwidth`); `atol`: IDA's
    absolute tolerances (the smallest increment, as in IDA's own quotient)."""

    def __init__(self, R: Residual, band: tuple[int, int], atol: np.ndarray) -> None:
        self.R = R
        self._atol = np.asarray(atol, dtype=float)
        lay = R.P.layout
        self.n = n = lay.n
        self.nc = n  # every unknown is in the factored system
        self.kl, self.ku = kl, ku = int(band[0]), int(band[1])
        self.band = (kl, ku)
        width = kl + ku + 1
        # the band row (ku + i − j) of every (offset, column): i = j + o, o = −ku … kl
        offsets = np.arange(-ku, kl + 1)
        self._passes = {}
        for key, pattern in (("y", state_pattern(R)), ("yp", rate_pattern(R))):
            off = pattern.tocoo()
            if off.nnz and (np.max(off.row - off.col) > kl or np.max(off.col - off.row) > ku):
                raise ValueError(f"∂F/∂{key} reaches outside the residual's band {band}")
            in_pattern = np.zeros((width, n), dtype=bool)  # the pattern in band storage
            in_pattern[ku + off.row - off.col, off.col] = True
            colour = column_groups(pattern)
            passes = []
            for c in range(int(colour.max()) + 1):  # a row is only its own column's in a group
                cols = np.flatnonzero(colour == c)
                rows = cols[None, :] + offsets[:, None]
                passes.append((cols, rows, in_pattern[:, cols]))
            self._passes[key] = passes
        field_ = np.asarray(lay.field)
        self._fields = [field_ == f for f in sorted(set(field_))]
        eta = float(R.P.model.material.eta)
        self._row_scale = np.where(field_ == "v", 1.0 / eta, 1.0) if eta > 0 else np.ones(n)
        self.By = np.zeros((width, n), order="F")  # D ∂F/∂y, dgbmv's band layout
        self.Bp = np.zeros((width, n), order="F")  # D ∂F/∂ẏ
        self._ab = np.zeros((2 * kl + ku + 1, n), order="F")
        self._Jband = np.zeros((width, n), order="F")
        self._Jband_cj: float | None = None
        self.lu = self.piv = None
        self.cj: float | None = None
        self.stats = NewtonStats()

    # ------------------------------------------------------------ the difference quotients
    def increments(self, y: np.ndarray, yp: np.ndarray, cj: float) -> np.ndarray:
        """δ_j = max(√u·max(|y_j|, |ẏ_j|/c_j, max |y| over y_j's field), atol_j), and √u where all
        are 0. The atol floor is IDA's: below it the error test sees no change, and a θ = T_m² at
        0 under 1/τ ∝ θ^{n/2}, n < 1, needs a secant over it (QA 14a cases3/093: a cold start
        that IDA's quotient ran failed its consistent start with δ = √u·|θ̇|/c_j ~ 1e-15)."""
        scale = np.maximum(np.abs(y), np.abs(yp) / cj)
        for mask in self._fields:
            if np.any(mask):
                scale[mask] = np.maximum(scale[mask], np.max(np.abs(y[mask])))
        scale[scale == 0.0] = 1.0
        return np.maximum(_SQRT_EPS * scale, self._atol)

    def _quotient(self, t, y, yp, r0, inc, wrt_rate: bool, out: np.ndarray) -> None:
        """out = D ∂F/∂y (or D ∂F/∂ẏ) in band storage, one residual call per column group (a
        group's columns share no row, so each row's change is one column's)."""
        out[...] = 0.0
        for cols, rows, inside in self._passes["yp" if wrt_rate else "y"]:
            u = (yp if wrt_rate else y).copy()
            u[cols] += inc[cols]
            self.R.calls += 1
            r, _ = self.R.evaluate(t, y, u) if wrt_rate else self.R.evaluate(t, u, yp)
            diff = (r - r0) * self._row_scale
            block = np.where(inside, diff[np.clip(rows, 0, self.n - 1)], 0.0)
            out[:, cols] = block / inc[cols]

    # --------------------------------------------------------------- IDA callbacks
    def setup(self, t, y, yp, res, cj) -> None:
        """Evaluate D ∂F/∂y, D ∂F/∂ẏ at (t, y, ẏ) and factor A at c_j."""
        y = np.array(y, dtype=float)
        yp = np.array(yp, dtype=float)
        self.R.calls += 1
        r0, _ = self.R.evaluate(t, y, yp)
        inc = self.increments(y, yp, cj)
        self._quotient(t, y, yp, r0, inc, False, self.By)
        self._quotient(t, y, yp, r0, inc * cj, True, self.Bp)
        self._Jband_cj = None
        self.stats.jac_evals += 1
        self.factor(cj)

    def factor(self, cj: float) -> None:
        """LU of D(∂F/∂y + c_j ∂F/∂ẏ) (dgbtrf)."""
        kl = self.kl
        self._ab[kl:] = self.By
        self._ab[kl:] += cj * self.Bp
        lu, piv, info = dgbtrf(self._ab, kl, self.ku, overwrite_ab=1)
        if info < 0:
            raise ValueError(f"dgbtrf: illegal argument {-info}")
        # info > 0 (a zero pivot): the solve gives inf/nan and IDA reports a linear-solver failure
        self.lu, self.piv, self.cj = lu, piv, cj
        self.stats.factorizations += 1

    def solve(self, t, y, yp, res, rv, zv, cj, delta) -> None:
        """z = A⁻¹ r at the current c_j (re-factored if it changed since the set-up)."""
        if cj != self.cj:
            self.factor(cj)
        z, info = dgbtrs(self.lu, self.kl, self.ku, rv * self._row_scale, self.piv)
        zv[:] = z
        self.stats.psolves += 1

    def jtimes(self, t, y, yp, res, v, Jv, cj) -> None:
        """J v = (∂F/∂y + c_j ∂F/∂ẏ) v from the stored band (dgbmv), unscaled."""
        if cj != self._Jband_cj:
            self._Jband[:] = self.By
            self._Jband += cj * self.Bp
            self._Jband_cj = cj
        n = self.n
        Jv[:] = dgbmv(n, n, self.kl, self.ku, 1.0, self._Jband, v) / self._row_scale
        self.stats.jtimes += 1

    def ida_options(self) -> dict:
        """The IDA keyword arguments that install this linear algebra."""
        return exact_preconditioner_options(self)
