"""`tegap.gap.solve`: the finite-element gap solver (docs/ARCHITECTURE.md "Solver contract").

    ρ ∂_t v = ∂_y σ,  σ = σ^e + ηγ̇,  γ̇ = ½∂_y v                                  (Eq. (1))
    ∂_t ε = γ̇(1 − 2ε_d) − ε/τ + D_e∂²ε,  ∂_t ε_d = 2γ̇ε − ε_d/τ + D_e∂²ε_d       (Eq. (12); (3a))
    ∂_t θ = D ∂²θ − r_m h(θ)(θ − f²γ̇²),  θ = T_m²                               (Eq. (6)/(8), (41))
on 0 ≤ y ≤ L, rate control v(L) = V(t) or stress control σ(L) = Σ(t) (MODEL.md §2).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

import numpy as np

from tegap.drive import output_times, segments, snap_to_breaks
from tegap.errors import RunFailure
from tegap.gap.frames import columns_for, make_frame
from tegap.gap.initial import initial_state
from tegap.gap.problem import GapProblem, Sources, build_problem, layout_signature
from tegap.gap.residual import Residual
from tegap.gap.stepper import Outcome, Stepper
from tegap.results import Final, Observer, RunMeta
from tegap.sundials_output import captured

log = logging.getLogger(__name__)

# checkpoint(t, y, ẏ, meta): meta = {"layout": layout_signature(P)} (tegap.run stores and checks it)
Checkpoint = Callable[[float, np.ndarray, np.ndarray, dict], None]


def _legs(case, P: GapProblem, t_start: float | None):
    breaks = P.drive.breakpoints(case.time.t_end)
    t_out = snap_to_breaks(output_times(case.output.times, case.time.t_end), breaks)
    legs = segments(t_out, breaks)
    if t_start is None:
        return t_out, legs
    kept = []
    for leg in legs:
        if leg[-1] <= t_start:
            continue
        if leg[0] < t_start:
            leg = np.concatenate([[t_start], leg[leg > t_start]])
        kept.append(leg)
    return t_out, kept


COUNTERS = ("steps", "rhs_evals", "jac_evals")  # and the Newton counters (`Stepper.stats_so_far`)


def _so_far(prior: dict, counts: dict, theta_min: dict) -> dict:
    """This run's counters and θ's lowest value, plus those of the run before a restart (the
    `so_far` entry of its checkpoint): a resumed run's summary covers the whole run."""
    out = {}
    for key in (*COUNTERS, *(k for k in counts if k not in COUNTERS)):
        if key == "theta_min" or (key not in prior and key not in counts):
            continue
        a, b = prior.get(key), counts.get(key)
        out[key] = b if a is None else (a if b is None else a + b)
    before = prior.get("theta_min") or {}
    pick = theta_min
    if before and (not theta_min or before["value"] < theta_min["value"]):
        pick = before
    out["theta_min"] = dict(pick) if pick else {}
    return out


def _prescribed_walls(P: GapProblem, R: Residual, t: float, y: np.ndarray) -> np.ndarray:
    """y with the wall velocities of a rate-controlled run set to their prescribed values at t. At
    an output time IDA interpolates every unknown, the algebraic Dirichlet ones too (QA 14a LOW-3:
    history's wall_velocity 0.0052670274 where V(t) = 0.0052670202, rtol 1e-4)."""
    if P.control != "rate":
        return y
    y = y.copy()
    y[P.layout.v_lower] = 0.0
    y[P.layout.v_upper] = float(R.drive.value(t))
    return y


