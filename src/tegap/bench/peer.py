"""The peer: what a user would write without tegap — finite-difference method of lines + scipy BDF.

Same equations as the gap solver (MODEL.md §2.1, §2.2, §2.4), discretised on a uniform grid of N cells:

* v and θ = T_m² on the N + 1 nodes, ε (and ε_d, co-rotational) per cell (the P1/P0 layout of tegap);
* γ̇_j = (v_{j+1} − v_j)/(2h) per cell, σ_j = σ^e(ε_j) + ηγ̇_j;
* θ: D∂²θ by the 3-point stencil with zero-flux walls (half cells), heating f²γ̇² at a node = the mean
  of γ̇² over its cells; 1/τ in a cell from the mean θ of its two nodes;
* laws from `tegap.model.material.MaterialModel` (one source of physics for every solver).

**Momentum (the documented choice).** tegap runs ρ = 0 (v algebraic, an index-1 DAE), which `solve_ivp`
cannot take. Eliminating v through the uniform σ couples every cell to every other (the Jacobian is banded
plus a dense rank-one term, so a `jac_sparsity` is dense and the FD Jacobian costs N residuals). The
standard user trick that keeps the Jacobian banded is a *small density*: ρ∂_t v_i = (σ_i − σ_{i−1})/h on
the interior nodes, with ρ chosen so that momentum diffuses across the gap in `t_visc` ≪ every model time:
ρ = t_visc π² η/(2L²) (slowest viscous mode of ρ∂_t v = (η/2)∂²v). The quasi-static error is O(t_visc /
t_model); `rho_sensitivity` in the bench checks it at the probe. Rate control: v_0 = 0 and v_N = V are
carried as unknowns with zero rate (constant V), so every block has the same layout.

**Unknowns**, node-interleaved so the Jacobian is block tridiagonal: block i = [v_i, θ_i, ε_i (, ε_d,i)],
the cell fields of block N are dummies with zero rate. `jac_sparsity` is the exact structural pattern.

**Jacobian (measured).** `jac_sparsity` alone (scipy's `num_jac`, whose adaptive step is tuned per column)
stalls: on the stationary problem the step collapses to ~1e-7 near t ≈ 25 for rtol ≤ 1e-7, because the
v columns span ~10 decades (1/ρ rows beside O(1) rows). The default `jac_mode="colored"` is what a user then
writes: a `jac` callable doing the same grouped finite differences (3·m colours of the block-tridiagonal
pattern, step √u·max(|u|, scale)), returned as a CSC matrix on the same pattern; `jac_mode="sparsity"` keeps
scipy's own. scipy's BDF (the class `solve_ivp(method="BDF")` drives) is stepped directly to count steps without
storing every step's state (the 10⁵ grid would need gigabytes).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.integrate import BDF

from tegap.model.material import MaterialModel

log = logging.getLogger(__name__)

T_VISC = 1e-4  # default viscous diffusion time across the gap (model times here are ≥ ~1/r_m = 1)


def profile_value(spec, y: np.ndarray) -> np.ndarray:
    """An initial-field spec (number or `tegap.config.Profile`) at y (the few profile types used here)."""
    y = np.asarray(y, dtype=float)
    if isinstance(spec, (int, float)):
        return np.full(y.shape, float(spec))
    if spec.type == "uniform":
        return np.full(y.shape, float(spec.value))
    if spec.type == "tanh":
        s = 0.5 * (1.0 + np.tanh((y - spec.y0) / spec.width))
        return spec.left + (spec.right - spec.left) * s
    if spec.type == "step":
        return np.where(y < spec.y0, float(spec.left), float(spec.right))
    if spec.type == "table":
        return np.interp(y, np.asarray(spec.y, float), np.asarray(spec.values, float))
    raise ValueError(f"peer: unsupported profile type {spec.type!r}")


@dataclass
class PeerSystem:
    """The MOL system of one gap case: `rhs(t, u)`, `u0`, `sparsity`, `probe(u)`."""

    case: object
    rho: float
    model: MaterialModel = field(init=False)
    N: int = field(init=False)
    m: int = field(init=False)
    h: float = field(init=False)
    y: np.ndarray = field(init=False)
    n_rhs: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        c = self.case
        if c.gap is None or c.drive.control != "rate" or c.drive.value is None:
            raise ValueError("peer: gap case with constant rate control required")
        mat = c.material
        if mat.elasticity.law != "linear" or mat.density is not None or mat.meso.T1 is not None:
            raise ValueError("peer: linear elasticity, no density field, no aging only")
        self.model = MaterialModel(mat)
        self.N = int(c.gap.elements)
        self.m = 4 if mat.corotational else 3
        self.L = float(c.gap.L)
        self.h = self.L / self.N
        self.y = np.linspace(0.0, self.L, self.N + 1)
        self.V = float(c.drive.value)
        self.D = float(mat.meso.D)
        self.eta = float(mat.eta)

    @property
    def n(self) -> int:
        """Number of unknowns."""
        return self.m * (self.N + 1)

    # ------------------------------------------------------------------ state
    def u0(self) -> np.ndarray:
        """Initial state: linear v (quasi-static for uniform ε), ε, ε_d and θ = T_m² from the case."""
        ini = self.case.initial
        U = np.zeros((self.N + 1, self.m))
        U[:, 0] = self.V * self.y / self.L
        U[:, 1] = profile_value(ini.T_m, self.y) ** 2
        ym = 0.5 * (self.y[1:] + self.y[:-1])
        U[:-1, 2] = profile_value(ini.eps_e, ym)
        if self.m == 4:
            U[:-1, 3] = profile_value(ini.eps_d, ym)
        return U.ravel()

    def _fields(self, u: np.ndarray):
        U = u.reshape(self.N + 1, self.m)
        v, th, eps = U[:, 0], U[:, 1], U[:-1, 2]
        eps_d = U[:-1, 3] if self.m == 4 else np.zeros_like(eps)
        gd = (v[1:] - v[:-1]) / (2.0 * self.h)
        return U, v, th, eps, eps_d, gd

    def rhs(self, t: float, u: np.ndarray) -> np.ndarray:
        """du/dt (vectorised numpy; one call per residual evaluation)."""
        self.n_rhs += 1
        U, v, th, eps, eps_d, gd = self._fields(u)
        md = self.model
        th_c = 0.5 * (th[1:] + th[:-1])
        de, dd = md.strain_rates(eps, eps_d, gd, th_c)
        sig = md.stress(eps, eps_d, th_c, partials=False)["sig"] + self.eta * gd
        out = np.zeros_like(U)
        out[1:-1, 0] = (sig[1:] - sig[:-1]) / (self.rho * self.h)
        # θ: diffusion with zero-flux walls (half cells at the ends) + local reaction
        lap = np.empty_like(th)
        lap[1:-1] = th[2:] - 2.0 * th[1:-1] + th[:-2]
        lap[0] = 2.0 * (th[1] - th[0])
        lap[-1] = 2.0 * (th[-2] - th[-1])
        gd2 = gd * gd
        gd2_n = np.empty_like(th)
        gd2_n[1:-1] = 0.5 * (gd2[1:] + gd2[:-1])
        gd2_n[0], gd2_n[-1] = gd2[0], gd2[-1]
        react, _, _ = md.theta_local(th, np.sqrt(gd2_n))
        out[:, 1] = self.D * lap / (self.h * self.h) + react
        out[:-1, 2] = de
        if self.m == 4:
            out[:-1, 3] = dd
        return out.ravel()

    def sparsity(self) -> sp.csr_matrix:
        """Exact structural Jacobian pattern (block tridiagonal, per-field couplings)."""
        N1, m = self.N + 1, self.m
        V_, TH, E, ED = 0, 1, 2, 3
        # (row field, col field, block offset col − row) couplings
        deps = [
            (V_, V_, -1),
            (V_, V_, 0),
            (V_, V_, 1),
            (V_, E, -1),
            (V_, E, 0),
            (TH, TH, -1),
            (TH, TH, 0),
            (TH, TH, 1),
            (TH, V_, -1),
            (TH, V_, 0),
            (TH, V_, 1),
            (E, V_, 0),
            (E, V_, 1),
            (E, TH, 0),
            (E, TH, 1),
            (E, E, 0),
        ]
        if m == 4:
            deps += [
                (E, ED, 0),
                (ED, V_, 0),
                (ED, V_, 1),
                (ED, TH, 0),
                (ED, TH, 1),
                (ED, E, 0),
                (ED, ED, 0),
            ]
        rows, cols = [], []
        blk = np.arange(N1)
        for fr, fc, off in deps:
            b = blk[(blk + off >= 0) & (blk + off < N1)]
            rows.append(b * m + fr)
            cols.append((b + off) * m + fc)
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        return sp.csr_matrix((np.ones(r.size), (r, c)), shape=(self.n, self.n))

    def atol_vector(self, rtol: float, atol: float) -> np.ndarray:
        """Absolute tolerances: `atol` for θ and the strains, `rtol·|V|` for v.

        v is ≈ 0 in the solid next to the resting wall, where only atol would apply, and ∂_t v carries
        the round-off of σ amplified by 1/(ρh): a user learns to scale v's tolerance by V or BDF stalls.
        """
        a = np.full((self.N + 1, self.m), float(atol))
        a[:, 0] = max(float(atol), rtol * abs(self.V))
        return a.ravel()

    def probe(self, u: np.ndarray) -> dict[str, float]:
        """Wall stress σ(L) (last cell) and T_m at the moving wall."""
        U, v, th, eps, eps_d, gd = self._fields(u)
        sig = self.model.stress(eps[-1:], eps_d[-1:], 0.5 * (th[-2:-1] + th[-1:]))["sig"]
        return {
            "wall_stress": float(sig[0] + self.eta * gd[-1]),
            "T_m_wall": float(math.sqrt(max(th[-1], 0.0))),
        }


def colored_jacobian(sysm: PeerSystem, rtol: float, atol: float):
    """`jac(t, u)` for BDF: grouped forward differences on `sysm.sparsity()` (3·m colours)."""
    S = sysm.sparsity().tocoo()
    m = sysm.m
    idx = np.arange(sysm.n)
    color = ((idx // m) % 3) * m + idx % m
    scale = np.full((sysm.N + 1, m), 1.0)
    scale[:, 0] = max(abs(sysm.V), 1.0)
    scale = 1e-3 * scale.ravel()
    ncol = 3 * m
    by_color = [np.nonzero(color == k)[0] for k in range(ncol)]
    entry = [color[S.col] == k for k in range(ncol)]
    sq = math.sqrt(np.finfo(float).eps)
    pattern = sp.csc_matrix((np.arange(1, S.nnz + 1), (S.row, S.col)), shape=(sysm.n, sysm.n))
    order = pattern.data.astype(int) - 1  # CSC data position → COO entry

    def jac(t: float, u: np.ndarray) -> sp.csc_matrix:
        f0 = sysm.rhs(t, u)
        vals = np.empty(S.nnz)
        for k in range(ncol):
            cols = by_color[k]
            d = np.zeros(sysm.n)
            d[cols] = sq * np.maximum(np.abs(u[cols]), scale[cols])
            df = sysm.rhs(t, u + d) - f0
            sel = entry[k]
            vals[sel] = df[S.row[sel]] / d[S.col[sel]]
        J = pattern.copy()
        J.data = vals[order]
        return J

    return jac


def default_rho(case, t_visc: float = T_VISC) -> float:
    """ρ with a viscous diffusion time `t_visc` across the gap: ρ = t_visc π² η/(2L²)."""
    return t_visc * math.pi**2 * case.material.eta / (2.0 * case.gap.L**2)


@dataclass(frozen=True)
class PeerResult:
    """Probe at t_end and the integrator's counts."""

    probe: dict[str, float]
    wall_time_s: float
    steps: int
    newton_iters: (
        int  # BDF's nfev: one f evaluation per Newton iteration (FD Jacobian not included)
    )
    rhs_evals: int  # every rhs call, FD Jacobian columns included
    jac_evals: int
    lu: int
    n: int
    rho: float


