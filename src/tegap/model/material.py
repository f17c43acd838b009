"""One TE material, bound once from a `tegap.config.Material` and evaluated vectorised at any points.

Both solvers call these methods (the uniform core with scalars, the gap solver with arrays at quadrature
points), so the physics lives in one place. `K_scale`, `lam_scale` carry a density dependence K(ρ₂)/K and
λ(ρ₂)/λ (MODEL.md §2.6); they default to 1.

Energy bookkeeping (MODEL.md §2.7), per unit volume, with s = ε² + ε_d² and g = 1/τ:
    e_el = w_el(ε, ε_d; K(θ)),  e_m = ½Aθ,  A = 2β/r_m,  β = 2η/f²
    elastic relaxation   D_el = 2g(σ^e ε + σ^e_11 ε_d)          (→ micro, Eq. (A2) term (K/τ)ε²)
    meso relaxation      D_m  = β h θ                            (→ micro)
    heating not reaching θ  D_h = 2η(1 − h)γ̇²   (0 unless Eq. (41); Eq. (41) is not energy-compliant)
    aging source         S_K  = s K'(θ) ∂_tθ   (Eq. (40) is not energy-compliant; reported apart)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tegap.model import elasticity, meso, relaxation, strain

ArrayLike = np.ndarray | float


@dataclass(frozen=True)
class MaterialModel:
    """The constitutive functions of one material (a frozen config `Material`)."""

    material: object  # tegap.config.Material (kept untyped here: model does not import config)

    # ---------------------------------------------------------------- parameters
    @property
    def K(self) -> float:
        return self.material.K

    @property
    def eta(self) -> float:
        return self.material.eta

    @property
    def corotational(self) -> bool:
        return self.material.corotational

    @property
    def quartic_K2(self) -> float | None:
        e = self.material.elasticity
        return e.K2 if e.law == "quartic" else None

    @property
    def beta(self) -> float:
        m = self.material.meso
        return meso.beta(self.eta, m.f)

    @property
    def capacity(self) -> float:
        """A of e_m = ½Aθ."""
        m = self.material.meso
        return meso.capacity(self.eta, m.f, m.r_m)

    # ---------------------------------------------------------------- laws
    def inv_tau(self, theta: ArrayLike, lam_scale: ArrayLike = 1.0, derivative: bool = True):
        """(1/τ, d(1/τ)/dθ), Eq. (9a)/(11); the derivative None unless `derivative`."""
        return relaxation.rate(theta, self.material.relaxation, lam_scale, derivative)

    def modulus(self, theta: ArrayLike, K_scale: ArrayLike = 1.0):
        """(K, dK/dθ): constant, or aging Eq. (40)."""
        e = self.material.elasticity
        K0 = self.K * np.asarray(K_scale, dtype=float)
        if e.law == "aging":
            return elasticity.aging_modulus(theta, K0, e.Delta, e.alpha, e.T1)
        K = K0 + 0.0 * np.asarray(theta, dtype=float)
        return K, np.zeros_like(K)

    def resting_strain(self, sigma: ArrayLike, K_scale: ArrayLike = 1.0) -> np.ndarray:
        """ε with σ^e(ε, ε_d = 0; T_m = 0) = Σ: the state at rest that holds a stress Σ (γ̇ = 0, T_m = 0,
        τ = ∞). Linear/aging: Σ/K(0); quartic Eq. (19): the root of K₁ε − K₂ε³ = Σ inside the yield
        circle (Newton from Σ/K₁, monotone: the function is increasing and concave there); NaN where
        |Σ| exceeds the static yield stress (no state at rest holds it)."""
        sig = np.asarray(sigma, dtype=float)
        K1, _ = self.modulus(0.0, K_scale)
        K1 = np.asarray(K1, dtype=float)
        e = sig / K1
        K2 = self.quartic_K2
        if K2 is None:
            return e
        a = np.abs(sig)
        r_y = np.sqrt(K1 / (3.0 * K2))
        sig_y = K1 * r_y - K2 * r_y**3
        x = a / K1
        for _ in range(100):
            f = K1 * x - K2 * x**3 - a
            step = f / np.maximum(K1 - 3.0 * K2 * x**2, 1e-12 * K1)
            x = np.minimum(x - step, r_y)
            if np.all(np.abs(step) <= 1e-15 * np.maximum(x, 1e-300)):
                break
        return np.where(a <= sig_y, np.sign(sig) * x, np.nan)

    def stress(
        self,
        eps: ArrayLike,
        eps_d: ArrayLike,
        theta: ArrayLike,
        K_scale: ArrayLike = 1.0,
        *,
        partials: bool = True,
    ):
        """σ^e, σ^e_11 and derivatives: dict with sig, sig_d, s_e, s_d, sd_d, s_th, sd_th.

        `partials=False`: sig and sig_d only (a residual needs no derivatives; at 10⁵ gap elements
        the derivative arrays cost a tenth of a residual evaluation)."""
        if not partials:
            if self.material.elasticity.law == "aging":
                K = self.modulus(theta, K_scale)[0]
            else:  # `modulus` without its broadcast to θ's shape and its zero derivative
                K = self.K * np.asarray(K_scale, dtype=float)
            return dict(
                zip(("sig", "sig_d"), elasticity.stress_values(eps, eps_d, K, self.quartic_K2))
            )
        K, dK = self.modulus(theta, K_scale)
        sig, sig_d, s_e, s_d, sd_d = elasticity.stress(eps, eps_d, K, self.quartic_K2)
        safe = np.where(K != 0, K, 1.0)
        ratio = dK / safe  # σ is linear in K (K₁ for quartic): ∂σ/∂θ = σ_lin K'/K
        if self.quartic_K2 is None:
            s_th, sd_th = ratio * sig, ratio * sig_d
        else:
            s_th = dK * np.asarray(eps)
            sd_th = dK * np.asarray(eps_d)
        return {
            "sig": sig,
            "sig_d": sig_d,
            "s_e": s_e,
            "s_d": s_d,
            "sd_d": sd_d,
            "s_th": s_th,
            "sd_th": sd_th,
        }

    def strain_rates(self, eps, eps_d, gamma_dot, theta, lam_scale: ArrayLike = 1.0):
        """(∂_tε, ∂_tε_d) of Eq. (12) (or Eq. (3a)) at the local θ."""
        g, _ = self.inv_tau(theta, lam_scale)
        return strain.rates(eps, eps_d, gamma_dot, g, self.corotational)

    def theta_local(self, theta, gamma_dot, derivatives: bool = True):
        """Reaction part of ∂_tθ and its θ, γ̇ derivatives (Eq. (8) / (41)); None unless
        `derivatives`."""
        m = self.material.meso
        return meso.local_rate(theta, gamma_dot, m.r_m, m.f, m.T1, derivatives)

    # ---------------------------------------------------------------- energy
    def elastic_energy(self, eps, eps_d, theta, K_scale: ArrayLike = 1.0) -> np.ndarray:
        K, _ = self.modulus(theta, K_scale)
        if self.quartic_K2 is None:
            return elasticity.linear_energy(eps, eps_d, K)
        return elasticity.quartic_energy(eps, eps_d, K, self.quartic_K2)

    def meso_energy(self, theta) -> np.ndarray:
        return 0.5 * self.capacity * np.asarray(theta, dtype=float)

    def dissipation(
        self, eps, eps_d, theta, gamma_dot, K_scale=1.0, lam_scale=1.0, *, stress=None, g=None
    ) -> dict:
        """Local dissipation and non-compliant terms (see module docstring); all ≥ 0 but S_K.

        `stress` (the dict of `stress`) and `g` = 1/τ may be passed when already evaluated at the
        same point (the gap residual); they are recomputed otherwise."""
        st = self.stress(eps, eps_d, theta, K_scale) if stress is None else stress
        if g is None:
            g, _ = self.inv_tau(theta, lam_scale)
        out = {"elastic": 2.0 * g * (st["sig"] * eps + st["sig_d"] * eps_d)}
        out.update(self.meso_dissipation(theta, gamma_dot))
        return out

    def meso_dissipation(self, theta, gamma_dot) -> dict:
        """The θ-only terms of `dissipation`: meso βhθ, viscous 2ηγ̇², lost heating 2η(1−h)γ̇²."""
        h = meso.heating_weight(theta, self.material.meso.T1)
        gd2 = np.square(gamma_dot)
        return {
            "meso": self.beta * h * np.asarray(theta, dtype=float),
            "viscous": 2.0 * self.eta * gd2,
            "heating_lost": 2.0 * self.eta * (1.0 - h) * gd2,
        }

    def aging_source(self, eps, eps_d, theta, theta_rate, K_scale=1.0) -> np.ndarray:
        """S_K = ∂w_el/∂K · K'(θ) ∂_tθ: energy Eq. (40) creates or destroys without a flux."""
        _, dK = self.modulus(theta, K_scale)
        s = np.square(eps) + np.square(eps_d)
        return s * dK * np.asarray(theta_rate)


