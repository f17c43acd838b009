"""IDA's Newton linear algebra with the analytic Jacobian: one LAPACK banded LU per Jacobian.

IDA solves each Newton correction J δ = −F with J = ∂F/∂y + c_j ∂F/∂ẏ. scikit-sundae hands a Python
`jacfn` of its banded solver a dense N × N array (unusable at N = 10⁵), so the analytic Jacobian enters
through IDA's Krylov interface instead, where it is exact:

* preconditioner setup (called where IDA's direct solver would re-evaluate its Jacobian: the first
  step, a change of c_j by more than 25 %, a convergence failure): the triplet plan
  (`tegap.gap.jacobian.JacobianPlan`) writes ∂F/∂y and ∂F/∂ẏ into band storage, and LAPACK `dgbtrf`
  factors J at the current c_j;
* preconditioner solve: `dgbtrs` with that factorisation (the energy accumulators by substitution,
  see `BandNewton`). When c_j has changed since the factorisation (a new step size without a set-up),
  the stored ∂F/∂y + c_j ∂F/∂ẏ is re-factored first: `dgbtrf` costs about two `dgbtrs`, less than
  the extra GMRES iterations a stale-c_j preconditioner needs (two or three, each a solve, a J v and
  IDA's orthogonalisation over all unknowns);
* Jacobian-vector product: one banded mat-vec (`dgbmv`) of the stored ∂F/∂y + c_j ∂F/∂ẏ — except at
  the factorised c_j, where J = P and GMRES's next call, P⁻¹(J v), is v itself: the product is then
  deferred and the solve skipped (`BandNewton.jtimes`, `BandNewton.solve`).

So GMRES converges in one iteration, and each Newton iteration costs one banded solve; the Newton
matrix is that of the latest set-up at the current c_j, exactly what IDA's direct solvers would use
(there without their 2/(1 + c_j/c_j,old) correction, which an exact solve makes unnecessary).
Counters (`stats`) expose what scikit-sundae does not: Jacobian evaluations, factorisations,
preconditioner solves, skipped solves and Jacobian-vector products (formed or deferred).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg.blas import dgbmv
from scipy.linalg.lapack import dgbtrf, dgbtrs
from sksundae.ida import IDAJacTimes, IDAPrecond

from tegap.gap.jacobian import JacobianPlan
from tegap.gap.residual import Residual

_SLICE = 1 << 20  # triplets per pass of the band-extent scan (BandNewton._destination_last)


def _number(keys: np.ndarray, n_keys: int) -> tuple[np.ndarray, np.ndarray]:
    """(sorted unique keys, index of each key among them), as `np.unique(..., return_inverse=True)`;
    by marking a table when the key space is small (one accumulator per term: a few rows of C, its
    10⁶-odd triplets then need no sort)."""
    if n_keys > 8 * len(keys) + 1024:
        return np.unique(keys, return_inverse=True)
    mark = np.zeros(n_keys, dtype=bool)
    mark[keys] = True
    number = np.cumsum(mark, dtype=np.int64) - 1
    return np.flatnonzero(mark), number[keys]


def _address(x: np.ndarray) -> int:
    return x.__array_interface__["data"][0]


@dataclass
class NewtonStats:
    """Counts since construction."""

    jac_evals: int = 0
    factorizations: int = 0
    psolves: int = 0
    solves_skipped: int = 0
    jtimes: int = 0
    jtimes_deferred: int = 0


class BandNewton:
    """Exact banded preconditioner + analytic Jacobian-vector product for IDA's GMRES.

    The energy accumulators (dissipation integrals, wall work and heat) are outputs: no other
    row reads them, so in the order (coupled x, accumulators a) the Newton matrix is block lower
    triangular, J = [[A, 0], [C, c_j I]]. Only A (v, θ, ε, ε_d) is factored; the accumulators (one
    per term, or one per element and term: then 2/5 of the P1 unknowns) follow by substitution,
    z_a = (r_a − C z_x)/c_j.
    """

    def __init__(self, R: Residual) -> None:
        self.R = R
        lay = R.P.layout
        n = lay.n
        is_acc = np.zeros(n, dtype=bool)
        for idx in lay.acc.values():
            is_acc[idx] = True
        is_acc[list(lay.glob.values())] = True
        cidx = np.nonzero(~is_acc)[0]
        aidx = np.nonzero(is_acc)[0]
        red = np.full(n, -1, dtype=np.int32)
        red[cidx] = np.arange(len(cidx))
        red[aidx] = np.arange(len(aidx))
        self.nc = len(cidx)
        self._is_acc, self._red = is_acc, red
        self.cidx, self.aidx = cidx, aidx
        if np.array_equal(cidx, np.arange(len(cidx))):  # accumulators last: views, no gathers
            self.cidx = slice(0, len(cidx))
            self.aidx = slice(len(cidx), n)
        self.plan = JacobianPlan(R, destination=self._destination)
        nc = self.nc
        self._split_plan()
        self.By = None
        self.ab = np.zeros((2 * self.kl + self.ku + 1, nc), order="F")
        self._row_scale, self._ab_scale = self._row_scaling(R)
        self._Jband = np.zeros((self.ldab, nc), order="F")
        self._Jband_cj = None
        self.Cy = self.Cp = None
        self.lu = None
        self.piv = None
        self.cj = None
        self._last_jv = None
        self._deferred = None
        self._Cj = None
        self.stats = NewtonStats()

    def _destination(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, int]:
        """Slots of the Jacobian's triplets: A's entries at their place in the (ldab, nc) Fortran band
        array, then C's unique entries (CSR order), then the diagonal of the accumulator block."""
        if isinstance(self.cidx, slice):
            return self._destination_last(rows, cols)
        return self._destination_general(rows, cols)

    def _destination_general(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, int]:
        """`_destination` for any placement of the accumulators."""
        is_acc, red, nc = self._is_acc, self._red, self.nc
        na = len(is_acc) - nc
        ra, ca = is_acc[rows], is_acc[cols]
        if np.any(ca & ~ra):
            raise AssertionError("a coupled row reads an energy accumulator")
        rr, cr = red[rows], red[cols]
        A = ~ra
        d = rr - cr
        self.kl = int(max(np.max(d, where=A, initial=0), 0))
        self.ku = int(max(-np.min(d, where=A, initial=0), 0))
        self.ldab = self.kl + self.ku + 1
        nA = self.ldab * nc
        slot = (self.ku + d) + cr * self.ldab  # right for A's entries; C's and D's set below
        Cm = np.flatnonzero(ra & ~ca)
        Dm = np.flatnonzero(ra & ca)
        if np.any(rows[Dm] != cols[Dm]):
            raise AssertionError("the accumulator block of J is not diagonal")
        uniq, invC = _number(rr[Cm].astype(np.int64) * nc + cr[Cm], na * nc)
        nC = len(uniq)
        slot[Cm] = nA + invC
        slot[Dm] = nA + nC + rr[Dm]
        self._keep_C(uniq, na, nA)
        return slot, nA + nC + na

    def _destination_last(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, int]:
        """`_destination` for accumulators after the coupled unknowns (index ≥ nc: no gathers), in
        place: `cols` becomes the slot array. The triplets number 10⁷ at 10⁵ elements, and each
        array of that length cost more than its arithmetic (the general map: 1.6 s at 10⁵ P2
        elements in a fresh process, this one 0.6 s)."""
        nc, na = self.nc, len(self._is_acc) - self.nc
        ra = rows >= nc  # accumulator rows
        ca = cols >= nc
        if np.any(ca & ~ra):
            raise AssertionError("a coupled row reads an energy accumulator")
        Cm = np.flatnonzero(ra & ~ca)
        Dm = np.flatnonzero(ra & ca)
        if np.any(rows[Dm] != cols[Dm]):
            raise AssertionError("the accumulator block of J is not diagonal")
        kl = ku = 0
        buf = np.empty(min(len(rows), _SLICE), dtype=rows.dtype)
        for i in range(0, len(rows), _SLICE):  # the band of A: d = row − column on A's entries
            s = slice(i, i + _SLICE)
            d = np.subtract(rows[s], cols[s], out=buf[: len(rows[s])])
            A = ~ra[s]
            kl = max(kl, int(np.max(d, where=A, initial=0)))
            ku = max(ku, int(-np.min(d, where=A, initial=0)))
        self.kl, self.ku = kl, ku
        self.ldab = ld = kl + ku + 1
        nA = ld * nc
        uniq, invC = _number((rows[Cm] - nc).astype(np.int64) * nc + cols[Cm], na * nc)
        nC = len(uniq)
        if (nc + na) * ld + na >= 2**31:  # bounds every value the in-place slot arithmetic takes
            raise ValueError(f"{nc + na} unknowns: too many for the int32 Jacobian plan")
        slot_D = nA + nC + (rows[Dm] - nc)
        # A's slot (ku + r − c) + c·ld = r + c(ld − 1) + ku, computed in the consumed column array
        slot = cols.astype(np.int32, copy=False)
        np.multiply(slot, ld - 1, out=slot)
        slot += rows
        slot += ku
        slot[Cm] = nA + invC
        slot[Dm] = slot_D
        self._keep_C(uniq, na, nA)
        return slot, nA + nC + na

    def _row_scaling(self, R: Residual) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Row factors d of the factored block, D·A z = D r, so that partial pivoting does not
        depend on the case's units: a momentum row ∫(ηγ̇ + σ^e)∂_yφ is in stress units (v column
        ~η/h, ε column ~K) where a strain row ε̇ − ½∂_yv + … is in 1/time (v column ~1/h, ε column
        ~c_j); 1/η puts both in the same units, column by column. QA 13b: a stopped gap relaxing a
        pre-strain ran in s/m but failed IDA's corrector test at h = 4e-15 in h/mm (η/h 1e5× below
        the strain rows' ½/h in the v columns, against 25× in s/m). Returns (d over the coupled
        unknowns, d at every slot of the (2kl + ku + 1, nc) band array), or (None, None) without η."""
        eta = float(R.P.model.material.eta)
        if not eta > 0:
            return None, None
        field_ = np.asarray(R.P.layout.field)[self.cidx]
        d = np.where(field_ == "v", 1.0 / eta, 1.0)
        nc, kl, ku = self.nc, self.kl, self.ku
        ld = 2 * kl + ku + 1
        r = np.arange(ld)[:, None]
        i = (
            r - kl - ku + np.arange(nc)[None, :]
        )  # the row of A at each band slot (ab[kl+ku+i-j, j])
        inside = (i >= 0) & (i < nc) & (r >= kl)
        ab_scale = np.where(inside, d[np.clip(i, 0, nc - 1)], 1.0)
        return d, np.asfortranarray(ab_scale[kl:])

    def _keep_C(self, uniq: np.ndarray, na: int, nA: int) -> None:
        """C's CSR pattern from its unique keys row·nc + column, and the slot offsets."""
        nc = self.nc
        self.C_indices = (uniq % nc).astype(np.int32)
        self.C_indptr = np.searchsorted(uniq // nc, np.arange(na + 1)).astype(np.int32)
        self._nA, self._nC = nA, len(uniq)

    def _split_plan(self) -> None:
        """∂F/∂y fills every band slot; ∂F/∂ẏ (mass matrix, ε's identity, the accumulators' c_j I)
        only a few: keep the nonzero rows of Gp, and where they go in the band and in C."""
        self._Gy = self.plan.Gy
        Gp = self.plan.Gp.tocsr()
        p = np.flatnonzero(np.diff(Gp.indptr))
        self._Gp = Gp[p]
        nA, nC, ld = self._nA, self._nC, self.ldab
        inA, inC = p < nA, (p >= nA) & (p < nA + nC)
        self._p_inA, self._p_inC = inA, inC
        self._p_band = p[inA]  # slot in the (ldab, nc) Fortran band = flat index
        col, row = np.divmod(p[inA], ld)
        self._p_ab = (self.kl + row) + col * (2 * self.kl + self.ku + 1)  # flat index in ab
        self._p_C = p[inC] - nA
        self._p_D = p[p >= nA + nC] - nA - nC

    @property
    def band(self) -> tuple[int, int]:
        """(lower, upper) half-bandwidth of the factored block A."""
        return self.kl, self.ku

    def _csr(self, data: np.ndarray) -> sp.csr_matrix:
        shape = (self.plan.n - self.nc, self.nc)
        return sp.csr_matrix((data, self.C_indices, self.C_indptr), shape=shape)

    # --------------------------------------------------------------- IDA callbacks
    def setup(self, t, y, yp, res, cj) -> None:
        """Evaluate ∂F/∂y, ∂F/∂ẏ at (t, y, ẏ) and factor A = ∂F/∂y + c_j ∂F/∂ẏ (dgbtrf)."""
        d = self.plan.coefficient_vector(t, y, yp, sigma_L=self.R.last.get("sigma_L"))
        vy = self._Gy @ d
        vp = self._Gp @ d  # the nonzero ∂F/∂ẏ slots only
        nA, nC, nc, ld = self._nA, self._nC, self.nc, self.ldab
        if self.stats.jac_evals == 0:  # the structure the substitution relies on
            na = len(vy) - nA - nC
            vD = vp[~(self._p_inA | self._p_inC)]
            if np.any(vy[nA + nC :] != 0) or len(self._p_D) != na or np.any(vD != 1):
                raise AssertionError("the accumulator block of J is not c_j I")
        # band view: the slots of A are already in (ldab, nc) Fortran order
        self.By = vy[:nA].reshape(nc, ld).T
        self._bp = vp[self._p_inA]  # ∂F/∂ẏ at the band slots self._p_band / self._p_ab
        self.Cy = self._csr(vy[nA : nA + nC])
        cp = np.zeros(nC)
        cp[self._p_C] = vp[self._p_inC]
        self.Cp = self._csr(cp)
        self._Jband_cj = None
        self.stats.jac_evals += 1
        self.factor(cj)

    def factor(self, cj: float) -> None:
        """LU of the stored coupled block at c_j."""
        kl = self.kl
        ab = self.ab  # rows [0, kl) hold the previous fill-in: dgbtrf need not have them set
        ab[kl:] = self.By
        ab.reshape(-1, order="F")[self._p_ab] += cj * self._bp  # a view: ab is Fortran-ordered
        if self._ab_scale is not None:
            ab[kl:] *= self._ab_scale  # D·A (`_row_scaling`)
        lu, piv, info = dgbtrf(ab, kl, self.ku, overwrite_ab=1)
        if info < 0:
            raise ValueError(f"dgbtrf: illegal argument {-info}")
        # info > 0: exactly singular U (a zero pivot); the solve then returns inf/nan and IDA
        # reports a linear-solver failure, which the stepper turns into a located RunFailure
        self.lu, self.piv = lu, piv
        # the accumulator rows' coupling at this c_j (Cy and Cp share one sparsity pattern)
        self._Cj = self._csr(self.Cy.data + cj * self.Cp.data)
        self.cj = cj
        self._last_jv = None
        self._deferred = None
        self.stats.factorizations += 1

    def solve(self, t, y, yp, res, rv, zv, cj, delta) -> None:
        """z = J⁻¹ r: dgbtrs on the coupled block, substitution for the accumulators.

        GMRES's second solve of each linear iteration is P⁻¹(J v) with v the Krylov vector it just
        multiplied — and v sits in the output buffer already (SPGMR writes P⁻¹ A V_l into the
        buffer that held V_l). When c_j is the factorised one, J = P exactly and P⁻¹(J v) = v, so
        that solve is skipped (`stats.solves_skipped`). Any other call is solved, at the current c_j
        (re-factored if it changed); a J v that `jtimes` deferred is formed first if this call is
        not the skipped one after all."""
        if self._is_pv(rv, zv, cj):
            self._deferred = None
            self.stats.solves_skipped += 1
            self.stats.psolves += 1
            return
        if self._deferred is not None:
            rv = self._form_deferred(rv)
        if cj != self.cj:
            self.factor(cj)
        b = zv[self.cidx]  # a view in the accumulators-last layout: solved in place
        b[...] = rv[self.cidx]
        if self._row_scale is not None:
            b *= self._row_scale  # D r for D·A z = D r
        zx, info = dgbtrs(self.lu, self.kl, self.ku, b, self.piv, overwrite_b=1)
        if zx is not b or not isinstance(self.cidx, slice):
            zv[self.cidx] = zx
        ra = rv[self.aidx] - self._Cj @ zx
        zv[self.aidx] = ra / cj
        self.stats.psolves += 1

    def jtimes(self, t, y, yp, res, v, Jv, cj) -> None:
        """J v = (∂F/∂y) v + c_j (∂F/∂ẏ) v from the stored blocks.

        At the factorised c_j the product is deferred: GMRES passes it straight to `solve`, which
        returns v for it (P = J). A copy of v is kept, so `solve` can still form J v should the next
        call not be that one."""
        if cj == self.cj:
            # the buffer is not left as it was (uninitialised memory, NaN possibly): it holds v
            # until `solve` consumes it — never read as J v
            Jv[...] = v
            self._deferred = (_address(Jv), v.copy(), cj)
            self.stats.jtimes_deferred += 1
        else:
            self._product(v, Jv, cj)
        self.stats.jtimes += 1
        self._last_jv = (_address(v), _address(Jv), cj, self._sample(v), self._sample(Jv))

    def _product(self, v: np.ndarray, Jv: np.ndarray, cj: float) -> None:
        nc, kl, ku = self.nc, self.kl, self.ku
        vx = v[self.cidx]
        if cj != self._Jband_cj:  # ∂F/∂y + c_j ∂F/∂ẏ, kept while c_j repeats (one mat-vec then)
            self._Jband[:] = self.By
            self._Jband.reshape(-1, order="F")[self._p_band] += cj * self._bp
            self._Jband_cj = cj
        Jv[self.cidx] = dgbmv(nc, nc, kl, ku, 1.0, self._Jband, vx)
        Jv[self.aidx] = self.Cy @ vx + cj * (self.Cp @ vx + v[self.aidx])

    def _form_deferred(self, rv: np.ndarray) -> np.ndarray:
        """rv itself, or — when rv is the buffer of a deferred J v, still holding v — that product.
        (Off GMRES's path, so compared whole rather than by samples.)"""
        addr, v, cj = self._deferred
        self._deferred = None
        if _address(rv) != addr or not np.array_equal(rv, v, equal_nan=True):
            return rv
        Jv = np.empty_like(v)
        self._product(v, Jv, cj)
        return Jv

    @staticmethod
    def _sample(x: np.ndarray) -> bytes:
        """Four entries, bit for bit (a NaN compares equal to itself)."""
        m = len(x)
        return x[[0, m // 3, (2 * m) // 3, m - 1]].tobytes()

    def _is_pv(self, rv, zv, cj) -> bool:
        """True when (rv, zv) are the (J v, v) buffers of the latest J v, unchanged, at the
        factorised c_j (then P⁻¹ rv = v = the content of zv)."""
        last = self._last_jv
        self._last_jv = None
        if last is None or cj != self.cj:
            return False
        pv, pjv, cj_jv, sv, sjv = last
        return (
            cj_jv == cj
            and _address(zv) == pv
            and _address(rv) == pjv
            and self._sample(zv) == sv
            and self._sample(rv) == sjv
        )

    def ida_options(self) -> dict:
        """The IDA keyword arguments that install this linear algebra."""
        return exact_preconditioner_options(self)


def exact_preconditioner_options(lin) -> dict:
    """IDA's GMRES with `lin.setup`/`lin.solve` as its preconditioner and `lin.jtimes` as J v: with
    an exact preconditioner it converges in one iteration (a direct solve through IDA's Krylov
    interface, see the module docstring)."""
    return {
        "linsolver": "gmres",
        "krylov_dim": 5,
        "precond": IDAPrecond(lin.setup, lin.solve),
        "jactimes": IDAJacTimes(None, lin.jtimes),
    }
