"""Stress control with σ^e linear in ε: ε from the constraint instead of its own ODE (MODEL.md §3).

Under stress control `UniformSystem` carries (ε, ε_d, ½ − ε_d, u = ln θ, q = γ̇/T_m): γ̇' comes from d/dt
of σ = σ^e + ηγ̇ = Σ(t) (Eq. (1)), so the constraint itself is only an invariant of the ODEs. That
direction is neutral — nothing pulls a numerical solution back onto σ^e + ηγ̇ = Σ — and the local errors
of ε and q add up along it: on a flowing branch, where the meso equation and ε's own equation leave γ̇
free along a one-parameter family of steady states, γ̇ was off by 20–170× rtol (QA 7a).

For linear and aging elasticity (σ^e = K(θ)·ε, Eq. (40)) the constraint is solved for ε instead:

    ε = (Σ(t) − ηγ̇)/K(θ),   γ̇ = q·T_m,

so it holds to round-off at every step and the neutral direction is gone; ε is the better-conditioned
unknown to eliminate wherever the viscous stress is not the whole stress (γ̇ from (Σ − Kε)/η would be a
cancellation on the rest branch of the viscosity bifurcation, where ηγ̇ ≪ Σ). The reduced unknowns are
`UniformSystem`'s without ε; its right-hand side and Jacobian are reused through `expand` and the chain
rule ∂F/∂z + ∂F/∂ε ⊗ ∂ε/∂z. Quartic elasticity (Eq. (19)) keeps the full system: there ε(σ^e) is the root
of a cubic whose slope vanishes at the yield circle the run has to reach.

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

import numpy as np

from tegap.uniform.system import UniformSystem


def applies(system: UniformSystem) -> bool:
    """Stress control, η > 0 and σ^e linear in ε (no quartic K₂)."""
    return bool(system.lay.stress) and system.eta > 0 and system.mm.quartic_K2 is None


SWITCH = 4.0  # hysteresis of the choice between the two reductions (module docstring)


class _FromConstraint:
    """A reduced system z = y without the unknown `dropped`, which `value(t, y)` takes from σ^e + ηγ̇
    = Σ(t); the `UniformSystem` right-hand side and Jacobian through `expand` and the chain rule."""

    eliminated = ""  # the field's name (logs)

    def __init__(self, system: UniformSystem, dropped: int) -> None:
        self.system = system
        self.dropped = dropped
        self.keep = np.array([i for i in range(system.lay.n) if i != dropped])
        self.n = len(self.keep)

    def value(self, t: float, y: np.ndarray) -> float:
        raise NotImplementedError

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """∂value/∂y over the full layout (the dropped entry ignored)."""
        raise NotImplementedError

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
    """ε = (Σ(t) − ηγ̇)/K(θ), γ̇ = q·T_m: for the elastic-dominated side."""

    eliminated = "eps_e"

    def __init__(self, system: UniformSystem) -> None:
        super().__init__(system, system.lay.e)
        self.e = self.dropped

    def _modulus(self, y: np.ndarray) -> tuple[float, float]:
        """(K, dK/dθ) as σ^e per unit ε and its θ-derivative, at the state's ε_d and θ."""
        sy = self.system
        ed = float(y[sy.lay.d]) if sy.lay.corot else 0.0
        st = sy.mm.stress(1.0, ed, sy.theta_of(y))
        return float(st["sig"]), float(st["s_th"])

    def value(self, t: float, y: np.ndarray) -> float:
        sy = self.system
        gd = float(y[sy.lay.gd]) * sy.sqrt_theta_of(y)
        return (float(sy.drive.value(t)) - sy.eta * gd) / self._modulus(y)[0]

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """(θ = e^u, γ̇ = q e^{u/2}) ∂ε/∂q = −ηT_m/K and ∂ε/∂u = −(ηγ̇/2 + ε θ dK/dθ)/K."""
        sy, lay = self.system, self.system.lay
        K, dK = self._modulus(y)
        tm = sy.sqrt_theta_of(y)
        gd = float(y[lay.gd]) * tm
        deps = np.zeros(lay.n)
        deps[lay.gd] = -sy.eta * tm / K
        deps[lay.th] = -(0.5 * sy.eta * gd + float(y[self.e]) * sy.theta_of(y) * dK) / K
        return deps

    def leave(self, t: float, y: np.ndarray) -> float:
        """Root function (upward crossing ends the segment): |ηγ̇| − SWITCH·|σ^e|."""
        viscous, elastic = stress_parts(self.system, y)
        return viscous - SWITCH * elastic


