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
"""

from __future__ import annotations

import numpy as np

from tegap.uniform.system import UniformSystem


def applies(system: UniformSystem) -> bool:
    """Stress control, η > 0 and σ^e linear in ε (no quartic K₂)."""
    return bool(system.lay.stress) and system.eta > 0 and system.mm.quartic_K2 is None


class EpsFromStress:
    """The reduced system z = y without ε, for `integrate_leg`."""

    def __init__(self, system: UniformSystem) -> None:
        self.system = system
        self.e = system.lay.e
        self.keep = np.array([i for i in range(system.lay.n) if i != self.e])
        self.n = len(self.keep)

    # ------------------------------------------------------------------ maps
    def _modulus(self, y: np.ndarray) -> tuple[float, float]:
        """(K, dK/dθ) as σ^e per unit ε and its θ-derivative, at the state's ε_d and θ."""
        sy = self.system
        ed = float(y[sy.lay.d]) if sy.lay.corot else 0.0
        st = sy.mm.stress(1.0, ed, sy.theta_of(y))
        return float(st["sig"]), float(st["s_th"])

    def eps(self, t: float, y: np.ndarray) -> float:
        """ε = (Σ(t) − ηγ̇)/K(θ), γ̇ = q·T_m."""
        sy = self.system
        gd = float(y[sy.lay.gd]) * sy.sqrt_theta_of(y)
        return (float(sy.drive.value(t)) - sy.eta * gd) / self._modulus(y)[0]

    def expand(self, t: float, z: np.ndarray) -> np.ndarray:
        """The full `UniformSystem` state with ε from the constraint."""
        y = np.empty(self.system.lay.n)
        y[self.keep] = z
        y[self.e] = 0.0
        y[self.e] = self.eps(t, y)
        return y

    def reduce(self, y: np.ndarray) -> np.ndarray:
        return np.array(y, dtype=float)[self.keep]

    # ------------------------------------------------------------------ F and J
    def rhs(self, t: float, z: np.ndarray) -> np.ndarray:
        return self.system.rhs(t, self.expand(t, z))[self.keep]

    def jac(self, t: float, z: np.ndarray) -> np.ndarray:
        """∂F/∂z = ∂F/∂z|_ε + ∂F/∂ε ⊗ ∂ε/∂z, with (θ = e^u, γ̇ = q e^{u/2})
        ∂ε/∂q = −ηT_m/K and ∂ε/∂u = −(ηγ̇/2 + ε θ dK/dθ)/K."""
        sy, lay = self.system, self.system.lay
        y = self.expand(t, z)
        J = sy.jac(t, y)
        K, dK = self._modulus(y)
        tm = sy.sqrt_theta_of(y)
        theta = sy.theta_of(y)
        gd = float(y[lay.gd]) * tm
        deps = np.zeros(lay.n)
        deps[lay.gd] = -sy.eta * tm / K
        deps[lay.th] = -(0.5 * sy.eta * gd + float(y[self.e]) * theta * dK) / K
        full = J + np.outer(J[:, self.e], deps)
        return full[np.ix_(self.keep, self.keep)]


def reduction(system: UniformSystem) -> EpsFromStress | None:
    """`EpsFromStress` where it applies, else None (the full system is integrated)."""
    return EpsFromStress(system) if applies(system) else None


__all__ = ["EpsFromStress", "applies", "reduction"]
