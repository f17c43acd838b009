"""`flow_curve(case, observer)`: steady states over a list of shear rates (MODEL.md U2, paper Fig. 1).

Rates come from `case.flow_curve.rates` ({list}, {log: {from, count}} up to `flow_curve.to`, or {count}
evenly spaced up to `to`). `method: steady` finds each critical state as a fixed point (closed form
Eq. (5) with θ = f²γ̇², polished by Newton on F = 0 with the analytic Jacobian; the co-rotational
complement c = ½ − ε_d keeps γ̇τ ≫ 1 accurate, see `tegap.uniform.system`); `method: transient`
integrates `dwell` at each rate in sequence from the case's initial state, carrying the state over.
One Frame per rate: t (index or elapsed time), gamma_dot, sigma, eps_e, eps_d, T_m, N1, viscosity; with
quartic elasticity also `yield_margin` = 1 − (ε² + ε_d²)/(K₁/3K₂) (Eq. (18); < 0: the critical state lies
outside the yield circle, where the quartic energy has lost its convexity — reported in
`extra["beyond_yield"]`, MODEL.md §2.3). The energy check is the steady balance 2σγ̇ = D_el + D_m + D_h
(MODEL.md §2.7): a transient flow curve whose dwell is too short to reach the steady state fails it, and
`extra["warning"]` says at which rate. Points bounding a decreasing segment dσ/dγ̇ < 0 (where
homogeneous flow is unstable: shear banding, paper Sec. "Shear Band") are listed in
`extra["decreasing_branch"]`, with a warning.
"""

from __future__ import annotations

import logging
import math
import time as _time

import numpy as np

from tegap.drive import DriveSignal
from tegap.errors import RunFailure
from tegap.model import elasticity
from tegap.model.material import MaterialModel, uniform_density_material
from tegap.results import Final, Frame, RunMeta
from tegap.sundials_output import captured
from tegap.uniform.integrate import Stats, integrate_leg
from tegap.uniform.steady import initial_state, steady_state
from tegap.uniform.system import UniformSystem

log = logging.getLogger(__name__)

COLUMNS = ("t", "gamma_dot", "sigma", "eps_e", "eps_d", "T_m", "N1", "viscosity")


def rates_of(case) -> np.ndarray:
    """The shear rates of `case.flow_curve`."""
    fc = case.flow_curve
    r = fc.rates
    if r.list is not None:
        return np.asarray(r.list, dtype=float)
    if r.log is not None:
        return np.geomspace(r.log.from_, fc.to, r.log.count)
    to = fc.to if fc.to is not None else 1.0
    return np.linspace(to / r.count, to, r.count)


STEADY_BALANCE_WARN = 1e-3  # relative: a transient point this far from 2σγ̇ = D is not steady


def _row(system: UniformSystem, idx: float, gd: float, y: np.ndarray) -> dict:
    s = system.decode(0.0, y)
    sig_e, sig_d = system.sigma_e(s)
    sigma = sig_e + system.eta * gd
    row = {
        "t": float(idx),
        "gamma_dot": float(gd),
        "sigma": float(sigma),
        "eps_e": s.eps,
        "eps_d": s.eps_d,
        "T_m": math.sqrt(max(s.theta, 0.0)),
        "N1": float(elasticity.normal_stress_difference(sig_d)),
        "viscosity": float(sigma / gd) if gd != 0 else math.inf,
    }
    K2 = system.mm.quartic_K2
    if K2 is not None:
        margin = elasticity.yield_margin(s.eps, s.eps_d, system.mm.K, K2)
        row["yield_margin"] = float(np.asarray(margin).ravel()[0])
    return row


def _checks(rows: list[dict], balances: list[float], method: str) -> dict:
    """`extra` entries for points past the yield circle and (transient) points not yet steady."""
    out: dict = {}
    beyond = [r["gamma_dot"] for r in rows if r.get("yield_margin", 1.0) < 0]
    if beyond:
        out["beyond_yield"] = {"points_beyond": len(beyond), "gamma_dot_first": min(beyond)}
        log.warning(
            "%d flow-curve point(s) from γ̇ = %.4g lie outside the yield circle (Eq. (18)): "
            "yield_margin < 0 in history.csv",
            len(beyond),
            min(beyond),
        )
    warnings = []
    if method == "transient":
        off = [(b, r["gamma_dot"]) for b, r in zip(balances, rows) if b > STEADY_BALANCE_WARN]
        if off:
            worst, gd = max(off)
            warnings.append(
                f"{len(off)} point(s) not at a steady state after the dwell (worst at γ̇ = {gd:.4g}: "
                f"2σγ̇ and the dissipation differ by {worst:.3g} relative); lengthen flow_curve.dwell"
            )
    falling = decreasing_branch(rows)
    if falling:
        out["decreasing_branch"] = falling
        warnings.append(
            f"{falling['points']} point(s) on a decreasing branch dσ/dγ̇ < 0 (γ̇ from "
            f"{falling['gamma_dot_range'][0]:.4g} to {falling['gamma_dot_range'][1]:.4g}): homogeneous "
            "flow is unstable there and a gap shear-bands (MODEL.md S1)"
        )
    if warnings:
        out["warning"] = "; ".join(warnings)
        log.warning("flow curve: %s", out["warning"])
    return out