class RateFromStress(_FromConstraint):
    """q = γ̇/T_m with γ̇ = (Σ(t) − σ^e(ε, ε_d, θ))/η (Eq. (1)), ε carried: for the viscous-dominated
    side (module docstring)."""

    eliminated = "gamma_dot"

    def __init__(self, system: UniformSystem) -> None:
        super().__init__(system, system.lay.gd)
        self.q = self.dropped

    def _stress(self, y: np.ndarray) -> dict:
        sy = self.system
        ed = float(y[sy.lay.d]) if sy.lay.corot else 0.0
        return sy.mm.stress(float(y[sy.lay.e]), ed, sy.theta_of(y))

    def value(self, t: float, y: np.ndarray) -> float:
        sy = self.system
        sig_e = float(self._stress(y)["sig"])
        return (float(sy.drive.value(t)) - sig_e) / (sy.eta * sy.sqrt_theta_of(y))

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """(θ = e^u, T_m = e^{u/2}) ∂q/∂ε = −∂σ^e/∂ε /(ηT_m), ∂q/∂ε_d = −∂σ^e/∂ε_d /(ηT_m),
        ∂q/∂u = −θ ∂σ^e/∂θ /(ηT_m) − ½q."""
        sy, lay = self.system, self.system.lay
        st = self._stress(y)
        eta_tm = sy.eta * sy.sqrt_theta_of(y)
        dq = np.zeros(lay.n)
        dq[lay.e] = -float(st["s_e"]) / eta_tm
        if lay.corot:
            dq[lay.d] = -float(st["s_d"]) / eta_tm
        dq[lay.th] = -sy.theta_of(y) * float(st["s_th"]) / eta_tm - 0.5 * float(y[self.q])
        return dq

    def leave(self, t: float, y: np.ndarray) -> float:
        """Root function (upward crossing ends the segment): |σ^e| − SWITCH·|ηγ̇|."""
        viscous, elastic = stress_parts(self.system, y)
        return elastic - SWITCH * viscous


def stress_parts(system: UniformSystem, y: np.ndarray) -> tuple[float, float]:
    """(|ηγ̇|, |σ^e|) of a full stress-control state."""
    lay = system.lay
    ed = float(y[lay.d]) if lay.corot else 0.0
    theta = system.theta_of(y)
    sig_e = float(system.mm.stress(float(y[lay.e]), ed, theta, partials=False)["sig"])
    gd = float(y[lay.gd]) * system.sqrt_theta_of(y)
    return abs(system.eta * gd), abs(sig_e)


Reduction = EpsFromStress | RateFromStress


def pick(system: UniformSystem, y: np.ndarray) -> Reduction:
    """The reduction for a segment starting at the full state y: γ̇ eliminated when |ηγ̇| > 2|σ^e|.
    Between ½ and 2 either amplifies by ≤ 2; ε is eliminated there because q = γ̇/T_m has no
    absolute tolerance while a carried ε has the case's atol (under Σ = 0, r = 1 exactly, and a
    relaxing ε of 5e-7 came out 1.3e-6 off at atol 1e-14 with γ̇ eliminated, 8e-8 with ε)."""
    viscous, elastic = stress_parts(system, y)
    return RateFromStress(system) if viscous > 2.0 * elastic else EpsFromStress(system)


def reduction(system: UniformSystem, y: np.ndarray | None = None) -> Reduction | None:
    """None where no reduction applies (the full system is integrated); else `pick` at y, or
    `EpsFromStress` when no state is given."""
    if not applies(system):
        return None
    return EpsFromStress(system) if y is None else pick(system, y)


__all__ = ["SWITCH", "EpsFromStress", "RateFromStress", "applies", "pick", "reduction"]
