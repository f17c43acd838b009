"""Time stepping with SUNDIALS IDA (scikit-sundae), leg by leg between drive breakpoints.

IDA solves F(t, y, ẏ) = 0 (`tegap.gap.residual`). Its Newton systems are solved with the analytic
Jacobian in LAPACK band storage (`tegap.gap.newton`: one `dgbtrf` per Jacobian, entered through IDA's
GMRES as an exact preconditioner, since scikit-sundae would hand a banded `jacfn` a dense N × N
array). A mobile ρ₂ has no analytic Jacobian: tegap's own banded difference quotients then, ∂F/∂y
and ∂F/∂ẏ apart, through the same GMRES (`tegap.gap.fd_newton`). Consistent initial values come from IDACalcIC (`calc_initcond='yp0'`:
algebraic y and differential ẏ). Output times are reached by IDA's interpolation (`tstop` = leg end,
never by shortening steps); every leg restarts the integrator at a drive jump.

Events (root functions, evaluated once per step and during root finding):
  0, 1  band edge at the lower / upper wall: γ̇_wall² − ¼ max γ̇² changes sign (recorded); +0 while
        max|γ̇| is below `no_flow_rate` (no flow: round-off has no band edges);
  2     static yield of the quartic energy, Eq. (18): min (1 − s/s_Y) reaches 0 (terminal);
  3     (a mobile ρ₂ whose K or λ law has a zero, `tegap.gap.density.law_zeros`) ρ₂ reaches it: the run
        fails there, outside the model (terminal).
"""

from __future__ import annotations

import logging
import time as _time
from dataclasses import dataclass, field

import numpy as np
from sksundae.ida import IDA

from tegap import interrupt
from tegap.errors import RunFailure
from tegap.gap import density, failure_text
from tegap.gap.fd_newton import BandDifferenceNewton
from tegap.gap.initial import yield_point
from tegap.gap.newton import BandNewton
from tegap.gap.problem import GapProblem, no_flow_rate
from tegap.gap.residual import FieldError, Residual
from tegap.gap.theta_watch import ThetaWatch
from tegap.gap.tolerances import atol_vector, velocity_scale

log = logging.getLogger(__name__)

ROOT_RETURN = 2
IDA_TOO_MUCH_WORK = -1  # IDA_TOO_MUCH_WORK: time.max_steps reached before tout
_TINY = float(np.finfo(float).tiny)  # a root function's stand-in for exactly 0 (`_make_events`)
FIELD_NAMES = {
    "theta": "T_m",
    "v": "v",
    "eps": "eps_e",
    "eps_d": "eps_d",
    "energy": "energy",
    "Q": "rho2",
}


def bandwidth(P: GapProblem) -> tuple[int, int]:
    """(lower, upper) half-bandwidth of the Jacobian from the structural coupling of the unknowns."""
    lay = P.layout
    q = P.quad
    ne = P.mesh.n_elements
    mats = [q.V, q.dV, q.T, q.E] + ([q.Ed] if q.Ed is not None else [])
    if P.mobile:
        mats.append(q.dQ)
    nz = sum(abs(A) for A in mats).tocoo()
    elem = nz.row // q.nq
    lo = np.full(ne, lay.n)
    hi = np.full(ne, -1)
    np.minimum.at(lo, elem, nz.col)
    np.maximum.at(hi, elem, nz.col)
    for idx in lay.acc.values():
        lo = np.minimum(lo, idx)
        hi = np.maximum(hi, idx)
    width = int(np.max(hi - lo))
    if "dissipated_strain_diffusion" in lay.acc:  # couples to the neighbours' strain
        idx = lay.acc["dissipated_strain_diffusion"]
        lo_n = np.minimum(lo, np.concatenate([lo[:1], lo[:-1]]))
        hi_n = np.maximum(hi, np.concatenate([hi[1:], hi[-1:]]))
        width = max(width, int(np.max(idx - lo_n)), int(np.max(hi_n - idx)))
    # wall rows: work/flux scalars couple to the first/last element's unknowns
    gl = lay.glob
    up = max(gl[k] for k in ("flux_upper", "work", "work_abs", "E0"))
    width = max(width, up - int(lo[-1]), int(hi[0]) - gl["flux_lower"])
    for A in (P.ops.M, P.ops.K):
        c = A.tocoo()
        if c.nnz:
            width = max(width, int(np.max(np.abs(c.row - c.col))))
    if P.mobile:  # Q rows reach the neighbours' unknowns through μ₂ (and a_DG)
        width = max(width, density.bandwidth(P))
    return width, width