def decreasing_branch(rows: list[dict]) -> dict:
    """The points bounding a segment of the flow curve with dσ/dγ̇ < 0, rates sorted ascending:
    {"points", "gamma_dot" (the list), "gamma_dot_range" [min, max]}; {} on a monotonic curve.

    Homogeneous steady flow on such a branch is mechanically unstable (a stress fluctuation grows:
    dσ/dγ̇ < 0 is a negative differential viscosity), so a gap splits into bands."""
    pts = sorted((r["gamma_dot"], r["sigma"]) for r in rows)
    flagged: set[int] = set()
    for i in range(len(pts) - 1):
        (g0, s0), (g1, s1) = pts[i], pts[i + 1]
        if g1 > g0 and s1 < s0:
            flagged.update((i, i + 1))
    if not flagged:
        return {}
    rates = [float(pts[i][0]) for i in sorted(flagged)]
    return {"points": len(rates), "gamma_dot": rates, "gamma_dot_range": [rates[0], rates[-1]]}


def _steady_balance(system: UniformSystem, gd: float, y: np.ndarray) -> float:
    """|2σγ̇ − (D_el + D_m + D_h)| / 2σγ̇ at a steady state (dE/dt = 0)."""
    s = system.decode(0.0, y)
    q = system.integrands(s, 0.0)
    power = q[0]
    diss = q[2] + q[3] + q[4]
    return abs(power - diss) / abs(power) if power != 0 else 0.0


def flow_curve(case, observer) -> Final:
    """Run the flow-curve mode of a case; see the module docstring."""
    wall0 = _time.perf_counter()
    mm = MaterialModel(uniform_density_material(case.material))
    rates = rates_of(case)
    columns = COLUMNS + (("yield_margin",) if mm.quartic_K2 is not None else ())
    observer.start(RunMeta(case, "flow_curve", columns))
    stats = Stats()
    worst_res, worst_bal = 0.0, 0.0
    fc = case.flow_curve
    row = None
    rows: list[dict] = []
    balances: list[float] = []
    if fc.method == "steady":
        for i, gd in enumerate(rates):
            drive = DriveSignal("rate", ((0.0, math.inf, "hold", gd, gd),), None, gd)
            system = UniformSystem(mm, drive, False, E_scale=mm.K)
            y, res = steady_state(system, float(gd))
            worst_res = max(worst_res, res)
            balances.append(_steady_balance(system, float(gd), y))
            worst_bal = max(worst_bal, balances[-1])
            row = _row(system, i, float(gd), y)
            rows.append(row)
            observer.frame(Frame(t=float(i), scalars=row))
    else:
        y = None
        t0 = 0.0
        for gd in rates:
            drive = DriveSignal("rate", ((0.0, math.inf, "hold", gd, gd),), None, gd)
            system = UniformSystem(mm, drive, False, E_scale=mm.K)
            if y is None:
                y = initial_state(case, system)
            times = np.array([0.0, fc.dwell])
            try:
                with captured(log):
                    leg = integrate_leg(
                        system,
                        y,
                        times,
                        time=case.time,
                        stats=stats,
                        on_output=lambda t, yk: None,
                    )
            except RunFailure as exc:
                # each dwell integrates from its own 0: report the elapsed time, as the frames and
                # t_reached do, and the rate (QA 10b: failure.t 2.30 beside t_reached 10.0)
                if exc.t is not None:
                    exc.t += t0
                exc.reason += f" (flow curve: the dwell at γ̇ = {gd:g} from t = {t0:g})"
                exc.args = (exc.render(),)
                raise
            y = leg.y_end
            t0 += fc.dwell
            row = _row(system, t0, float(gd), y)
            balances.append(_steady_balance(system, float(gd), y))
            worst_bal = max(worst_bal, balances[-1])
            rows.append(row)
            observer.frame(Frame(t=t0, scalars=row))
    final = {k: row[k] for k in ("t", "sigma", "gamma_dot", "eps_e", "eps_d", "T_m")}
    st = stats.as_dict()
    st["wall_time_s"] = _time.perf_counter() - wall0
    out = Final(
        final=final,
        energy={"residual": worst_bal, "steady_balance_max": worst_bal},
        stats=st,
        extra={
            "method": fc.method,
            "newton_residual_max": worst_res,
            "rates": len(rates),
            **_checks(rows, balances, fc.method),
        },
    )

    return out