def run_problem(
    P: GapProblem,
    observer: Observer,
    *,
    checkpoint: Checkpoint | None = None,
    restart: tuple | None = None,
    analytic_jacobian: bool = True,
) -> tuple[Final, Outcome]:
    """Integrate a built problem; returns the Final and the stepper outcome (final y, ẏ).
    `analytic_jacobian=False`: IDA's difference-quotient band Jacobian (`tegap.gap.stepper`)."""
    case = P.case
    R = Residual(P)
    observer.start(RunMeta(case=case, solver="gap", columns=columns_for(P)))
    t_start = None if restart is None else float(restart[0])
    # counters and θ's lowest value of the run before the restart (the checkpoint's "so_far")
    prior = dict(restart[3]) if restart is not None and len(restart) > 3 and restart[3] else {}
    t_out, legs = _legs(case, P, t_start)
    if restart is None:
        y0 = initial_state(P)
        yp0 = np.zeros_like(y0)
    else:
        y0 = np.array(restart[1], dtype=float)
        yp0 = np.array(restart[2], dtype=float)
        if y0.shape != (P.layout.n,):
            raise RunFailure(
                f"restart state has {y0.size} unknowns, the problem {P.layout.n}", t=t_start
            )

    floor = RateFloorWatch(P)

    def emit(t, y, yp):
        frame = make_frame(P, R, t, _prescribed_walls(P, R, t, y), yp)
        floor.see(frame)
        observer.frame(frame)
        log.info(
            "t = %.6g  wall stress %.6g  band %.4g",
            t,
            frame.scalars["wall_stress"],
            frame.scalars["band_width"],
        )
        if checkpoint is not None:
            so_far = _so_far(prior, stepper.stats_so_far(), stepper.theta_min_report())
            checkpoint(float(t), y.copy(), yp.copy(), {"layout": signature, "so_far": so_far})

    signature = layout_signature(P) if checkpoint is not None else None
    stepper = Stepper(P, R, analytic_jacobian=analytic_jacobian)
    if not legs:
        raise RunFailure("nothing to integrate after the restart time", t=t_start)
    with np.errstate(under="ignore"):
        with captured(log):
            try:
                out = stepper.run(legs, y0, yp0, emit, first=restart is None, t_out=t_out)
            except RunFailure as failure:  # a resumed run's counters cover the whole run (QA 17 F6)
                if prior:
                    counts = {k: v for k, v in failure.stats.items() if k != "wall_time_s"}
                    merged = _so_far(prior, counts, {})
                    merged.pop("theta_min", None)
                    failure.stats = {**failure.stats, **merged}
                raise
        _, wall = R.evaluate(out.t, out.y, out.yp)
        energy = R.budget(out.y)
    V = float(out.y[P.layout.v_upper])
    final = {
        "t": float(out.t),
        "wall_stress": wall["sigma_L"],
        "wall_velocity": V,
        "apparent_rate": V / P.L,
    }
    newton = {k: v for k, v in out.newton.items() if k != "newton_unknowns"}
    total = _so_far(
        prior,
        {"steps": out.steps, "rhs_evals": out.nfev, "jac_evals": out.njev, **newton},
        stepper.theta_min_report(),
    )
    stats = {
        **{k: v for k, v in total.items() if k != "theta_min"},
        "newton_unknowns": out.newton.get("newton_unknowns"),
        "wall_time_s": out.wall_time,
    }
    extra = {
        "events": out.events,
        "static_yield": out.static_yield,
        "theta_min": total["theta_min"],
        "mesh": {
            "elements": P.mesh.n_elements,
            "order": P.order,
            "unknowns": P.layout.n,
            "lband": out.band[0],
            "uband": out.band[1],
            "newton_unknowns": out.newton.get("newton_unknowns", P.layout.n),
        },
    }
    if floor.found is not None:
        extra["rate_unresolved"] = floor.found
        log.warning("%s: %s", case.name, floor.found["warning"])
    return Final(final=final, energy=energy, stats=stats, extra=extra), out