def mean_element_rate(P: GapProblem, y: np.ndarray) -> np.ndarray:
    """Mean γ̇ = ½∂_yv over each element, (v(y_{e+1}) − v(y_e))/(2h_e): exact for any order, and a
    gather of the vertex values instead of a mat-vec over every quadrature point (the band-edge
    events evaluate it at every step)."""
    v = y[P.layout.v_nodes]
    return 0.5 * (v[1:] - v[:-1]) / P.mesh.h


@dataclass
class Outcome:
    """What the stepper hands back to `solve`."""

    t: float
    y: np.ndarray
    yp: np.ndarray
    steps: int = 0
    nfev: int = 0
    njev: int = 0
    newton: dict = field(default_factory=dict)
    wall_time: float = 0.0
    events: list = field(default_factory=list)
    static_yield: dict | None = None
    band: tuple[int, int] = (0, 0)


def _locate(P: GapProblem, y, yp, rtol, atol) -> tuple[float | None, str | None]:
    lay = P.layout
    bad = ~np.isfinite(y) | ~np.isfinite(yp)
    if bad.any():
        i = int(np.argmax(bad))
    else:
        sc = np.abs(yp) / (atol + rtol * np.abs(y))
        sc[lay.field == "energy"] = -1.0
        i = int(np.argmax(sc))
    return float(lay.pos[i]), FIELD_NAMES.get(lay.field[i], lay.field[i])