def density_scale(law, rho2: ArrayLike, base: float) -> np.ndarray:
    """p(ρ₂)/p for a `tegap.config.DensityLaw` (linear, exponential, or table of absolute values)."""
    rho2 = np.asarray(rho2, dtype=float)
    if law.law == "linear":
        return 1.0 + law.slope * (rho2 - 1.0)
    if law.law == "exponential":
        return np.exp(law.slope * (rho2 - 1.0))
    xs = np.array([a for a, _ in law.table])
    ys = np.array([b for _, b in law.table])
    return np.interp(rho2, xs, ys) / base


def uniform_density_material(material):
    """The material at a uniform frozen structure density, with K(ρ₂) and λ(ρ₂) folded in.

    The gap solver evaluates K(ρ₂)/K and λ(ρ₂)/λ at its points (MODEL.md §2.6); a uniform case has one
    ρ₂ everywhere, so the ODE core takes K·k(ρ₂) and the rate prefactor (λ, λ₁ or 1/τ₀) times l(ρ₂),
    and no density. K₂ of the quartic energy does not depend on ρ₂ (`tegap.gap.density`). Returns the
    material unchanged without a density section; a non-uniform or mobile density is not uniform and
    raises ValueError (the caller's solver choice excludes it)."""
    import dataclasses

    d = material.density
    if d is None:
        return material
    if d.mode != "frozen" or d.profile.type != "uniform":
        raise ValueError("only a uniform frozen density has a uniform-core equivalent")
    rho2 = float(d.profile.value)
    relax = material.relaxation
    k = float(density_scale(d.K, rho2, material.K))
    lam = float(density_scale(d.lambda1, rho2, relaxation.prefactor(relax)))
    field = {
        "constant": "tau",
        "power": "lambda_",
        "hybrid": "lambda1",
        "herschel_bulkley": "lambda1",
    }
    name = field[relax.law]
    value = getattr(relax, name)
    new_relax = dataclasses.replace(relax, **{name: value / lam if name == "tau" else value * lam})
    return dataclasses.replace(material, K=material.K * k, relaxation=new_relax, density=None)
