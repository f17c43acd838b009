"""Stress control: ε or γ̇ from the constraint σ^e + ηγ̇ = Σ instead of its own ODE (MODEL.md §3).

Under stress control `UniformSystem` carries (ε, ε_d, ½ − ε_d, u = ln θ, q = γ̇/T_m): γ̇' comes from d/dt
of σ = σ^e + ηγ̇ = Σ(t) (Eq. (1)), so the constraint itself is only an invariant of the ODEs. That
direction is neutral — nothing pulls a numerical solution back onto σ^e + ηγ̇ = Σ — and the local errors
of ε and q add up along it: on a flowing branch, where the meso equation and ε's own equation leave γ̇
free along a one-parameter family of steady states, γ̇ was off by 20–170× rtol (QA 7a).

The constraint is solved for ε instead (linear and aging elasticity, σ^e = K(θ)·ε, Eq. (40)):

    ε = (Σ(t) − ηγ̇)/K(θ),   γ̇ = q·T_m,

and for quartic elasticity (Eq. (19)) the root of σ^e(ε, ε_d) = Σ − ηγ̇ on the branch through ε = 0,
so it holds to round-off at every step and the neutral direction is gone; ε is the better-conditioned
unknown to eliminate wherever the viscous stress is not the whole stress (γ̇ from (Σ − Kε)/η would be a
cancellation on the rest branch of the viscosity bifurcation, where ηγ̇ ≪ Σ). The reduced unknowns are
`UniformSystem`'s without ε; its right-hand side and Jacobian are reused through `expand` and the chain
rule ∂F/∂z + ∂F/∂ε ⊗ ∂ε/∂z. That root's slope vanishes at the branch's peak (the yield circle for
ε_d = 0, which a static-yield run has to reach): within ∂σ^e/∂ε < K₁'/SWITCH of it the full system runs
(QA 10b: with the full system throughout, a quartic creep drifted to 3.5e-6 and γ̇ was 831× rtol off).

Which unknown to eliminate depends on which part of the stress dominates. ε = (Σ − ηγ̇)/K cancels when
the viscous stress is most of Σ (large η, or the first instants of a creep from rest): the relative error
of ε is then that of γ̇ times ηγ̇/σ^e (400× rtol in ε at ηγ̇/σ^e ≈ 13, QA 9b). There γ̇ is eliminated
instead (`RateFromStress`: γ̇ = (Σ − σ^e)/η, q = γ̇/T_m, ε carried), and its relative error is that of ε
times σ^e/(ηγ̇). `pick` chooses at a segment start by r = |ηγ̇|/|σ^e| (γ̇ eliminated when r > 2), and
each reduction's `leave` is a root function that ends the segment once the other one is better by
`SWITCH` (r = 4 leaving ε-elimination, r = ¼ leaving γ̇-elimination): the amplification stays ≤ 4 and
the hysteresis keeps a drive whose r hovers near 1 (Σ crossing zero: r = 1 there) from chattering.
"""

from __future__ import annotations

import abc

import numpy as np

from tegap.model import elasticity
from tegap.uniform.system import UniformSystem


def applies(system: UniformSystem) -> bool:
    """Stress control with η > 0."""
    return bool(system.lay.stress) and system.eta > 0


SWITCH = 4.0  # hysteresis of the choice between the two reductions (module docstring)


class _FromConstraint(abc.ABC):
    """A reduced system z = y without the unknown `dropped`, which `value(t, y)` takes from σ^e + ηγ̇
    = Σ(t); the `UniformSystem` right-hand side and Jacobian through `expand` and the chain rule."""

    eliminated = ""  # the field's name (logs)

    def __init__(self, system: UniformSystem, dropped: int) -> None:
        self.system = system
        self.dropped = dropped
        self.keep = np.array([i for i in range(system.lay.n) if i != dropped])
        self.n = len(self.keep)

    @abc.abstractmethod
    def value(self, t: float, y: np.ndarray) -> float:
        """The dropped unknown from σ^e + ηγ̇ = Σ(t) at the other unknowns of y."""

    @abc.abstractmethod
    def gradient(self, y: np.ndarray) -> np.ndarray:
        """∂value/∂y over the full layout (the dropped entry ignored)."""

    def expand(self, t: float, z: np.ndarray) -> np.ndarray:
        """The full `UniformSystem` state with the dropped unknown from the constraint."""
        y = np.empty(self.system.lay.n)
        y[self.keep] = z
        y[self.dropped] = 0.0
        y[self.dropped] = self.value(t, y)
        return y

    def reduce(self, y: np.ndarray) -> np.ndarray:
        return np.array(y, dtype=float)[self.keep]

    def rhs(self, t: float, z: np.ndarray) -> np.ndarray:
        return self.system.rhs(t, self.expand(t, z))[self.keep]

    def jac(self, t: float, z: np.ndarray) -> np.ndarray:
        """∂F/∂z = ∂F/∂z|_dropped + ∂F/∂dropped ⊗ ∂dropped/∂z."""
        y = self.expand(t, z)
        J = self.system.jac(t, y)
        full = J + np.outer(J[:, self.dropped], self.gradient(y))
        return full[np.ix_(self.keep, self.keep)]