class Stepper:
    """Integrates one problem over the output legs, calling `emit(t, y, yp)` at the output times."""

    def __init__(self, P: GapProblem, R: Residual, *, analytic_jacobian: bool = True) -> None:
        """`analytic_jacobian=False` forces IDA's banded difference-quotient Jacobian (kept for
        comparisons). A mobile ρ₂ has no analytic plan: tegap's own banded quotients then."""
        self.P = P
        self.R = R
        tm = P.case.time
        self.rtol = tm.rtol
        self.atol = tm.atol
        self._atol = atol_vector(P)
        if not analytic_jacobian:
            self.newton = None
        elif P.mobile:  # no analytic plan; IDA's own quotient mixes y and ẏ (`tegap.gap.fd_newton`)
            self.newton = BandDifferenceNewton(R, bandwidth(P), self._atol)
        else:
            self.newton = BandNewton(R)
        self.newton_unknowns = P.layout.n if self.newton is None else self.newton.nc
        if self.newton is None:
            self.band = bandwidth(P)
            linear = {"linsolver": "band", "lband": self.band[0], "uband": self.band[1]}
        else:
            self.band = self.newton.band
            linear = self.newton.ida_options()
        self.quartic = P.model.quartic_K2 is not None
        self._t_seen = -np.inf
        self._t_checkpoint: float | None = None  # the latest output time (`run`)
        self.theta = ThetaWatch(P, self.rtol, self.atol)  # θ's lowest value, the θ < 0 rule
        self.steps = 0
        ev = self._events
        # roots: the band edge at each wall, static yield, and (a mobile ρ₂) a density law's zero
        self._law_zeros = density.law_zeros(P.dens) if P.mobile else ()
        n_events = 4 if self._law_zeros else 3
        ev.terminal = [False, False, True, True][:n_events]
        ev.direction = [0, 0, -1, -1][:n_events]
        self.ida = IDA(
            R,
            rtol=tm.rtol,
            atol=self._atol,
            **linear,
            algebraic_idx=P.algebraic,
            calc_initcond="yp0",
            calc_init_dt=1e-6 * max(tm.t_end, 1e-300),
            max_step=tm.max_step or 0.0,
            max_num_steps=tm.max_steps,
            # BDF4/5 are not A-stable: on the banding transients (eigenvalues near the imaginary axis)
            # order 5 cycled through error-test failures, 5–40x more work than order 3 (measured on
            # the S1 band at 50, 60, 200 elements: 27 s vs 4.3 s), so the gap default is 3.
            max_order=tm.max_order or 3,
            eventsfn=ev,
            num_events=n_events,
        )

    # root functions: a plain function (scikit-sundae sets attributes on it)
    def _make_events(self):
        P = self.P

        floor2 = no_flow_rate(P) ** 2

        def events(t, y, yp, out):
            if t > self._t_seen:
                self._t_seen = t
                self.steps += 1
                if interrupt.overdue():  # the next output (and checkpoint) is too far away
                    raise interrupt.Interrupted(t=self._t_checkpoint)
                self.theta.see_step(t, y)  # output times only decide failure (`_check_theta`)
            gde = mean_element_rate(P, y)
            top = np.max(gde * gde)
            if top > floor2:
                out[0] = gde[0] ** 2 - 0.25 * top
                out[1] = gde[-1] ** 2 - 0.25 * top
            else:  # no flow: round-off rates have no band edges to chase (QA 13b: h = 4e-15)
                out[0] = out[1] = _TINY  # the stand-in for the exact 0 of a gap at rest
            if self.quartic:
                out[2] = self._yield_point(y)[0]
            else:
                out[2] = 1.0
            if self._law_zeros:  # K(ρ₂) or λ(ρ₂) reaching 0 (`tegap.gap.density.law_zeros`)
                out[3] = density.law_margin(P, self._law_zeros, y)[0]
            # never exactly 0: near its root a band-edge function is round-off noise (±1e-13 of 12
            # on QA 10a's creep), and a 0.0 both at a root and a hair after it is IDA's "root found
            # at and very near t" (IDA_ILL_INPUT, the run failed); 0 counts as positive instead
            out[out == 0.0] = _TINY

        return events

    def _static_yield(self, t: float, y: np.ndarray) -> dict:
        """The `static_yield` record (the uniform core's keys, plus where in the gap) at the point
        of lowest yield margin, Eq. (18)."""
        _, ps, f, i = self._yield_point(y)
        sig_e = float(f["st"]["sig"][i])
        log.info("static yield (Eq. (18)) at t = %.6g, y = %.6g", t, ps.y[i])
        return {
            "t": t,
            "y": float(ps.y[i]),
            "sigma": sig_e + self.P.model.eta * float(f["gd"][i]),
            "sigma_e": sig_e,
            "eps_e": float(f["e"][i]),
            "eps_d": float(f["ed"][i]),
            "gamma_dot": float(f["gd"][i]),
        }

    def _yield_point(self, y: np.ndarray) -> tuple:
        return yield_point(self.P, y)

    @property
    def _events(self):
        if not hasattr(self, "_ev"):
            self._ev = self._make_events()
        return self._ev

    def _fail(self, reason: str, t, y, yp, field_: str | None = None, pos=None, kind="diverged"):
        if pos is None and y is not None:
            pos, fld = _locate(self.P, y, yp, self.rtol, self.atol)
            field_ = field_ or fld
        failure = RunFailure(reason, t=t, y=pos, field=field_, kind=kind)
        failure.stats = self.stats_so_far()
        failure.extra = self.theta.failure_extra()
        return failure

    def _check_inside(self, t: float, y: np.ndarray) -> None:
        """A start (or a `--resume` from a checkpoint) at or past a density law's zero fails at once:
        IDA finds no root at the initial point, so the run went on through K < 0 (QA 17 F1: a resume
        after the stop at t = 1.097 ran with K factor −0.028 and stopped again at t = 3.608)."""
        if not self._law_zeros:
            return
        margin, z, _, _ = density.law_margin(self.P, self._law_zeros, y)
        if margin <= density.AT_ZERO * max(1.0, abs(z.rho2)):
            raise self._law_failure(t, y)

    def _law_failure(self, t: float, y: np.ndarray) -> RunFailure:
        """A mobile ρ₂ took K(ρ₂) or λ(ρ₂) to 0 (kind `outside_model`, `failure_text.law_zero`)."""
        reason, y_at = failure_text.law_zero(self.P, self._law_zeros, y)
        failure = RunFailure(reason, t=t, y=y_at, field="rho2", kind="outside_model")
        failure.stats = self.stats_so_far()
        failure.extra = self.theta.failure_extra()
        return failure

    def _ic_hint(self, y: np.ndarray) -> str:
        """What to try when IDA's consistent initial values fail (line search, or a v tolerance near
        round-off: measured, a rate oscillation at atol 1e-14 and a stopped gap relaxing from an uneven
        pre-strain at atol 1e-13 both started at atol 1e-12); a start from T_m = 0 under a sublinear
        power law names θ_reg too (`ThetaWatch.cold_start_hint`: QA 10b's cold start at θ_reg =
        1e-30, slope 1e25, fails here, at the line search), after the tolerance, not instead of it
        (QA 14b: a stress start from T_m = 0 that a larger atol let start got only the θ_reg hint)."""
        cold = self.theta.cold_start_hint(y)
        lay = self.P.layout
        atol_v = float(np.min(self._atol[lay.field == "v"]))
        near = atol_v < 1e-13 * velocity_scale(self.P)
        return (
            f"; v's absolute tolerance is {atol_v:.2g}"
            + (" (near its round-off)" if near else "")
            + ": a larger time.atol (e.g. 1e-12) or rtol may let it start"
            + cold
        )

    def _is_banded(self, y: np.ndarray) -> bool:
        """γ̇ somewhere well above round-off of the drive's rate scale (band events are real then)."""
        top = float(np.max(np.abs(mean_element_rate(self.P, y))))
        return top > no_flow_rate(self.P)

    def stats_so_far(self) -> dict:
        """The counters of `summary.json` stats up to now (for a run that stops early, and for the
        checkpoint's `so_far`): steps, residual and Jacobian evaluations, and the Newton counters."""
        jac = self.newton.stats.jac_evals if self.newton is not None else None
        out = {"steps": self.steps, "rhs_evals": self.R.calls, "jac_evals": jac}
        out["residual_calls"] = self.R.calls
        if self.newton is not None:
            st = self.newton.stats
            out.update(
                factorizations=st.factorizations,
                linear_iters=st.psolves,
                solves_skipped=st.solves_skipped,
                jtimes=st.jtimes,
                jtimes_deferred=st.jtimes_deferred,
            )
        return out

    def _restart_with_algebraic_rates(self, t0: float, t1: float, y, yp) -> tuple:
        """Re-initialise IDA at t0 with ẏ of the algebraic unknowns (v for ρ = 0, Dirichlet rows) from
        a second consistent state at t0 + δ: ẏ_alg ≈ (y_alg(t0 + δ) − y_alg(t0))/δ.

        IDA's initial condition ('yp0') makes y_alg and ẏ_diff consistent but leaves ẏ_alg as given
        (0), so the first predictor misses v by h·v̇. Where v's tolerance is tight (atol·V_ref of
        1e-12 on a wall ramping from rest) no step size passes the error test: measured, a rate ramp
        0 → 3 over 1.3 at rtol 1e-6, atol 1e-12 failed at h = 1.9e-9 and now runs."""
        alg = np.asarray(self.P.algebraic, dtype=int)
        dt = 1e-6 * (t1 - t0)
        guess = y + dt * yp
        self._set_walls(t0 + dt, guess)
        try:
            ahead = self.ida.init_step(t0 + dt, guess, yp)
        except (RuntimeError, FloatingPointError) as exc:
            raise self._fail(
                f"no consistent state just after t = {t0:g} ({exc})", t0, y, yp
            ) from exc
        if not ahead.success:
            raise self._fail(f"no consistent state just after t = {t0:g}", t0, y, yp)
        yp = yp.copy()
        yp[alg] = (ahead.y[alg] - y[alg]) / dt
        log.info("first step at t = %g retried with the algebraic unknowns' rates", t0)
        return self._consistent(t0, y, yp)

    def _consistent(self, t0: float, y: np.ndarray, yp: np.ndarray) -> tuple:
        """IDA's consistent initial values at t0 (a located RunFailure when there are none)."""
        try:
            res = self.ida.init_step(t0, y, yp)
        except FieldError as exc:
            raise self._fail("non-finite value", t0, y, yp) from exc
        except (RuntimeError, FloatingPointError) as exc:
            raise self._fail(
                f"no consistent initial state ({exc}){self._ic_hint(y)}", t0, y, yp
            ) from exc
        if not res.success:
            raise self._fail(
                f"no consistent initial state: {res.message}{self._ic_hint(y)}", t0, y, yp
            )
        return res.y.copy(), res.yp.copy()

    def _check_theta(self, t, y):
        self.theta.check(t, y, self.stats_so_far())

    def theta_min_report(self) -> dict:
        """`ThetaWatch.report`: the lowest θ of all steps, when and where."""
        return self.theta.report()

    def _set_walls(self, t: float, y: np.ndarray) -> None:
        P = self.P
        lay = P.layout
        y[lay.v_lower] = 0.0
        if P.control == "rate":
            y[lay.v_upper] = float(P.drive.value(t))
        for k, tw in enumerate(P.theta_wall):
            if tw is not None:
                y[lay.theta_nodes[0 if k == 0 else -1]] = tw * tw
        if P.mobile:
            y[P.dens.q0] = 0.0
            y[P.dens.qL] = P.dens.mass

    def run(self, legs, y, yp, emit, first: bool, t_out: np.ndarray) -> Outcome:
        """`_run`, and a run that stops early (a failure, or an interruption raised by the checkpoint
        callback inside `emit`) carries the counters so far (QA 9b: an interrupted run's summary had
        null steps)."""
        self._t_checkpoint = float(legs[0][0]) if len(legs) else None

        def emit_marked(t, y, yp) -> None:
            emit(t, y, yp)
            self._t_checkpoint = float(t)  # the latest output (and checkpoint) time

        try:
            return self._run(legs, y, yp, emit_marked, first, t_out)
        except RunFailure as failure:
            if not failure.stats:
                failure.stats = self.stats_so_far()
            raise

    def _run(self, legs, y, yp, emit, first: bool, t_out: np.ndarray) -> Outcome:
        """Integrate over `legs` (arrays of times; leg[0] is the start). `first`: leg 0 starts the run
        (its start is an output time and E0 is set there). Frames at a jump carry the state after it."""

        def is_out(t: float) -> bool:
            return bool(np.any(np.isclose(t_out, t, rtol=1e-12, atol=1e-300)))

        P = self.P
        gl = P.layout.glob
        out = Outcome(t=float(legs[0][0]), y=y, yp=yp, band=self.band)
        t0_wall = _time.perf_counter()
        nfev = njev = 0
        y = np.array(y, dtype=float)
        yp = np.array(yp, dtype=float)
        for k, leg in enumerate(legs):
            t0 = float(leg[0])
            # the drive as this leg sees it: the new value at its start, the left limit at its end
            self.R.drive = P.drive.until(float(leg[-1]))
            y_old = y.copy()
            self._set_walls(t0, y)
            if first and k == 0:
                y[gl["E0"]] = self.R.energies(y)["E"]
            else:
                jump = self.R.energies(y)["E"] - self.R.energies(y_old)["E"]
                y[gl["work"]] += jump  # impulsive work of a velocity jump (ρ > 0, rate control)
                y[gl["work_abs"]] += abs(jump)
            y, yp = self._consistent(t0, y, yp)
            if k == 0:
                self._check_inside(t0, y)
            if (first and k == 0) or (k > 0 and is_out(t0)):
                self._check_theta(t0, y)
                emit(t0, y, yp)
            if first and k == 0 and self.quartic and self._yield_point(y)[0] < 0:
                # a start outside the yield circle (a critical start whose only steady state lies
                # there, or given values): elasticity is lost at t = 0 (the root fires on crossing)
                out.static_yield = self._static_yield(t0, y)
                out.t, out.y, out.yp = t0, y, yp
                return self._finish(out, nfev, njev, t0_wall)
            t_end_leg = float(leg[-1])
            y_start, yp_start, retried = y, yp, False
            t_ok = t0  # the latest time IDA returned from
            for t_target in leg[1:]:
                while True:
                    try:
                        res = self.ida.step(float(t_target), tstop=t_end_leg)
                    except FieldError as exc:
                        raise self._fail(
                            "non-finite value",
                            exc.t,
                            None,
                            None,
                            pos=float(P.layout.pos[exc.index]),
                            field_=FIELD_NAMES.get(P.layout.field[exc.index]),
                        ) from exc
                    except FloatingPointError as exc:
                        raise self._fail(
                            f"floating-point error ({exc})", self._t_seen, y, yp
                        ) from exc
                    except KeyError as exc:  # an IDA return flag scikit-sundae has no message for
                        raise self._fail(
                            f"IDA returned the flag {exc} (no message in scikit-sundae)",
                            max(self._t_seen, t0),
                            y,
                            yp,
                        ) from exc
                    if not res.success and not retried and float(res.t) == t0 and res.status == -3:
                        # the first step's error test failed down to h_min: the algebraic unknowns'
                        # rates (v̇, left 0 by IDA's initial condition) are what the predictor lacks
                        retried = True
                        y, yp = self._restart_with_algebraic_rates(t0, t_end_leg, y_start, yp_start)
                        continue
                    if not res.success:
                        kind = "too_many_steps" if res.status == IDA_TOO_MUCH_WORK else "diverged"
                        rotation = (
                            failure_text.rotation(self.P, res.y) if kind == "too_many_steps" else ""
                        )
                        rotation += failure_text.negative_density(self.P, res.y)
                        t_fail = float(res.t)
                        unset = 0.0 < abs(t_fail) < _TINY  # IDA_ILL_INPUT leaves it so (6.9e-310)
                        if unset or not t_ok <= t_fail <= t_end_leg:
                            t_fail = max(self._t_seen, t_ok)
                        raise self._fail(
                            f"IDA: {res.message}{self.theta.first_negative_text(t_fail)}"
                            + (self.theta.cold_start_hint(y_start) if t_fail <= t0 else "")
                            + rotation,
                            t_fail,
                            res.y,
                            res.yp,
                            kind=kind,
                        )
                    y, yp = res.y.copy(), res.yp.copy()
                    t_ok = float(res.t)
                    if res.status != ROOT_RETURN:
                        break
                    which = res.i_events[-1]
                    te = float(res.t)
                    # a homogeneous flow reversing has γ̇ = 0 everywhere at once: its round-off
                    # profile is no band (black-box QA: events on a uniform oscillation)
                    banded = self._is_banded(y)
                    for j, wall in ((0, "lower"), (1, "upper")):
                        if which[j] != 0 and banded:
                            kind = "reached" if which[j] > 0 else "left"
                            out.events.append({"event": f"band_{kind}_{wall}_wall", "t": te})
                            log.info("band edge %s the %s wall at t = %.6g", kind, wall, te)
                    if len(which) > 3 and which[3] != 0:
                        emit(te, y, yp)  # the last state inside the model, kept
                        raise self._law_failure(te, y)
                    if which[2] != 0:
                        out.static_yield = self._static_yield(te, y)
                        emit(te, y, yp)
                        out.t, out.y, out.yp = te, y, yp
                        nfev += res.nfev
                        njev += res.njev
                        return self._finish(out, nfev, njev, t0_wall)
                self._check_theta(float(res.t), y)
                last = t_target == t_end_leg and k == len(legs) - 1
                if (t_target != t_end_leg or last) and is_out(float(t_target)):
                    emit(float(t_target), y, yp)
            nfev += res.nfev
            njev += res.njev
            out.t = t_end_leg
        out.y, out.yp = y, yp
        return self._finish(out, nfev, njev, t0_wall)

    def _finish(self, out: Outcome, nfev: int, njev: int, t0_wall: float) -> Outcome:
        """Counters and wall time into the outcome. With the analytic Newton (`tegap.gap.newton`)
        `njev` is its Jacobian count (IDA's own counts only difference-quotient Jacobians)."""
        out.nfev, out.steps = nfev, self.steps
        out.njev = njev
        out.newton = {"residual_calls": self.R.calls, "newton_unknowns": self.newton_unknowns}
        if self.newton is not None:
            st = self.newton.stats
            out.njev = st.jac_evals
            out.newton.update(
                {
                    "factorizations": st.factorizations,
                    "linear_iters": st.psolves,
                    "solves_skipped": st.solves_skipped,
                    "jtimes": st.jtimes,
                    "jtimes_deferred": st.jtimes_deferred,
                }
            )
        out.wall_time = _time.perf_counter() - t0_wall
        return out
