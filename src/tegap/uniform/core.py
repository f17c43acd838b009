"""`solve(case, observer)`: a uniform TE run (MODEL.md §3) on the ODE core.

Rate control: γ̇(t) = DriveSignal(case.drive).value(t); stress control: σ = σ^e + ηγ̇ = Σ(t) (Eq. (1)).
The run follows docs/ARCHITECTURE.md "Solver contract": `observer.start`, a Frame at every output time
(interpolated by CVODE), integration restarted at every drive breakpoint, a `Final` with the energy
budget of MODEL.md §2.7 (integrated as extra unknowns). Quartic elasticity (Eq. (19)) ends the run at
the static yield event, leaving the yield circle of Eq. (18), recorded in `Final.extra["static_yield"]`.
"""

from __future__ import annotations

import logging
import math
import time as _time

import numpy as np

from tegap.drive import DriveSignal, output_times, segments, snap_to_breaks
from tegap.errors import RunFailure
from tegap.model import elasticity
from tegap.model import steady as model_steady
from tegap.model.material import MaterialModel, uniform_density_material
from tegap.results import UNIFORM_COLUMNS, UNIFORM_EXTRA, Final, Frame, RunMeta
from tegap.sundials_output import captured
from tegap.uniform.integrate import Stats, integrate_leg
from tegap.uniform.stability import SofteningWatch
from tegap.uniform.steady import initial_state
from tegap.uniform.system import UniformSystem

log = logging.getLogger(__name__)

COLUMNS = (*UNIFORM_COLUMNS, *UNIFORM_EXTRA)


class Budget:
    """E(t) − E(0) − ∫(power in − dissipation + aging source) (docs/ARCHITECTURE.md)."""

    def __init__(self, system: UniformSystem, y0: np.ndarray) -> None:
        self.system = system
        self.E0 = system.energy(system.decode(0.0, y0))

    def terms(self, t: float, y: np.ndarray) -> dict:
        sy, lay = self.system, self.system.lay
        s = sy.decode(t, y)
        q = {name: float(y[lay.quad(name)]) for name in ("work_in", "work_abs")}
        for name in ("dissipated_elastic", "dissipated_meso", "heating_lost", "aging_source"):
            q[name] = float(y[lay.quad(name)])
        E = sy.energy(s)
        diss = q["dissipated_elastic"] + q["dissipated_meso"] + q["heating_lost"]
        res = E - self.E0 - (q["work_in"] - diss + q["aging_source"])
        scale = max(abs(self.E0), abs(E), q["work_abs"], diss, abs(q["aging_source"]))
        rel = abs(res) / scale if scale > 0 else 0.0
        out = {k: v * sy.E_scale for k, v in q.items() if k != "work_abs"}
        out.update(
            residual=rel,
            residual_abs=res * sy.E_scale,
            energy_initial=self.E0 * sy.E_scale,
            energy_final=E * sy.E_scale,
        )
        return out


def frame_scalars(system: UniformSystem, t: float, y: np.ndarray, budget: Budget) -> dict:
    """The history row of one output time (UNIFORM_COLUMNS + UNIFORM_EXTRA + total strain γ)."""
    s = system.decode(t, y)
    sig_e, sig_d = system.sigma_e(s)
    sigma = s.sigma_drive if s.sigma_drive is not None else sig_e + system.eta * s.gamma_dot
    return {
        "t": float(t),
        "gamma_dot": s.gamma_dot,
        "sigma": float(sigma),
        "eps_e": s.eps,
        "eps_d": s.eps_d,
        "T_m": math.sqrt(max(s.theta, 0.0)),
        "theta": s.theta,
        "sigma_e": sig_e,
        "N1": float(elasticity.normal_stress_difference(sig_d)),
        "energy_residual": budget.terms(t, y)["residual"],
        "gamma": float(y[system.lay.quad("gamma")]),
    }


def make_system(case, drive: DriveSignal) -> UniformSystem:
    mm = MaterialModel(uniform_density_material(case.material))
    return UniformSystem(mm, drive, case.drive.control == "stress", E_scale=mm.K)


def _reimpose_rate(system: UniformSystem, t: float, y: np.ndarray) -> np.ndarray:
    """Stress control: γ̇ = (Σ(t⁺) − σ^e)/η at a leg start (ε, ε_d, T_m are continuous at a jump)."""
    if not system.lay.stress:
        return y
    y = np.array(y, dtype=float)
    s = system.decode(t, y)
    gd = (float(system.drive.value(t)) - system.sigma_e(s)[0]) / system.eta
    y[system.lay.gd] = gd / math.sqrt(s.theta)  # the unknown is q = γ̇/T_m
    return y


def _yield_event(system: UniformSystem, case):
    e = case.material.elasticity
    if e.law != "quartic":
        return None
    K1, K2 = case.material.K, e.K2

    def margin(t: float, y: np.ndarray) -> float:
        s = system.decode(t, y)
        return float(elasticity.yield_margin(s.eps, s.eps_d_raw, K1, K2))

    return margin


def _static_yield(system: UniformSystem, t: float, y: np.ndarray) -> dict:
    """The `static_yield` record of a state on (or beyond) the yield circle, Eq. (18)."""
    s = system.decode(t, y)
    sig_e = system.sigma_e(s)[0]
    sigma = s.sigma_drive if s.sigma_drive is not None else sig_e + system.eta * s.gamma_dot
    log.info("static yield at t = %.6g, sigma = %.6g", t, sigma)
    return {
        "t": t,
        "sigma": float(sigma),
        "sigma_e": sig_e,
        "eps_e": s.eps,
        "eps_d": s.eps_d,
        "gamma_dot": s.gamma_dot,
    }


