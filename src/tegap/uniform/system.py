"""The uniform TE equations as a first-order ODE system y' = F(t, y) with its Jacobian (MODEL.md §3).

Unknowns (indices in `Layout`):

* ``e``  — ε ≡ ε^e_12;
* ``d``, ``c`` (co-rotational only) — ε_d ≡ ε^e_11 *and* its complement c = ½ − ε_d. Both are carried
  (the invariant ε_d + c = ½ is preserved exactly by the equations and attracts at rate 1/τ):
  ε uses 1 − 2ε_d = 2c, so the cancellation of MODEL.md §6 at γ̇τ ≫ 1 never happens, while ε_d itself
  keeps its full relative accuracy at γ̇τ ≪ 1. Eq. (12):
      ε' = 2cγ̇ − gε,   ε_d' = 2γ̇ε − gε_d,   c' = −(2γ̇ε − g(½ − c)),   g = 1/τ(θ) (Eq. (9a), (11));
  small strain (Eq. (3a)): ε' = γ̇ − gε.
* ``th`` — θ = T_m² (rate control, Eq. (8)/(41), linear in θ) or u = ln θ (stress control: T_m → 0 as the
  material comes to rest, u' = θ'/θ = −r_m h (1 − f²γ̇²/θ) stays O(1) while γ̇/T_m stays finite);
  `theta_form()` carries θ under stress control too, for a start far below the heating level, where
  θ rises linearly and ln θ is singular (`tegap.uniform.integrate._theta_form`).
* ``gd`` (stress control only) — q = γ̇/T_m, from d/dt of σ = σ^e + ηγ̇ = Σ(t):
      γ̇' = (Σ'(t) − ∂σ^e/∂ε ε' − ∂σ^e/∂ε_d ε_d' − ∂σ^e/∂θ θ')/η,   q' = γ̇'/T_m − ½ q u'.
  Carrying γ̇ (instead of evaluating (Σ − σ^e)/η) keeps its accuracy when σ^e → Σ (the bifurcation's
  rest branch, where Σ − Kε cancels); carrying it as q = γ̇/T_m keeps the ratio γ̇²/θ of the u equation
  accurate when both γ̇ and T_m vanish (MODEL.md §6: "ln θ and γ̇/T_m stay well behaved"). The algebraic
  relation σ^e + ηγ̇ = Σ is an invariant, re-imposed at every leg start; its drift is reported. For
  linear and aging elasticity `tegap.uniform.reduced` integrates this system without ε, taken from the
  constraint instead, so the relation holds to round-off (the invariant is neutral: it drifted).
* quadratures (no feedback into the state), per unit volume and divided by `E_scale`: work in ∫2σγ̇,
  ∫|2σγ̇|, the dissipations ∫D_el, ∫D_m, ∫D_h and the aging source ∫S_K (MODEL.md §2.7,
  `MaterialModel.dissipation`, `MaterialModel.aging_source`), and the total strain γ = ∫γ̇ dt.

All constitutive evaluations go through `tegap.model.material.MaterialModel`. The state block of the
Jacobian is analytic (from `tegap.model.strain.jacobian`, the θ-derivatives returned by the laws); the
curvature terms of σ^e in the γ̇ row (quartic, aging: zero for linear elasticity) and the quadrature rows
are central/forward differences of the same MaterialModel functions.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from tegap.model import strain as strain_law
from tegap.model.material import MaterialModel

QUAD = (
    "work_in",
    "work_abs",
    "dissipated_elastic",
    "dissipated_meso",
    "heating_lost",
    "aging_source",
    "gamma",
)
U_MIN = -740.0  # exp(U_MIN) ≈ 4e-322: the floor of θ = exp(u) in stress control
U_MAX = 700.0  # a trial Newton iterate beyond exp(700) is cut (the step then fails and shrinks)


@dataclass(frozen=True)
class Layout:
    """Positions of the unknowns in y."""

    corot: bool
    stress: bool

    @property
    def e(self) -> int:
        return 0

    @property
    def d(self) -> int | None:
        return 1 if self.corot else None

    @property
    def c(self) -> int | None:
        return 2 if self.corot else None

    @property
    def th(self) -> int:
        return 3 if self.corot else 1

    @property
    def gd(self) -> int | None:
        return self.th + 1 if self.stress else None

    @property
    def n_state(self) -> int:
        return self.th + 1 + (1 if self.stress else 0)

    @property
    def q0(self) -> int:
        return self.n_state

    @property
    def n(self) -> int:
        return self.n_state + len(QUAD)

    def quad(self, name: str) -> int:
        return self.q0 + QUAD.index(name)


@dataclass
class State:
    """Physical values decoded from y at time t."""

    t: float
    eps: float
    eps_d: float  # the accurate one of ε_d and ½ − c
    eps_d_raw: float  # ε_d as carried (used in the ε_d equation and in σ^e)
    comp: float  # c = ½ − ε_d (0.5 when small strain)
    theta: float
    gamma_dot: float
    sigma_drive: float | None  # Σ(t) in stress control


class UniformSystem:
    """F(t, y) and ∂F/∂y for one material and one drive leg."""

    def __init__(self, mm: MaterialModel, drive, stress: bool, E_scale: float) -> None:
        self.mm = mm
        self.drive = drive
        self.lay = Layout(bool(mm.corotational), bool(stress))
        self.E_scale = float(E_scale)
        self.eta = float(mm.eta)
        # stress control carries u = ln θ; `theta_form()` carries θ itself (a start far below the
        # drive's heating level, where ln θ is singular: `tegap.uniform.integrate`)
        self.log_theta = self.lay.stress

    def theta_form(self) -> UniformSystem:
        """This system with θ itself in the θ slot (stress control)."""
        other = copy.copy(self)
        other.log_theta = False
        return other

    def native(self, y: np.ndarray) -> np.ndarray:
        """A state in the canonical form (u = ln θ under stress control) in this system's form."""
        if self.log_theta or not self.lay.stress:
            return np.array(y, dtype=float)
        out = np.array(y, dtype=float)
        out[self.lay.th] = math.exp(min(max(float(y[self.lay.th]), U_MIN), U_MAX))
        return out

    def canonical(self, y: np.ndarray) -> np.ndarray:
        """A state in this system's form as the canonical one (u = ln θ under stress control)."""
        if self.log_theta or not self.lay.stress:
            return np.array(y, dtype=float)
        out = np.array(y, dtype=float)
        out[self.lay.th] = math.log(max(float(y[self.lay.th]), math.exp(U_MIN)))
        return out

    def theta_chain(self, theta: float) -> float:
        """∂(ln θ)/∂(the θ unknown): 1 for u = ln θ, 1/θ for θ."""
        return 1.0 if self.log_theta else 1.0 / theta

    def on_leg(self, t_end: float) -> UniformSystem:
        """This system on an integrator leg ending at `t_end`: the drive's left limit there
        (`DriveSignal.until`), so the leg's last step does not see the next leg's value."""
        leg = copy.copy(self)
        leg.drive = self.drive.until(t_end)
        return leg

    # ------------------------------------------------------------------ decode
    def theta_of(self, y: np.ndarray) -> float:
        v = float(y[self.lay.th])
        return math.exp(min(max(v, U_MIN), U_MAX)) if self.log_theta else v

    def sqrt_theta_of(self, y: np.ndarray) -> float:
        """T_m = exp(u/2) in stress control (√θ in `theta_form`)."""
        v = float(y[self.lay.th])
        if not self.log_theta:
            return math.sqrt(max(v, 0.0))
        return math.exp(0.5 * min(max(v, U_MIN), U_MAX))

    def decode(self, t: float, y: np.ndarray) -> State:
        lay = self.lay
        eps = float(y[lay.e])
        if lay.corot:
            ed, c = float(y[lay.d]), float(y[lay.c])
            ed_best = ed if ed < 0.25 else 0.5 - c
        else:
            ed, c, ed_best = 0.0, 0.5, 0.0
        theta = self.theta_of(y)
        if lay.stress:
            gd = float(y[lay.gd]) * self.sqrt_theta_of(y)
            sig = float(self.drive.value(t))
        else:
            gd = float(self.drive.value(t))
            sig = None
        return State(t, eps, ed_best, ed, c, theta, gd, sig)

    # ------------------------------------------------------------------ pieces
    def _state_rates(self, s: State) -> tuple[np.ndarray, dict]:
        """Right-hand side of the state block, plus intermediates for the Jacobian."""
        mm, lay = self.mm, self.lay
        out = np.zeros(lay.n_state)
        gd = s.gamma_dot
        if lay.corot:
            out[lay.e] = mm.strain_rates(s.eps, 0.0, 2.0 * s.comp * gd, s.theta)[0]
            out[lay.d] = mm.strain_rates(s.eps, s.eps_d_raw, gd, s.theta)[1]
            out[lay.c] = -mm.strain_rates(s.eps, 0.5 - s.comp, gd, s.theta)[1]
        else:
            out[lay.e] = mm.strain_rates(s.eps, 0.0, gd, s.theta)[0]
        val, v_th, v_gd = (float(a) for a in mm.theta_local(s.theta, gd))
        theta_rate = val
        out[lay.th] = val / s.theta if self.log_theta else val
        inter = {"theta_rate": theta_rate, "v_th": v_th, "v_gd": v_gd}
        if lay.stress:
            st = mm.stress(s.eps, s.eps_d_raw, s.theta)
            ed_rate = out[lay.d] if lay.corot else 0.0
            sig_rate = (
                float(st["s_e"]) * out[lay.e]
                + float(st["s_d"]) * ed_rate
                + float(st["s_th"]) * theta_rate
            )
            gdd = (self.drive.rate(s.t) - sig_rate) / self.eta
            tm = math.sqrt(s.theta)
            out[lay.gd] = gdd / tm - 0.5 * (s.gamma_dot / tm) * (val / s.theta)  # u' = θ'/θ
            inter["gdd"] = gdd
            inter["st"] = st
            inter["ed_rate"] = ed_rate
        return out, inter

    def integrands(self, s: State, theta_rate: float) -> np.ndarray:
        """Quadrature integrands (MODEL.md §2.7), divided by E_scale."""
        mm = self.mm
        st = mm.stress(s.eps, s.eps_d_raw, s.theta)
        sigma = (
            s.sigma_drive
            if s.sigma_drive is not None
            else float(st["sig"]) + self.eta * s.gamma_dot
        )
        power = 2.0 * sigma * s.gamma_dot
        diss = mm.dissipation(s.eps, s.eps_d_raw, s.theta, s.gamma_dot)
        src = float(mm.aging_source(s.eps, s.eps_d_raw, s.theta, theta_rate))
        q = np.array(
            [
                power,
                abs(power),
                float(diss["elastic"]),
                float(diss["meso"]),
                float(diss["heating_lost"]),
                src,
                0.0,
            ]
        )
        q /= self.E_scale
        q[-1] = s.gamma_dot
        return q

    # ------------------------------------------------------------------ F and J
    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        s = self.decode(t, y)
        state, inter = self._state_rates(s)
        return np.concatenate([state, self.integrands(s, inter["theta_rate"])])

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        """∂F/∂y: analytic state block; σ^e curvature terms and quadrature rows by differences."""
        lay, mm = self.lay, self.mm
        s = self.decode(t, y)
        n = lay.n
        J = np.zeros((n, n))
        state, inter = self._state_rates(s)
        g, G = (float(a) for a in mm.inv_tau(s.theta))
        # chain factor for θ-columns: ∂θ/∂(unknown) = 1 (θ) or θ (u = ln θ)
        dth = s.theta if self.log_theta else 1.0
        e, th = lay.e, lay.th
        gd = s.gamma_dot
        # rows of the strain equations: columns (e, d, c, th) and ∂/∂γ̇ (column gd in stress control)
        rows_gd: dict[int, float] = {}
        if lay.corot:
            je = strain_law.jacobian(s.eps, 0.0, 2.0 * s.comp * gd, g, True)
            J[e, e] = je["e_e"]
            J[e, lay.c] = 2.0 * gd * je["e_gd"]
            J[e, th] = je["e_g"] * G * dth
            rows_gd[e] = 2.0 * s.comp * je["e_gd"]
            jd = strain_law.jacobian(s.eps, s.eps_d_raw, gd, g, True)
            J[lay.d, e] = jd["d_e"]
            J[lay.d, lay.d] = jd["d_d"]
            J[lay.d, th] = jd["d_g"] * G * dth
            rows_gd[lay.d] = float(jd["d_gd"])
            jc = strain_law.jacobian(s.eps, 0.5 - s.comp, gd, g, True)
            J[lay.c, e] = -jc["d_e"]
            J[lay.c, lay.c] = jc["d_d"]
            J[lay.c, th] = -jc["d_g"] * G * dth
            rows_gd[lay.c] = -float(jc["d_gd"])
        else:
            je = strain_law.jacobian(s.eps, 0.0, gd, g, False)
            J[e, e] = je["e_e"]
            J[e, th] = je["e_g"] * G * dth
            rows_gd[e] = float(je["e_gd"])
        val, v_th, v_gd = inter["theta_rate"], inter["v_th"], inter["v_gd"]
        if lay.stress:
            J[th, th] = v_th - val / s.theta if self.log_theta else v_th
            rows_gd[th] = v_gd / s.theta if self.log_theta else v_gd
            for r, v in rows_gd.items():
                J[r, lay.gd] = v
            self._gd_row(J, s, state, inter, dth)
            self._to_ratio(J, s, state, inter)
        else:
            J[th, th] = v_th
        self._quad_rows(J, t, y)
        return J

    def _gd_row(self, J: np.ndarray, s: State, state: np.ndarray, inter: dict, dth: float) -> None:
        """Row of γ̇' = (Σ' − s_e ε' − s_d ε_d' − s_th θ')/η."""
        lay, mm = self.lay, self.mm
        st = inter["st"]
        s_e, s_d, s_th = float(st["s_e"]), float(st["s_d"]), float(st["s_th"])
        # θ' = θ u' in stress control: its row is θ·(row of u') + u'·∂θ/∂u on the th column
        if self.log_theta:
            theta_row = s.theta * J[lay.th, :].copy()
            theta_row[lay.th] += state[lay.th] * s.theta
        else:
            theta_row = J[lay.th, :].copy()
        row = -s_e * J[lay.e, :]
        if lay.corot:
            row -= s_d * J[lay.d, :]
        row -= s_th * theta_row
        # curvature of σ^e: ε'∂s_e + ε_d'∂s_d + θ'∂s_th (central differences; 0 for linear constant K)
        rates = (state[lay.e], inter["ed_rate"], inter["theta_rate"])
        cols = [(lay.e, "eps", 1.0)]
        if lay.corot:
            cols.append((lay.d, "eps_d", 1.0))
        cols.append((lay.th, "theta", dth))
        base = {"eps": s.eps, "eps_d": s.eps_d_raw, "theta": s.theta}
        for col, name, chain in cols:
            h = 1e-6 * max(abs(base[name]), 1e-6)
            plus, minus = dict(base), dict(base)
            plus[name] += h
            minus[name] = max(minus[name] - h, 0.0) if name == "theta" else minus[name] - h
            step = plus[name] - minus[name]
            sp = mm.stress(plus["eps"], plus["eps_d"], plus["theta"])
            sm = mm.stress(minus["eps"], minus["eps_d"], minus["theta"])
            curv = sum(
                r * (float(sp[k]) - float(sm[k])) / step
                for r, k in zip(rates, ("s_e", "s_d", "s_th"))
            )
            row[col] -= curv * chain
        J[lay.gd, : lay.n_state] = row[: lay.n_state] / self.eta

    def _to_ratio(self, J: np.ndarray, s: State, state: np.ndarray, inter: dict) -> None:
        """Change the last stress-control unknown from γ̇ to q = γ̇/T_m (T_m = e^{u/2}).

        On entry the gd column holds ∂F/∂γ̇ and the gd row ∂γ̇'/∂(·); on exit J is ∂F/∂(…, u, q) with
        q' = γ̇'/T_m − ½ q u'. (q keeps its accuracy relative to T_m as both vanish on the rest branch.)
        """
        lay = self.lay
        ns, th, gd = lay.n_state, lay.th, lay.gd
        tm = math.sqrt(s.theta)
        q = s.gamma_dot / tm
        c = self.theta_chain(s.theta)  # ∂(ln θ)/∂(θ unknown)
        J0 = J[:ns, :ns].copy()
        # columns: ∂γ̇/∂u = ½γ̇ (q fixed; ×c for the θ unknown), ∂γ̇/∂q = T_m
        Jc = J0.copy()
        Jc[:, th] = J0[:, th] + 0.5 * s.gamma_dot * c * J0[:, gd]
        Jc[:, gd] = tm * J0[:, gd]
        # row: q' = γ̇'/T_m − ½ q u', u' = θ'/θ (the θ row itself when u is the unknown)
        if self.log_theta:
            du, uprime = Jc[th, :], state[th]
        else:
            uprime = state[th] / s.theta
            du = Jc[th, :] / s.theta
            du[th] -= uprime / s.theta
        row = Jc[gd, :] / tm - 0.5 * q * du
        row[th] += -0.5 * c * inter["gdd"] / tm
        row[gd] += -0.5 * uprime
        Jc[gd, :] = row
        J[:ns, :ns] = Jc

    def _quad_rows(self, J: np.ndarray, t: float, y: np.ndarray) -> None:
        lay = self.lay
        base = self.rhs_quad(t, y)
        for j in range(lay.n_state):
            h = 1e-7 * max(abs(y[j]), 1e-8)
            yp = np.array(y, dtype=float)
            yp[j] += h
            J[lay.q0 :, j] = (self.rhs_quad(t, yp) - base) / h

    def rhs_quad(self, t: float, y: np.ndarray) -> np.ndarray:
        s = self.decode(t, y)
        _, inter = self._state_rates(s)
        return self.integrands(s, inter["theta_rate"])

    # ------------------------------------------------------------------ helpers
    def pack(
        self,
        eps: float,
        eps_d: float,
        theta: float,
        gamma_dot: float | None,
        comp: float | None = None,
    ) -> np.ndarray:
        """y from physical values (quadratures zero); `comp` = ½ − ε_d when known without cancellation;
        θ is floored for ln θ by the caller."""
        lay = self.lay
        y = np.zeros(lay.n)
        y[lay.e] = eps
        if lay.corot:
            y[lay.d] = eps_d
            y[lay.c] = 0.5 - eps_d if comp is None else comp
        y[lay.th] = math.log(theta) if self.log_theta else theta
        if lay.stress:
            y[lay.gd] = gamma_dot / math.sqrt(theta)
        return y

    def energy(self, s: State) -> float:
        """E = w_el + ½Aθ per unit volume (divided by E_scale)."""
        mm = self.mm
        w = float(mm.elastic_energy(s.eps, s.eps_d_raw, s.theta)) + float(mm.meso_energy(s.theta))
        return w / self.E_scale

    def sigma_e(self, s: State) -> tuple[float, float]:
        st = self.mm.stress(s.eps, s.eps_d_raw, s.theta)
        return float(st["sig"]), float(st["sig_d"])