class RateFloorWatch:
    """Under stress control without inertia γ̇ = (Σ − σ^e)/η is a difference: σ^e carries the relative
    error rtol of ε, so while the state moves γ̇ can carry an absolute error up to about
    rtol·|Σ|/η (the floor). `found`: the first output frame of a decay (max|γ̇| lower than at the
    frame before by more than DECAY_REL) below RATE_FLOOR_MARGIN floors, or None. QA 13a: a viscosity
    bifurcation to rest (Σ = 12, η = 0.02, rtol 1e-9: floor 6e-7) agreed with the ODE core to 8e-7 at
    γ̇ = 3.9e-4, was 1.4e-3 low at 4.9e-6 and 45 % low at 2.9e-7 (θ's atol adds to it there: at
    rtol 1e-11, 29 %; with atol_theta 1e-30 the steps ran out). The ODE core eliminates ε through the
    constraint and carries ln θ, so it follows a decay to rest relatively. A steady creep has no
    such error (QA 13b: 50 floors, 4e-9 of the core's rate), so only a decay is flagged; the bound is
    loose (the shipped bifurcations were 1e2–1e8 below it where flagged), hence "can"."""

    def __init__(self, P: GapProblem) -> None:
        m = P.model.material
        self.active = P.control == "stress" and m.rho == 0 and m.eta > 0
        self.rtol, self.eta = float(P.case.time.rtol), float(m.eta)
        self._last_rate: float | None = None
        self.found: dict | None = None

    def see(self, frame) -> None:
        if not self.active or self.found is not None:
            return
        rate = float(frame.scalars["gamma_dot_max"])
        last, self._last_rate = self._last_rate, rate
        floor = self.rtol * abs(float(frame.scalars["wall_stress"])) / self.eta
        decaying = last is not None and rate < (1.0 - DECAY_REL) * last
        if decaying and 0.0 < rate < RATE_FLOOR_MARGIN * floor:
            self.found = {
                "t": float(frame.t),
                "gamma_dot_max": rate,
                "floor": floor,
                "warning": (
                    f"from t = {frame.t:.6g} the rate decays through max|γ̇| = {rate:.3g}, within "
                    f"{RATE_FLOOR_MARGIN:g}× of rtol·|Σ|/η = {floor:.3g}: γ̇ = (Σ − σ^e)/η can carry "
                    "an absolute error up to about that from σ^e's relative tolerance, so the gap's "
                    "late rate is not reliable relatively (a uniform case's decay to rest is followed "
                    "relatively by the ODE core, solver: uniform; or lower time.rtol)"
                ),
            }


RATE_FLOOR_MARGIN = 100.0  # flagged below this many floors (the errors seen grow from ~1e-4 there)
DECAY_REL = 0.01  # a frame's max|γ̇| this far below the last one's is a decay, not a steady creep


def preflight(case) -> dict | None:
    """The run's start without running it (`tegap check`): raises the CaseError of `initial_state`
    (a critical start no steady state exists for); returns {"radius": r/r_Y, "y": where} at the point
    farthest outside the yield circle (Eq. (18)), where the run reports static yield at t = 0, else
    None. Builds the problem (mesh and operators), but no Jacobian plan and no IDA."""
    from tegap.gap.initial import yield_point

    P = build_problem(case)
    y = initial_state(P)
    if P.model.quartic_K2 is None:
        return None
    margin, ps, _, i = yield_point(P, y)
    if not margin < 0:
        return None
    return {"radius": math.sqrt(1.0 - margin), "y": float(ps.y[i])}


def solve(
    case,
    observer: Observer,
    *,
    checkpoint: Checkpoint | None = None,
    restart: tuple | None = None,
    sources: Sources | None = None,
) -> Final:
    """Run one case on the FE gap solver (see module docstring).

    `checkpoint(t, y, ẏ, meta)` is called at every output time (meta: the layout signature and
    `so_far`, the counters and θ's lowest value up to t); `restart=(t, y, ẏ[, so_far])` continues
    from such a state (frames after t only; the summary's counts then cover the whole run).
    `sources` is the manufactured-solution hook (tests).
    """
    P = build_problem(case, sources=sources)
    final, _ = run_problem(P, observer, checkpoint=checkpoint, restart=restart)
    return final