def drive_scale(case) -> float:
    """γ̇ per unit of `drive.value`: 1, except under rate control in a case with a `gap:` section, whose
    value is the wall velocity V = 2γ̇L (MODEL.md §1): then 1/(2L). Stress is Σ either way."""
    if case.gap is not None and case.drive.control == "rate":
        return 1.0 / (2.0 * case.gap.L)
    return 1.0


def preflight(case) -> dict | None:
    """The run's start without running it (`tegap check`): raises the CaseError of `initial_state`
    (a critical start no steady state exists for); returns {"radius": r/r_Y} when the start lies
    outside the yield circle (Eq. (18)), where the run reports static yield at t = 0, else None."""
    drive = DriveSignal.from_config(case.drive, drive_scale(case))
    system = make_system(case, drive)
    y = initial_state(case, system)
    if _yield_event(system, case) is None:
        return None
    s = system.decode(0.0, y)
    r = float(model_steady.start_outside_yield(system.mm, s.eps, s.eps_d_raw, s.theta))
    return {"radius": r} if math.isfinite(r) else None


def solve(case, observer) -> Final:
    """Run a uniform case; see the module docstring. Returns `tegap.results.Final`."""
    wall0 = _time.perf_counter()
    drive = DriveSignal.from_config(case.drive, drive_scale(case))
    system = make_system(case, drive)
    observer.start(RunMeta(case, "uniform", COLUMNS))
    breaks = drive.breakpoints(case.time.t_end)
    t_out = snap_to_breaks(output_times(case.output.times, case.time.t_end), breaks)
    y = initial_state(case, system)
    budget = Budget(system, y)
    stats = Stats()
    drift = [0.0]
    event_fn = _yield_event(system, case)
    watch = SofteningWatch(case)

    def emit(t: float, yk: np.ndarray, system: UniformSystem = system) -> None:
        sc = frame_scalars(system, t, yk, budget)
        watch.see(t, sc["gamma_dot"], sc["sigma"])
        if system.lay.stress:
            d = abs(sc["sigma_e"] + system.eta * sc["gamma_dot"] - sc["sigma"])
            # relative to max|Σ| of the drive: |Σ(t)| made round-off look large where Σ crosses 0 (QA 9b)
            drift[0] = max(drift[0], d / max(abs(system.drive.magnitude()), 1e-300))
        observer.frame(Frame(t=float(t), scalars=sc))

    def is_out(t: float) -> bool:
        return bool(np.any(np.isclose(t_out, t, rtol=1e-12, atol=1e-300)))

    legs = segments(t_out, breaks)
    y = _reimpose_rate(system, 0.0, y)
    t_last, last_system = 0.0, system
    extra: dict = {}
    try:
        emit(0.0, y)
        if event_fn is not None and event_fn(0.0, y) < 0:
            # a start outside the yield circle (a critical start whose only steady state lies there,
            # or given values): elasticity is lost at t = 0 (the event fires only on crossing it)
            extra["static_yield"] = _static_yield(system, 0.0, y)
            legs = []
        for k, leg in enumerate(legs):
            y = _reimpose_rate(system, float(leg[0]), y)
            if k > 0:
                watch.restart()  # a drive breakpoint: a rate jump is not a path with dσ/dγ̇
            if k > 0 and is_out(float(leg[0])):
                emit(
                    float(leg[0]), y
                )  # a frame at a jump carries the state after it (as the gap's)
            t_jump = float(leg[-1]) if k < len(legs) - 1 else None
            leg_system = system.on_leg(float(leg[-1]))  # the drive's left limit at the leg's end

            def on_output(t: float, yk: np.ndarray, t_jump=t_jump, leg_system=leg_system) -> None:
                if t_jump is not None and t == t_jump:
                    return  # the leg's end is the next leg's start: emitted there, after the jump
                emit(t, yk, leg_system)

            with captured(log):
                res = integrate_leg(
                    leg_system,
                    y,
                    leg,
                    time=case.time,
                    stats=stats,
                    on_output=on_output,
                    event=event_fn,
                )
            y, t_last, last_system = res.y_end, res.t_end, leg_system
            if res.event is not None:
                extra["static_yield"] = _static_yield(leg_system, t_last, y)
                emit(t_last, y, leg_system)
                break
    except RunFailure as failure:  # a failure or an interruption: the counters so far (QA 9b)
        if not failure.stats:
            failure.stats = stats.as_dict()
        raise
    softening = watch.report()
    if softening is not None:
        extra["homogeneous_unstable"] = softening
        log.warning("%s: %s", case.name, softening["warning"])
    return _finish(last_system, budget, y, t_last, stats, wall0, drift[0], extra, observer)


def _finish(system, budget, y, t_last, stats, wall0, drift, extra, observer) -> Final:
    s = system.decode(t_last, y)
    sig_e = system.sigma_e(s)[0]
    sigma = s.sigma_drive if s.sigma_drive is not None else sig_e + system.eta * s.gamma_dot
    final = {
        "t": float(t_last),
        "sigma": float(sigma),
        "gamma_dot": s.gamma_dot,
        "eps_e": s.eps,
        "eps_d": s.eps_d,
        "T_m": math.sqrt(max(s.theta, 0.0)),
    }
    energy = budget.terms(t_last, y)
    if system.lay.stress:
        extra["stress_constraint_drift"] = drift
    st = stats.as_dict()
    st["wall_time_s"] = _time.perf_counter() - wall0
    out = Final(final=final, energy=energy, stats=st, extra=extra)

    return out


__all__ = ["COLUMNS", "RunFailure", "solve"]