def solve_peer(
    case,
    rtol: float,
    atol: float,
    *,
    rho: float | None = None,
    t_visc: float = T_VISC,
    t_end: float | None = None,
    jac_mode: str = "colored",
) -> PeerResult:
    """Integrate the peer to t_end with scipy BDF (sparse FD Jacobian, see module docstring)."""
    rho = default_rho(case, t_visc) if rho is None else rho
    sysm = PeerSystem(case, rho)
    t_end = float(case.time.t_end if t_end is None else t_end)
    if jac_mode == "colored":
        jac_kw = {"jac": colored_jacobian(sysm, rtol, atol)}
    elif jac_mode == "sparsity":
        jac_kw = {"jac_sparsity": sysm.sparsity()}
    else:
        raise ValueError(f"jac_mode must be 'colored' or 'sparsity', got {jac_mode!r}")
    t0 = time.perf_counter()
    solver = BDF(
        sysm.rhs,
        0.0,
        sysm.u0(),
        t_end,
        rtol=rtol,
        atol=sysm.atol_vector(rtol, atol),
        **jac_kw,
    )
    steps = 0
    while solver.status == "running":
        msg = solver.step()
        steps += 1
        if solver.status == "failed":
            raise RuntimeError(f"peer BDF failed at t = {solver.t}: {msg}")
    wall = time.perf_counter() - t0
    return PeerResult(
        probe=sysm.probe(solver.y),
        wall_time_s=wall,
        steps=steps,
        newton_iters=int(solver.nfev),
        rhs_evals=int(sysm.n_rhs),
        jac_evals=int(solver.njev),
        lu=int(solver.nlu),
        n=sysm.n,
        rho=rho,
    )