class EpsFromStress(_FromConstraint):
    """ε with σ^e(ε, ε_d, θ) = Σ(t) − ηγ̇, γ̇ = q·T_m: for the elastic-dominated side (linear and aging
    elasticity: ε = (Σ − ηγ̇)/K(θ); quartic: the root on the inner branch, `elasticity.shear_strain`)."""

    eliminated = "eps_e"

    def __init__(self, system: UniformSystem) -> None:
        super().__init__(system, system.lay.e)
        self.e = self.dropped

    def value(self, t: float, y: np.ndarray) -> float:
        sy = self.system
        gd = float(y[sy.lay.gd]) * sy.sqrt_theta_of(y)
        ed = float(y[sy.lay.d]) if sy.lay.corot else 0.0
        K = float(sy.mm.modulus(sy.theta_of(y))[0])
        target = float(sy.drive.value(t)) - sy.eta * gd
        return elasticity.shear_strain(target, ed, K, sy.mm.quartic_K2)[0]

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """From ∂C = 0, C = σ^e + ηγ̇ − Σ (θ = e^u, γ̇ = q e^{u/2}): ∂ε/∂q = −ηT_m/s_e,
        ∂ε/∂ε_d = −s_d/s_e, ∂ε/∂u = −(ηγ̇/2 + θ ∂σ^e/∂θ)/s_e, s_e = ∂σ^e/∂ε (linear: K)."""
        sy, lay = self.system, self.system.lay
        st = _stress(sy, y)
        s_e = float(st["s_e"])
        tm = sy.sqrt_theta_of(y)
        gd = float(y[lay.gd]) * tm
        deps = np.zeros(lay.n)
        deps[lay.gd] = -sy.eta * tm / s_e
        if lay.corot:
            deps[lay.d] = -float(st["s_d"]) / s_e
        theta = sy.theta_of(y)
        deps[lay.th] = (
            -(0.5 * sy.eta * gd + theta * float(st["s_th"])) / s_e * sy.theta_chain(theta)
        )
        return deps

    def leave(self, t: float, y: np.ndarray) -> float:
        """Root function (upward crossing ends the segment): |ηγ̇| − SWITCH·|σ^e|, relative to their sum;
        quartic elasticity also ends it where ∂σ^e/∂ε falls to 1/SWITCH of K₁ − K₂ε_d² (its inverse, and
        ∂ε/∂z ∝ 1/s_e, would be singular at the branch's peak: the yield circle for ε_d = 0)."""
        viscous, elastic = stress_parts(self.system, y)
        g = (viscous - SWITCH * elastic) / max(viscous + elastic, 1e-300)
        stiff = _stiffness(self.system, y)
        return g if stiff is None else max(g, 1.0 / SWITCH - stiff)


