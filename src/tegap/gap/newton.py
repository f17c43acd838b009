"""IDA's Newton linear algebra with the analytic Jacobian: one LAPACK banded LU per Jacobian.

IDA solves each Newton correction J δ = −F with J = ∂F/∂y + c_j ∂F/∂ẏ. scikit-sundae hands a Python
`jacfn` of its banded solver a dense N × N array (unusable at N = 10⁵), so the analytic Jacobian enters
through IDA's Krylov interface instead, where it is exact:

* preconditioner setup (called where IDA's direct solver would re-evaluate its Jacobian: the first
  step, a change of c_j by more than 25 %, a convergence failure): the triplet plan
  (`tegap.gap.jacobian.JacobianPlan`) writes ∂F/∂y and ∂F/∂ẏ into band storage, and LAPACK `dgbtrf`
  factors J at the current c_j;
* preconditioner solve: `dgbtrs` with that factorisation;
* Jacobian-vector product: two banded mat-vecs (`dgbmv`) of the stored ∂F/∂y and ∂F/∂ẏ at the
  *current* c_j.

GMRES with this preconditioner converges in one iteration while c_j is unchanged, and in two or three
after a step-size change (the factorisation is then that of a nearby matrix); the Newton iteration is
the modified Newton iteration of IDA's direct solvers. Counters (`stats`) expose what scikit-sundae
does not: Jacobian evaluations, factorisations, preconditioner solves and Jacobian-vector products.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.linalg.blas import dgbmv
from scipy.linalg.lapack import dgbtrf, dgbtrs
from sksundae.ida import IDAJacTimes, IDAPrecond

from tegap.gap.jacobian import JacobianPlan
from tegap.gap.residual import Residual

log = logging.getLogger(__name__)


@dataclass
class NewtonStats:
    """Counts since construction."""

    jac_evals: int = 0
    factorizations: int = 0
    psolves: int = 0
    jtimes: int = 0


class BandNewton:
    """Exact banded preconditioner + analytic Jacobian-vector product for IDA's GMRES."""

    def __init__(self, R: Residual) -> None:
        self.R = R
        self.plan = JacobianPlan(R)
        p = self.plan
        self.n, self.kl, self.ku = p.n, p.kl, p.ku
        self.By = np.zeros((p.ldab, p.n), order="F")
        self.Bp = np.zeros((p.ldab, p.n), order="F")
        self.ab = np.zeros((2 * p.kl + p.ku + 1, p.n), order="F")
        self.lu = None
        self.piv = None
        self.stats = NewtonStats()

    @property
    def band(self) -> tuple[int, int]:
        """(lower, upper) half-bandwidth of the Newton matrix."""
        return self.kl, self.ku

    # --------------------------------------------------------------- IDA callbacks
    def setup(self, t, y, yp, res, cj) -> None:
        """Evaluate ∂F/∂y, ∂F/∂ẏ at (t, y, ẏ) and factor J = ∂F/∂y + c_j ∂F/∂ẏ (dgbtrf)."""
        p = self.plan
        vy, vp = p.values(t, y, yp, sigma_L=self.R.last.get("sigma_L"))
        self.By[:] = p.band(vy)
        self.Bp[:] = p.band(vp)
        self.stats.jac_evals += 1
        self.factor(cj)

    def factor(self, cj: float) -> None:
        """LU of the stored Jacobian at c_j."""
        kl = self.kl
        ab = self.ab
        ab[:kl] = 0.0
        np.multiply(self.Bp, cj, out=ab[kl:])
        ab[kl:] += self.By
        lu, piv, info = dgbtrf(ab, kl, self.ku, overwrite_ab=1)
        if info < 0:
            raise ValueError(f"dgbtrf: illegal argument {-info}")
        # info > 0: exactly singular U (a zero pivot); the solve then returns inf/nan and IDA
        # reports a linear-solver failure, which the stepper turns into a located RunFailure
        self.lu, self.piv = lu, piv
        self.cj = cj
        self.stats.factorizations += 1

    def solve(self, t, y, yp, res, rv, zv, cj, delta) -> None:
        """z = J⁻¹ r with the stored factorisation (dgbtrs)."""
        x, info = dgbtrs(self.lu, self.kl, self.ku, rv, self.piv)
        zv[:] = x
        self.stats.psolves += 1

    def jtimes(self, t, y, yp, res, v, Jv, cj) -> None:
        """J v = (∂F/∂y) v + c_j (∂F/∂ẏ) v from the stored bands."""
        n, kl, ku = self.n, self.kl, self.ku
        out = dgbmv(n, n, kl, ku, 1.0, self.By, v)
        Jv[:] = dgbmv(n, n, kl, ku, cj, self.Bp, v, beta=1.0, y=out, overwrite_y=1)
        self.stats.jtimes += 1

    def ida_options(self) -> dict:
        """The IDA keyword arguments that install this linear algebra."""
        return {
            "linsolver": "gmres",
            "krylov_dim": 5,
            "precond": IDAPrecond(self.setup, self.solve),
            "jactimes": IDAJacTimes(None, self.jtimes),
        }
