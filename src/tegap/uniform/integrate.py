"""Leg-by-leg integration of a `UniformSystem` with SUNDIALS CVODE (scikit-sundae).

CVODE (BDF, dense linear solver, the analytic Jacobian of `UniformSystem.jac` via `jacfn`) is used:
the system has at most 12 unknowns, so the dense path is cheap, and CVODE's stepping plus its dense
output interpolation (CVodeGetDky, reached by `step(t_out)` for a time inside the last internal step)
gives values at the requested output times without shortening steps. The integrator advances one
internal step at a time (`method='onestep'`, `tstop` = end of the leg) so that steps are counted, every
accepted state is checked for NaN/Inf and θ < 0, and output times inside the step are interpolated.
A new CVODE instance starts at every drive breakpoint (the integrator never steps across a jump).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from sksundae.cvode import CVODE

from tegap import interrupt
from tegap.errors import RunFailure
from tegap.model import strain
from tegap.uniform.reduced import reduction
from tegap.uniform.system import UniformSystem

log = logging.getLogger(__name__)


@dataclass
class Stats:
    steps: int = 0
    rhs_evals: int = 0
    jac_evals: int = 0

    def as_dict(self) -> dict:
        return {"steps": self.steps, "rhs_evals": self.rhs_evals, "jac_evals": self.jac_evals}


@dataclass
class LegResult:
    y_end: np.ndarray
    t_end: float
    event: dict | None = None
    outputs: list[tuple[float, np.ndarray]] = field(default_factory=list)


Q_ATOL = 1e-250  # the absolute tolerance of q = γ̇/T_m (stress control): none above underflow


def atol_vector(system: UniformSystem, atol: float, atol_theta: float | None = None) -> np.ndarray:
    """Per-unknown absolute tolerance: `atol` for strains, θ and γ̇; `min(atol, rtol-like 1e-9)` for
    ln θ is handled by the caller's rtol; quadratures get atol·1e-2 (they start at 0 and are small
    relative to E_scale when strains are small)."""
    lay = system.lay
    a = np.full(lay.n, atol)
    a[lay.q0 :] = atol * 1e-2
    a[lay.quad("gamma")] = atol
    if lay.stress and not system.log_theta:
        a[lay.th] = Q_ATOL  # θ itself (`_theta_form`, a start from θ ≪ f²γ̇²): relative only
        a[lay.gd] = Q_ATOL
    elif lay.stress:
        a[lay.th] = max(atol, 1e-10)  # u = ln θ: dimensionless
        # q = γ̇/T_m relative only: with `atol` it became noise once below it on the hybrid law's rest
        # branch (1/τ ∝ T_m², so q ∝ T_m → 0): 99 of 201 rows had γ̇ < 0 under Σ > 0 and γ̇(200) was
        # 1e-106 against 1.5e-174 (QA 9b); now 1.5e-174, at 3x the steps of that branch
        a[lay.gd] = Q_ATOL
    elif atol_theta is not None:
        a[lay.th] = atol_theta  # θ in its own units (`time.atol_theta`)
    return a


def check_state(system: UniformSystem, t: float, y: np.ndarray, atol: float) -> None:
    """Raise RunFailure on NaN/Inf or θ below −atol-scale (MODEL.md §2.4: never clip silently)."""
    if not np.all(np.isfinite(y)):
        bad = int(np.flatnonzero(~np.isfinite(y))[0])
        raise RunFailure(
            "non-finite value in the uniform state", t=t, field=_field_name(system, bad)
        )
    if not system.lay.stress and y[system.lay.th] < -10.0 * atol:
        raise RunFailure(
            f"theta = T_m² became negative ({y[system.lay.th]:.3g})", t=t, field="theta"
        )


def rotation_hint(system: UniformSystem, t: float, y: np.ndarray) -> str:
    """`tegap.model.strain.rotation_note` at the canonical state `y` ("" without co-rotation)."""
    if not system.lay.corot:
        return ""
    s = system.decode(t, y)
    return strain.rotation_note(s.gamma_dot, system.mm.inv_tau(s.theta, derivative=False)[0])


def _field_name(system: UniformSystem, i: int) -> str:
    lay = system.lay
    names = {lay.e: "eps_e", lay.th: "theta"}
    if lay.corot:
        names[lay.d] = "eps_d"
        names[lay.c] = "eps_d"
    if lay.stress:
        names[lay.gd] = "gamma_dot"
    return names.get(i, "energy")


def integrate_leg(
    system: UniformSystem,
    y0: np.ndarray,
    times: np.ndarray,
    *,
    time,
    stats: Stats,
    on_output: Callable[[float, np.ndarray], None],
    event: Callable[[float, np.ndarray], float] | None = None,
) -> LegResult:
    """Integrate from times[0] to times[-1]; call on_output(t, y) at every times[1:] (interpolated).

    `time`: the case's `tegap.config.Time` (rtol, atol, max_step, max_steps, max_order).

    `event(t, y)`: a scalar whose downward zero crossing ends the run (static yield); the leg then
    returns at the event time with `event = {"t": ...}` and the outputs reached before it.

    Under stress control the leg runs in segments, each on one reduction of `tegap.uniform.reduced`
    (ε or γ̇ from the constraint, whichever the stress's split favours) and with ln θ or θ itself
    (`_theta_form`); a segment ends where its reduction's `leave` or the θ form's root crosses zero,
    and the next starts there on the other.
    """
    t0, t1 = float(times[0]), float(times[-1])
    if t1 <= t0:
        return LegResult(np.array(y0, dtype=float), t0)
    pending = [float(t) for t in times[1:]]
    y, t = np.array(y0, dtype=float), t0
    since_output = [0]  # steps since the last output, across segments (the max_steps guard)
    while True:
        form = _theta_form(system, y)
        yn = form.native(y)
        red = reduction(form, yn)
        log.debug(
            "t = %.6g: %s from the stress constraint, %s",
            t,
            "nothing (the full system)" if red is None else red.eliminated,
            "ln θ" if form.log_theta else "θ",
        )
        seg = _segment(form, red, yn, t, t1, pending, time, stats, on_output, event, since_output)
        if seg.event is not None or seg.switched is False:
            return seg.result
        y, t = seg.result.y_end, seg.result.t_end


# θ itself replaces ln θ (stress control) while heating dominates: f²γ̇²/θ = f²q² above HEAT_ENTER at
# a segment start, or crossing HEAT_CROSS inside one; back to ln θ below HEAT_LEAVE
HEAT_ENTER, HEAT_CROSS, HEAT_LEAVE = 100.0, 1000.0, 10.0


def _heating(system: UniformSystem, y: np.ndarray) -> float:
    """f²γ̇²/θ = f²q² of a stress-control state (q = γ̇/T_m, the carried unknown)."""
    f = system.mm.material.meso.f
    return (f * float(y[system.lay.gd])) ** 2


def _theta_form(system: UniformSystem, y: np.ndarray) -> UniformSystem:
    """The system a segment starting at the canonical state y runs on: `theta_form()` under stress
    control while heating dominates, else the system itself (ln θ).

    ln θ keeps the rest branch's θ → 0 accurate, but a start from θ far below f²γ̇² (T_m = 0 seeded
    at 1e-8 of f|γ̇|, or a small given T_m) is ln θ's singularity: θ ≈ θ₀ + r_m f²γ̇²t rises
    linearly while ln θ falls like a logarithm towards t = 0, and its CVODE weight rtol·|ln θ| is
    loose by |ln θ| ≈ 30 — the start was 30–750× rtol off (QA 10b). θ itself is smooth there.
    Not with the aging meso law, Eq. (41) (`meso.T1`): its rate r_m h(θ), h = θ/(θ + T₁²), makes
    the rise from θ ≪ T₁² exponential, which ln θ follows exactly (θ there: QA 9b's creeps from
    T_m = 1e-12 went from 87× to 1.9e6× rtol in γ̇)."""
    if not _theta_form_applies(system) or _heating(system, y) <= HEAT_ENTER:
        return system
    return system.theta_form()


def _theta_form_applies(system: UniformSystem) -> bool:
    """Stress control with the meso law Eq. (8) (no T₁)."""
    return bool(system.lay.stress) and system.mm.material.meso.T1 is None


@dataclass
class _Segment:
    result: LegResult
    switched: bool
    event: dict | None = None


def _segment(
    system, red, y0, t0, t1, pending, time, stats, on_output, event, since_output
) -> _Segment:
    """One CVODE run from t0 towards t1 on `red` (None: the full system) of `system` (either θ form),
    from y0 in that form; `pending` output times are consumed as they are reached, with states in the
    canonical form. Ends at t1, at the user's event, or where `red.leave` or the θ form's root crosses
    zero."""
    rtol, atol = time.rtol, time.atol
    max_steps, max_step, max_order = time.max_steps, time.max_step, time.max_order
    if red is None:
        model, atols, native, z0 = system, atol_vector(system, atol, time.atol_theta), _same, y0
    else:
        model, atols = red, red.reduce(atol_vector(system, atol, time.atol_theta))
        native, z0 = red.expand, red.reduce(y0)

    def full(t, z):
        return system.canonical(native(t, z))

    def rhs(t, y, yp):
        yp[:] = model.rhs(t, y)

    def jac(t, y, yp, JJ):
        JJ[:, :] = model.jac(t, y)

    options = dict(
        method="BDF",
        rtol=rtol,
        atol=atols,
        linsolver="dense",
        jacfn=jac,
        max_num_steps=max_steps,
        max_step=max_step or 0.0,
        max_order=max_order or 5,
    )
    # (function, direction, whether it reads the canonical state); index 0 is the user's event if any
    roots = []
    if event is not None:
        roots.append((event, -1, True))
    if red is not None and system.log_theta:  # (θ itself: γ̇ from the constraint until it cools)
        roots.append((red.leave, 1, False))
    if system.lay.stress and not system.log_theta:  # heating no longer dominates: back to ln θ

        def cooled(t, y):
            return 1.0 - _heating(system, y) / HEAT_LEAVE

        roots.append((cooled, 1, False))
    elif _theta_form_applies(system):

        def heated(t, y):
            return _heating(system, y) / HEAT_CROSS - 1.0

        roots.append((heated, 1, False))
    if roots:

        def eventsfn(t, y, ev):
            yn = native(t, y)
            yc = system.canonical(yn)
            for i, (g, _, canon) in enumerate(roots):
                ev[i] = g(t, yc if canon else yn)

        eventsfn.terminal = [True] * len(roots)
        eventsfn.direction = [d for _, d, _ in roots]
        options.update(eventsfn=eventsfn, num_events=len(roots))
    solver = CVODE(rhs, **options)
    solver.init_step(t0, np.array(z0, dtype=float))
    res = None
    t_prev = t0
    while True:
        try:
            res = solver.step(t1, method="onestep", tstop=t1)
        except (FloatingPointError, OverflowError, ZeroDivisionError) as exc:
            raise RunFailure(
                f"floating-point failure in the equations ({exc})", t=t_prev, kind="diverged"
            ) from None
        if not res.success:
            raise RunFailure(f"CVODE: {res.message}", t=float(res.t), field=None, kind="diverged")
        t_now = float(res.t)
        if t_now == t_prev:  # ONE_STEP after an interpolation returns the same internal step again
            continue
        t_prev = t_now
        stats.steps += 1
        since_output[0] += 1
        if since_output[0] > max_steps:
            hint = rotation_hint(system, t_now, full(t_now, np.array(res.y, dtype=float)))
            advice = "raise time.max_steps" + ("" if hint else " or loosen rtol")
            raise RunFailure(
                f"more than time.max_steps = {max_steps} steps before the next output time "
                f"(a stalling or too stiff run; {advice})" + hint,
                t=t_now,
                kind="too_many_steps",
            )
        y_now = full(t_now, np.array(res.y, dtype=float))
        check_state(system, t_now, y_now, atol if time.atol_theta is None else time.atol_theta)
        if interrupt.requested():  # no checkpoint on the ODE core: stop at this step, outputs kept
            raise interrupt.Interrupted(t=t_now)
        while pending and pending[0] <= t_now * (1 + 1e-15) + 1e-300:
            tk = pending.pop(0)
            if math.isclose(tk, t_now, rel_tol=1e-14, abs_tol=1e-300):
                yk = y_now
            else:
                yk = full(tk, np.array(solver.step(tk).y, dtype=float))
            on_output(tk, yk)
            since_output[0] = 0
        if res.status == 2:  # a root: the user's event, or this reduction's end
            stats.rhs_evals += int(res.nfev)
            stats.jac_evals += int(res.njev)
            found = np.atleast_2d(res.i_events)[-1]  # the latest root (a terminal one stops)
            if event is not None and found[0] != 0:
                result = LegResult(y_now, t_now, event={"t": t_now})
                return _Segment(result, switched=False, event=result.event)
            if t_now < t1:
                return _Segment(LegResult(y_now, t_now), switched=True)
            break
        if t_now >= t1 or res.status == 1:
            break
    stats.rhs_evals += int(res.nfev)
    stats.jac_evals += int(res.njev)
    y_end = full(float(res.t), np.array(res.y, dtype=float))
    while pending:  # tstop reached within round-off of the last output time
        on_output(pending.pop(0), y_end)
    return _Segment(LegResult(y_end, float(res.t)), switched=False)


def _same(t: float, y: np.ndarray) -> np.ndarray:
    return np.array(y, dtype=float)
