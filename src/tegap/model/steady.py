"""Steady (critical) states of the TE equations, shared by both solvers' critical starts.

At a rate γ̇ the steady state is θ = f²γ̇² (Eq. (8) at rest), x = γ̇τ(θ) and, co-rotational (Eq. (5)),
ε^c = x/(1+4x²), ε_d^c = 2x²/(1+4x²), or ε^c = x in small strain (Eq. (3a)). Under a stress Σ the steady
rate solves the flow curve σ(γ̇) = σ^e(ε^c(γ̇)) + ηγ̇ = Σ (MODEL.md U2). `flowing_rate` takes the largest
root where σ rises through Σ (a falling root is no stable steady state) whose state lies inside the yield
circle ε² + ε_d² < K₁/(3K₂) of the quartic energy (Eq. (18)): outside it elasticity is lost (MODEL.md
§2.3), and the largest rising root can lie there while an inner one exists — a co-rotational quartic
flow curve rises, falls past the circle and rises again with ηγ̇ (K₁ = 1, K₂ = 3.33, η = 0.05, τ = 1,
Σ = 0.15: both solvers started at γ̇ = 2.64 with r = 1.55 r_Y, where the inner root is γ̇ = 0.08).

Everything broadcasts: a scalar Σ against material scales (K(ρ₂), λ(ρ₂)) given per point.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from tegap.model import elasticity, relaxation, strain

DECADES = 24  # the scan below the bound |Σ|/η (σ^e ≥ 0 on the flow curve, so σ(γ̇) ≥ ηγ̇)
PER_DECADE = 20
BISECTIONS = 60  # a grid cell spans a factor 10^(1/20) = 1.12: 60 halvings reach round-off


@dataclass(frozen=True)
class FlowingState:
    """The steady rate under a stress, per point.

    gamma_dot: the rate with the sign of Σ (0 where no rising root lies inside the yield circle);
    outer_gamma_dot: the largest rising root where only roots outside the circle exist (else 0);
    outer_radius: r/r_Y of that outer state (NaN where there is none)."""

    gamma_dot: np.ndarray
    outer_gamma_dot: np.ndarray
    outer_radius: np.ndarray

    @property
    def beyond_yield(self) -> np.ndarray:
        """Points whose only flowing steady states lie outside the yield circle."""
        return self.outer_gamma_dot != 0.0


def exact_relaxation(relax):
    """The relaxation law without the θ_reg smoothing of θ^p: below θ ≈ θ_reg it acts like n = 2 and
    makes a spurious low-rate flowing branch (Σ = 9.5 < Kε^c = 10 "flowed" at γ̇ ~ 1e-9 with ε ~ 1e16)."""
    if getattr(relax, "theta_reg", None) is None:
        return relax
    return dataclasses.replace(relax, theta_reg=1e-100)  # its derivative stays finite


def critical_strains(mm, gamma_dot: ArrayLike, lam_scale: ArrayLike = 1.0):
    """(ε^c, ε_d^c, θ) of the steady state at rate γ̇ (Eq. (5) or (3a); θ = f²γ̇²), dimensionless
    strains; rest (all 0) at γ̇ = 0."""
    gd = np.asarray(gamma_dot, dtype=float)
    theta = (mm.material.meso.f * gd) ** 2
    g, _ = relaxation.rate(
        theta, exact_relaxation(mm.material.relaxation), lam_scale, derivative=False
    )
    g = np.asarray(g, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(g > 0, gd / np.where(g > 0, g, 1.0), 0.0)
    if mm.corotational:
        e, ed = strain.critical_state(x)
        return np.asarray(e), np.asarray(ed), theta
    return x, np.zeros_like(x), theta


def flow_stress(mm, gamma_dot: ArrayLike, K_scale: ArrayLike = 1.0, lam_scale: ArrayLike = 1.0):
    """σ(γ̇) = σ^e(ε^c(γ̇)) + ηγ̇ on the steady state (the flow curve, MODEL.md U2)."""
    e, ed, th = critical_strains(mm, gamma_dot, lam_scale)
    return mm.stress(e, ed, th, K_scale, partials=False)["sig"] + mm.eta * np.asarray(gamma_dot)


def yield_radius(mm, gamma_dot: ArrayLike, K_scale: ArrayLike = 1.0, lam_scale: ArrayLike = 1.0):
    """r/r_Y = √((ε² + ε_d²)/(K₁/3K₂)) of the steady state at γ̇ (Eq. (18)); 0 for other energies."""
    K2 = mm.quartic_K2
    gd = np.asarray(gamma_dot, dtype=float)
    if K2 is None:
        return np.zeros(np.broadcast_shapes(gd.shape, np.shape(K_scale), np.shape(lam_scale)))
    e, ed, th = critical_strains(mm, gd, lam_scale)
    K1 = mm.modulus(th, K_scale)[0]
    margin = elasticity.yield_margin(e, ed, K1, K2)
    return np.sqrt(np.maximum(1.0 - margin, 0.0))


QUARTIC_DECADES = 6  # the scan's extra decades above |Σ|/η for a quartic energy (σ^e < 0 there)


def rate_grid(mm, sigma: float) -> np.ndarray:
    """The rates scanned for roots: 24 decades below |Σ|/η, relative to the case's own scales (a scan
    of γ̇ ∈ [1e-12, 1e12] missed a creep at 1e-10 /s written in ms, QA 8a); without η (ρ > 0) there is no
    bound: 24 decades around the meso rate r_m. |Σ|/η bounds the flowing root only where σ^e ≥ 0:
    a quartic σ^e = (K₁ − K₂r²)ε turns negative beyond r² = K₁/K₂, and its steady state can flow
    faster than Σ/η (QA 11b: small strain, power n = 1, ε = 1/λ = 1 at every rate, σ^e = −1, root
    γ̇ = 15 = 3Σ/η: refused as "no flowing steady state"), so 6 decades more are scanned there."""
    above = QUARTIC_DECADES if mm.quartic_K2 is not None else 0
    n = (DECADES + above) * PER_DECADE + 1
    if mm.eta > 0:
        top = abs(sigma) / mm.eta * 10.0**above
        return np.geomspace(top * 10.0 ** -(DECADES + above), top, n)
    r_m = float(mm.material.meso.r_m)
    half = DECADES / 2
    return np.geomspace(r_m * 10.0**-half, r_m * 10.0 ** (half + above), n)


GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)
EXTREMUM_ITERATIONS = 80


def _reveal_windows(F_at, cells: np.ndarray, vals: np.ndarray) -> None:
    """Make σ(γ̇) = Σ crossings narrower than a grid cell visible, in place: a local minimum of the grid
    values above 0 may hide a dip below Σ, a local maximum at or below 0 a bump above it (QA 11b: Σ
    1.0001 times the flow curve's local minimum flowed at γ̇ = 6.95, where the dip below Σ spans 0.04
    decades and the 20-per-decade scan saw none: the start took the lower branch, 0.298, or rest).
    The extremum between the neighbouring grid points (golden section in ln γ̇) replaces the grid
    point where it crosses 0, so the crossings on either side are ordinary grid cells."""
    mid, left, right = vals[1:-1], vals[:-2], vals[2:]
    dip = (mid < left) & (mid <= right) & (mid > 0)
    bump = (mid > left) & (mid >= right) & (mid <= 0)
    ii, cc = np.nonzero(dip | bump)
    if ii.size == 0:
        return
    i = ii + 1
    sign = np.where(dip[ii, cc], 1.0, -1.0)  # minimize sign·F

    def f(u):
        return sign * F_at(np.exp(u), cc)

    a, b = np.log(cells[i - 1, cc]), np.log(cells[i + 1, cc])
    for _ in range(EXTREMUM_ITERATIONS):
        c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
        lower = f(c) < f(d)
        a, b = np.where(lower, a, c), np.where(lower, d, b)
    x = np.exp(0.5 * (a + b))
    fx = F_at(x, cc)
    hit = np.where(sign > 0, fx <= 0, fx > 0)
    cells[i[hit], cc[hit]] = x[hit]
    vals[i[hit], cc[hit]] = fx[hit]


def flowing_rate(
    mm, sigma: float, K_scale: ArrayLike = 1.0, lam_scale: ArrayLike = 1.0
) -> FlowingState:
    """The steady rate under the stress Σ at each point (see the module docstring): a grid scan of
    σ(γ̇) − |Σ| over `rate_grid`, then bisection of the largest rising crossing inside the circle."""
    shape = np.broadcast_shapes(np.shape(K_scale), np.shape(lam_scale))
    if sigma == 0.0:  # no stress: the steady state is rest
        return FlowingState(np.zeros(shape), np.zeros(shape), np.full(shape, np.nan))
    # the scan runs once per distinct material (one for a uniform one, two for a step in ρ₂), in
    # chunks: all 10⁵ points of a gap at once were 481 × 10⁵ arrays, 35 s of `tegap check`
    K_s = np.broadcast_to(np.asarray(K_scale, dtype=float), shape).ravel()
    lam_s = np.broadcast_to(np.asarray(lam_scale, dtype=float), shape).ravel()
    pairs, inverse = np.unique(np.stack([K_s, lam_s], axis=1), axis=0, return_inverse=True)
    parts = [
        _flowing_columns(mm, sigma, pairs[i : i + CHUNK, 0][None], pairs[i : i + CHUNK, 1][None])
        for i in range(0, len(pairs), CHUNK)
    ]
    gd, outer_gd, outer_r = (
        np.concatenate([p[k] for p in parts])[inverse.ravel()] for k in range(3)
    )
    return FlowingState(gd.reshape(shape), outer_gd.reshape(shape), outer_r.reshape(shape))


CHUNK = 256  # distinct materials per scan: (481, 256) arrays


def _flowing_columns(mm, sigma: float, K_s: np.ndarray, lam_s: np.ndarray):
    """`flowing_rate` for the materials of the (1, P) rows K_s, λ_s: (γ̇, outer γ̇, outer r/r_Y), (P,)."""
    target = abs(sigma)
    rates = rate_grid(mm, sigma)
    grid = np.repeat(
        rates[:, None], K_s.shape[1], axis=1
    )  # per material: `_reveal_windows` edits it

    def F(gd):
        return flow_stress(mm, gd, K_s, lam_s) - target

    def F_at(gd, cc):
        return flow_stress(mm, gd, K_s[0, cc], lam_s[0, cc]) - target

    def inside(gd):
        return yield_radius(mm, gd, K_s, lam_s) < 1.0

    vals = F(grid)
    _reveal_windows(F_at, grid, vals)
    rising = (vals[:-1] <= 0) & (vals[1:] > 0)  # γ̇ = 0 itself (rest, any Σ holds) is no root
    cand = rising & inside(grid)[:-1]
    cols = np.arange(grid.shape[1])

    def largest_root(mask):
        last = mask.shape[0] - 1 - np.argmax(mask[::-1], axis=0)
        lo, hi = grid[last, cols][None], grid[last + 1, cols][None]
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            neg = F(mid) <= 0
            lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
        return last, 0.5 * (lo + hi)

    gd = np.zeros_like(K_s)
    found = np.zeros(K_s.shape, dtype=bool)
    while True:  # a cell the circle crosses: its root may lie outside, then the next one down
        todo = cand.any(axis=0)[None] & ~found
        if not np.any(todo):
            break
        last, root = largest_root(cand)
        ok = todo & inside(root)
        gd = np.where(ok, root, gd)
        found |= ok
        drop = (todo & ~ok)[0]
        cand[last[drop], cols[drop]] = False
    outer = rising.any(axis=0)[None] & ~found
    outer_gd, outer_r = np.zeros_like(K_s), np.full(K_s.shape, np.nan)
    if np.any(outer):
        _, root = largest_root(rising)
        outer_gd = np.where(outer, root, 0.0)
        outer_r = np.where(outer, yield_radius(mm, root, K_s, lam_s), np.nan)
    sgn = np.sign(sigma)
    return (sgn * gd)[0], (sgn * outer_gd)[0], outer_r[0]


@dataclass(frozen=True)
class StressStart:
    """The steady state a stress Σ holds, per point: flowing at `gamma_dot` (signed, 0 at rest), or at
    rest with ε = `eps_rest` (T_m = 0) where `at_rest`. `outer_radius` is r/r_Y where the start lies
    outside the yield circle (NaN elsewhere): the run then reports static yield at t = 0."""

    gamma_dot: np.ndarray
    at_rest: np.ndarray
    eps_rest: np.ndarray
    outer_radius: np.ndarray


def stress_start(
    mm, sigma: float, K_scale: ArrayLike = 1.0, lam_scale: ArrayLike = 1.0
) -> StressStart:
    """The critical start under a stress Σ (`initial.critical`, stress control), at each point:

    1. the flowing steady state of `flowing_rate` (largest rising root inside the yield circle);
    2. else rest holding Σ (σ^e(ε, 0; T_m = 0) = Σ, `resting_strain`), unless the only flowing state
       lies outside the circle and rest is no steady state (1/τ(0) > 0: ε relaxes);
    3. else the flowing state outside the circle (elasticity is lost there: static yield at t = 0).

    Raises CaseError where none exists: no flowing state, and Σ above the static yield stress at rest."""
    from tegap.errors import CaseError

    fs = flowing_rate(mm, sigma, K_scale, lam_scale)
    shape = fs.gamma_dot.shape
    nan = np.full(shape, np.nan)
    if sigma == 0.0:
        return StressStart(fs.gamma_dot, np.ones(shape, dtype=bool), np.zeros(shape), nan)
    none_inside = fs.gamma_dot == 0.0
    eps_rest = np.broadcast_to(mm.resting_strain(sigma, K_scale), shape)
    rest_holds = np.isfinite(eps_rest)
    relax = exact_relaxation(mm.material.relaxation)
    rest_steady = np.broadcast_to(
        np.asarray(relaxation.rate(np.zeros(shape), relax, lam_scale, derivative=False)[0]) == 0.0,
        shape,
    )
    at_rest = none_inside & rest_holds & (~fs.beyond_yield | rest_steady)
    outer = none_inside & ~at_rest & fs.beyond_yield
    if np.any(none_inside & ~at_rest & ~outer):
        raise CaseError(
            f"initial.critical under a stress {sigma:g}: no flowing steady state, and no state at "
            "rest holds it (above the static yield stress of the quartic energy, Eq. (18))",
            path="initial.critical",
            value=True,
            has_value=True,
            allowed="a drive before t = 0 (drive.initial_value) for which a steady state exists, "
            "or explicit initial values",
        )
    gd = np.where(outer, fs.outer_gamma_dot, fs.gamma_dot)
    return StressStart(
        gd, at_rest, np.where(at_rest, eps_rest, 0.0), np.where(outer, fs.outer_radius, np.nan)
    )


def start_outside_yield(mm, eps, eps_d, theta, K_scale: ArrayLike = 1.0) -> np.ndarray:
    """r/r_Y of a state (ε, ε_d, θ) where it lies outside the yield circle (Eq. (18)), else NaN;
    all NaN for energies without a yield circle."""
    K2 = mm.quartic_K2
    shape = np.broadcast_shapes(np.shape(eps), np.shape(eps_d), np.shape(K_scale))
    if K2 is None:
        return np.full(shape, np.nan)
    K1 = mm.modulus(theta, K_scale)[0]
    margin = np.broadcast_to(elasticity.yield_margin(eps, eps_d, K1, K2), shape)
    return np.where(margin < 0, np.sqrt(1.0 - margin), np.nan)