class RateFromStress(_FromConstraint):
    """q = γ̇/T_m with γ̇ = (Σ(t) − σ^e(ε, ε_d, θ))/η (Eq. (1)), ε carried: for the viscous-dominated
    side (module docstring)."""

    eliminated = "gamma_dot"

    def __init__(self, system: UniformSystem) -> None:
        super().__init__(system, system.lay.gd)
        self.q = self.dropped

    def value(self, t: float, y: np.ndarray) -> float:
        sy = self.system
        sig_e = float(_stress(sy, y)["sig"])
        return (float(sy.drive.value(t)) - sig_e) / (sy.eta * sy.sqrt_theta_of(y))

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """(θ = e^u, T_m = e^{u/2}) ∂q/∂ε = −∂σ^e/∂ε /(ηT_m), ∂q/∂ε_d = −∂σ^e/∂ε_d /(ηT_m),
        ∂q/∂u = −θ ∂σ^e/∂θ /(ηT_m) − ½q."""
        sy, lay = self.system, self.system.lay
        st = _stress(sy, y)
        eta_tm = sy.eta * sy.sqrt_theta_of(y)
        dq = np.zeros(lay.n)
        dq[lay.e] = -float(st["s_e"]) / eta_tm
        if lay.corot:
            dq[lay.d] = -float(st["s_d"]) / eta_tm
        theta = sy.theta_of(y)
        dq[lay.th] = (
            -theta * float(st["s_th"]) / eta_tm - 0.5 * float(y[self.q])
        ) * sy.theta_chain(theta)
        return dq

    def leave(self, t: float, y: np.ndarray) -> float:
        """Root function (upward crossing ends the segment): |σ^e| − SWITCH·|ηγ̇|."""
        viscous, elastic = stress_parts(self.system, y)
        return elastic - SWITCH * viscous


def _stress(system: UniformSystem, y: np.ndarray) -> dict:
    """σ^e and its partials at a full state."""
    lay = system.lay
    ed = float(y[lay.d]) if lay.corot else 0.0
    return system.mm.stress(float(y[lay.e]), ed, system.theta_of(y))


def _stiffness(system: UniformSystem, y: np.ndarray) -> float | None:
    """Quartic: ∂σ^e/∂ε / (K₁ − K₂ε_d²), 1 at ε = 0 and 0 at the branch's peak; None otherwise."""
    K2 = system.mm.quartic_K2
    if K2 is None:
        return None
    lay = system.lay
    ed = float(y[lay.d]) if lay.corot else 0.0
    k = float(system.mm.modulus(system.theta_of(y))[0]) - K2 * ed * ed
    return float(_stress(system, y)["s_e"]) / k if k > 0 else 0.0


def stress_parts(system: UniformSystem, y: np.ndarray) -> tuple[float, float]:
    """(|ηγ̇|, |σ^e|) of a full stress-control state."""
    lay = system.lay
    ed = float(y[lay.d]) if lay.corot else 0.0
    theta = system.theta_of(y)
    sig_e = float(system.mm.stress(float(y[lay.e]), ed, theta, partials=False)["sig"])
    gd = float(y[lay.gd]) * system.sqrt_theta_of(y)
    return abs(system.eta * gd), abs(sig_e)


Reduction = EpsFromStress | RateFromStress


def pick(system: UniformSystem, y: np.ndarray) -> Reduction | None:
    """The reduction for a segment starting at the full state y: γ̇ eliminated when |ηγ̇| > 2|σ^e|.
    Between ½ and 2 either amplifies by ≤ 2; ε is eliminated there because q = γ̇/T_m has no
    absolute tolerance while a carried ε has the case's atol (under Σ = 0, r = 1 exactly, and a
    relaxing ε of 5e-7 came out 1.3e-6 off at atol 1e-14 with γ̇ eliminated, 8e-8 with ε).
    Quartic elasticity within 2/SWITCH of its branch's peak in ∂σ^e/∂ε (close to static yield):
    None, the full system (ε and q integrated, the constraint an invariant re-imposed at segment
    starts), because ε(σ^e) is singular there."""
    if not system.log_theta:
        # θ itself is carried (a start far below the heating level, `integrate._theta_form`): there
        # q = γ̇/T_m ∝ (θ₀ + at)^(−½) is as singular as ln θ, so γ̇ comes from the constraint
        return RateFromStress(system)
    viscous, elastic = stress_parts(system, y)
    if viscous > 2.0 * elastic:
        return RateFromStress(system)
    stiff = _stiffness(system, y)
    if stiff is not None and stiff < 2.0 / SWITCH:
        return None
    return EpsFromStress(system)


def reduction(system: UniformSystem, y: np.ndarray | None = None) -> Reduction | None:
    """None where no reduction applies (the full system is integrated); else `pick` at y, or
    `EpsFromStress` when no state is given."""
    if not applies(system):
        return None
    return EpsFromStress(system) if y is None else pick(system, y)


__all__ = ["SWITCH", "EpsFromStress", "RateFromStress", "applies", "pick", "reduction"]
