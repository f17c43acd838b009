"""Side-by-side timing of tegap's gap solver, the scipy peer and the dgbsv limit (issue 6).

Protocol (one process, one run, so every ratio compares like with like on the same noisy machine):

1. **Equal accuracy.** For each solver and problem, a tolerance ladder at the calibration size `n_cal` is
   compared with a tight reference run (rtol `REF_RTOL`) of the *same* solver and discretisation; the
   loosest rtol whose probe (wall stress and T_m at the moving wall at t_end) is within `target` (relative)
   is used at every N. The achieved probe errors are re-measured at each N up to `ref_max_n`.
2. **Timing.** Median wall time over `repeats` runs (2 at 10⁴, and at 10⁵ as many as fit in
   `REPEAT_BUDGET_S`: 3 for tegap, 1 for the peer's ~95 s), counts from the last run.
3. **Limit.** `dgbsv` (LAPACK banded LU + solve) of the system tegap's Newton iteration factors — the
   coupled block of v, θ, ε (, ε_d) with its half-bandwidths (`tegap.gap.newton.BandNewton`; the energy
   accumulators are substituted, not factored) — `LIMIT_REPEATS` calls timed right after each tegap
   timing of that system, the median of all of them in the run (both problems), × tegap's Newton
   iterations.
4. **What is timed.** tegap: `tegap.gap.solve` whole (mesh, operators, Jacobian plan, integration,
   final frame); the peer: its integration (its grid and sparsity set-up excluded). The comparison is
   therefore conservative for tegap.

Counts. tegap (analytic Jacobian, `tegap.gap.newton`): Newton iterations = residual evaluations made by
IDA (one per iteration, consistent initial values included), Jacobian evaluations = preconditioner set-ups
(one `dgbtrf` each; a changed c_j between set-ups re-factors the stored partials, counted in
`extra["factorizations"]`); no difference-quotient residuals. With IDA's difference-quotient band Jacobian (a
mobile ρ₂) each Jacobian costs ml + mu + 1 residuals, counted into `res_evals`. scipy BDF's `nfev` counts
one f per Newton iteration; the peer counts every rhs call itself (FD Jacobian columns included).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import importlib.util
import logging
import math
import statistics
import time
from typing import Any

import numpy as np

from tegap.bench import limit, peer
from tegap.bench.cases import bench_case
from tegap.results import Recorder

log = logging.getLogger(__name__)

# 1e-10 (atol 1e-13) is at round-off for the P2 gap system: IDA's corrector fails on the stationary
# band (t ≈ 22, with the analytic and with the difference-quotient Jacobian alike); 1e-9 runs and is
# still five decades below the 1e-4 probe target.
REF_RTOL = 1e-9
RTOL_LADDER = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 1e-7, 1e-8, 1e-9)
ATOL_FACTOR = 1e-3  # atol = rtol·ATOL_FACTOR (θ, strains; the peer's v gets rtol·V)


# The limit's dgbsv is sampled right after every tegap timing of its system (LIMIT_REPEATS calls), and
# each limit row uses the median of all samples of that system in the run: a median of 7 calls taken at
# one moment moved by up to 60 % between the transient and the stationary rows of one run (the same
# system) on the shared machine, and a median of 21 taken once by 2.3-3.9 ms between runs.
LIMIT_REPEATS = 11


def _limit_rows(rows: list[dict], pending: list[tuple], samples: dict) -> None:
    """Fill in the limit rows (placeholders in `rows`) from the pooled dgbsv samples."""
    for index, (pb, N, order, rt, last, key) in pending:
        t_lu = statistics.median(samples[key])
        n_lu = key[0]
        lim = Run(last.probe, t_lu * last.newton, last.newton, last.newton, 0, 0, n_lu, last.band)
        r = _row(pb, N, order, "limit", rt, t_lu * last.newton, lim, None, len(samples[key]))
        r["dgbsv_s"] = t_lu
        rows[index] = r


def gap_available() -> bool:
    """True when `tegap.gap.solve` can be imported."""
    try:
        mod = importlib.import_module("tegap.gap")
    except Exception:  # any import failure means "not there yet"
        return False
    return hasattr(mod, "solve")


def _rel_err(a: dict[str, float], b: dict[str, float]) -> float:
    """Max relative probe difference."""
    return max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-300) for k in b)


# ------------------------------------------------------------------------------ single runs
@dataclasses.dataclass
class Run:
    """One timed run of one solver."""

    probe: dict[str, float]
    wall_time_s: float
    steps: int
    newton: int
    res_evals: int
    jac_evals: int
    n_dof: int
    band: tuple[int, int] = (0, 0)
    extra: dict[str, Any] = dataclasses.field(default_factory=dict)


def run_tegap(problem: str, N: int, order: int, rtol: float) -> Run:
    """tegap.gap.solve on the benchmark case; probe from Final.final and the last frame."""
    gap = importlib.import_module("tegap.gap")
    case = bench_case(problem, N, order, rtol=rtol, atol=rtol * ATOL_FACTOR)
    rec = Recorder()
    t0 = time.perf_counter()
    fin = gap.solve(case, rec)
    wall = time.perf_counter() - t0
    st = fin.stats
    nfev, njev = int(st.get("rhs_evals", 0)), int(st.get("jac_evals", 0))
    probe = {
        "wall_stress": float(fin.final["wall_stress"]),
        "T_m_wall": float(rec.frames[-1].point_data["T_m"][-1]),
    }
    mesh = fin.extra["mesh"]
    ml, mu = int(mesh["lband"]), int(mesh["uband"])
    analytic = "factorizations" in st  # tegap.gap.newton: analytic Jacobian, no DQ residuals
    newton = int(st.get("residual_calls", nfev))
    return Run(
        probe=probe,
        wall_time_s=wall,
        steps=int(st.get("steps", 0)),
        newton=newton,
        res_evals=nfev if analytic else nfev + njev * (ml + mu + 1),
        jac_evals=njev,
        n_dof=int(mesh["unknowns"]),
        band=(ml, mu),
        extra={
            "analytic_jacobian": analytic,
            "newton_n": int(mesh.get("newton_unknowns", mesh["unknowns"])),
            **{
                k: st[k]
                for k in ("factorizations", "linear_iters", "solves_skipped", "jtimes")
                if k in st
            },
        },
    )


def run_peer(problem: str, N: int, rtol: float, jac_mode: str = "colored") -> Run:
    """The scipy BDF peer on the same case (its own P1/P0-like finite differences)."""
    case = bench_case(problem, N, 1, rtol=rtol, atol=rtol * ATOL_FACTOR)
    r = peer.solve_peer(case, rtol, rtol * ATOL_FACTOR, jac_mode=jac_mode)
    return Run(
        probe=r.probe,
        wall_time_s=r.wall_time_s,
        steps=r.steps,
        newton=r.newton_iters,
        res_evals=r.rhs_evals,
        jac_evals=r.jac_evals,
        n_dof=r.n,
        extra={"lu": r.lu, "rho": r.rho},
    )


def _runner(solver: str, order: int):
    if solver == "tegap":
        return lambda pb, N, rt: run_tegap(pb, N, order, rt)
    return lambda pb, N, rt: run_peer(pb, N, rt)


# ------------------------------------------------------------------------------ calibration
def calibrate(
    solver: str, problem: str, order: int, n_cal: int, target: float, ref_rtol: float = REF_RTOL
) -> tuple[float, list[dict]]:
    """Loosest rtol of RTOL_LADDER whose probe is within `target` of the `ref_rtol` run at n_cal."""
    run = _runner(solver, order)
    ref = run(problem, n_cal, ref_rtol).probe
    ladder = []
    chosen = RTOL_LADDER[-1]
    for rt in RTOL_LADDER:
        err = _rel_err(run(problem, n_cal, rt).probe, ref)
        ladder.append({"rtol": rt, "probe_err": err})
        log.info(
            "calibrate %s %s P%d N=%d rtol=%g err=%.2e", solver, problem, order, n_cal, rt, err
        )
        if err <= target:
            chosen = rt
            break
    return chosen, ladder


# ------------------------------------------------------------------------------ the benchmark
# Repeats are cut where they would take longer than this in all (the peer's 10⁵ run takes ~95 s):
# a single timing on this shared machine moved by up to 20 % between identical runs.
REPEAT_BUDGET_S = 90.0


def timed(fn, repeats: int, budget_s: float = REPEAT_BUDGET_S) -> tuple[float, Run, int]:
    """Median wall time of up to `repeats` calls of fn() -> Run, the last Run, and the number of
    calls made: one always, another only while the calls so far and one more fit in `budget_s`."""
    walls, last = [], None
    while len(walls) < max(1, repeats):
        if walls and sum(walls) + walls[-1] > budget_s:
            break
        last = fn()
        walls.append(last.wall_time_s)
    return statistics.median(walls), last, len(walls)


def _row(problem, N, order, solver, rtol, wall, run: Run, err, repeats) -> dict[str, Any]:
    steps = max(run.steps, 1)
    return {
        "problem": problem,
        "N": N,
        "order": order,
        "solver": solver,
        "n_dof": run.n_dof,
        "rtol": rtol,
        "repeats": repeats,
        "wall_s": wall,
        "steps": run.steps,
        "newton": run.newton,
        "res_evals": run.res_evals,
        "jac_evals": run.jac_evals,
        "us_per_step": 1e6 * wall / steps,
        "ns_per_dof_step": 1e9 * wall / (steps * run.n_dof),
        "probe": run.probe,
        "probe_err": err,
        **({"band": list(run.band)} if run.band != (0, 0) else {}),
    }


def repeats_for(N: int, base: int) -> int:
    """Repeats asked for at size N: `base` (≥ 3) except 2 at 10⁴ ≤ N < 10⁵, where the runs are
    many and short; at 10⁵ `base` again, within `REPEAT_BUDGET_S` (`timed`)."""
    if 10_000 <= N < 100_000:
        return max(1, min(base, 2))
    return base


def scaling_exponent(rows: list[dict], solver: str, problem: str, order: int, n_min: int) -> float:
    """Slope of log(wall) vs log(N) over N ≥ n_min (nan with fewer than two sizes)."""
    pts = [
        (r["N"], r["wall_s"])
        for r in rows
        if r["solver"] == solver
        and r["problem"] == problem
        and r["order"] == order
        and r["N"] >= n_min
    ]
    if len(pts) < 2:
        return math.nan
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def benchmark(
    sizes: tuple[int, ...],
    problems: tuple[str, ...] = ("transient", "stationary"),
    orders: tuple[int, ...] = (1, 2),
    *,
    repeats: int = 3,
    n_cal: int = 1000,
    target: float = 1e-4,
    ref_max_n: int = 1000,
    max_n: dict[str, int] | None = None,
    with_tegap: bool | None = None,
    uniform: bool = True,
    ref_rtol: float = REF_RTOL,
) -> dict[str, Any]:
    """Run everything; returns the JSON summary (keys ratio_vs_peer, ratio_vs_limit,
    scaling_exponent, rows, plus calibration, notes)."""
    notes: list[str] = []
    if with_tegap is None:
        with_tegap = gap_available()
    if not with_tegap:
        notes.append("tegap.gap is missing: tegap rows (a) skipped, peer and limit only")
    max_n = max_n or {}
    solvers = [("peer", 1)] + ([("tegap", o) for o in orders] if with_tegap else [])
    rows: list[dict] = []
    pending: list[tuple] = []  # limit rows waiting for the pooled dgbsv median
    samples: dict[tuple, list[float]] = {}  # (n, kl, ku) → dgbsv seconds
    calib: dict[str, Any] = {}
    for pb in problems:
        for solver, order in solvers:
            key = f"{solver}/{pb}/P{order}"
            rt, ladder = calibrate(solver, pb, order, n_cal, target, ref_rtol)
            calib[key] = {"rtol": rt, "n_cal": n_cal, "ladder": ladder}
            run = _runner(solver, order)
            for N in sizes:
                if max_n.get(pb, max(sizes)) < N:
                    continue
                reps = repeats_for(N, repeats)
                wall, last, reps = timed(functools.partial(run, pb, N, rt), reps)
                err = None
                if ref_max_n >= N:
                    err = _rel_err(last.probe, run(pb, N, ref_rtol).probe)
                rows.append(_row(pb, N, order, solver, rt, wall, last, err, reps))
                log.info("%s N=%d: %.3fs, %d steps", key, N, wall, last.steps)
                if solver == "tegap":
                    ml, mu = last.band
                    # the system tegap factors: the coupled block (accumulators are substituted)
                    key = (int(last.extra.get("newton_n", last.n_dof)), ml, mu)
                    samples.setdefault(key, []).extend(limit.dgbsv_times(*key, LIMIT_REPEATS))
                    pending.append((len(rows), (pb, N, order, rt, last, key)))
                    rows.append({})  # filled in by _limit_rows once every sample is in
    _limit_rows(rows, pending, samples)
    ratio_peer: dict[str, float] = {}
    ratio_limit: dict[str, float] = {}
    expo: dict[str, float] = {}
    for r in rows:
        if r["solver"] != "tegap":
            continue
        k = f"{r['problem']}/N{r['N']}/P{r['order']}"
        for other, store in (("peer", ratio_peer), ("limit", ratio_limit)):
            o = [
                x
                for x in rows
                if x["solver"] == other
                and x["problem"] == r["problem"]
                and x["N"] == r["N"]
                and (other == "peer" or x["order"] == r["order"])
            ]
            if o:
                store[k] = r["wall_s"] / o[0]["wall_s"]
    n_min = 1000 if max(sizes) >= 100_000 else min(sizes)
    for pb in problems:
        for solver, order in solvers:
            e = scaling_exponent(rows, solver, pb, order, n_min)
            if not math.isnan(e):
                expo[f"{solver}/{pb}/P{order}"] = e
    out = {
        "ratio_vs_peer": ratio_peer,
        "ratio_vs_limit": ratio_limit,
        "scaling_exponent": expo,
        "scaling_fit_n_min": n_min,
        "rows": rows,
        "calibration": calib,
        "target_rel_probe_err": target,
        "ref_rtol": ref_rtol,
        "notes": notes,
    }
    if uniform:
        out["uniform"] = uniform_core_row(notes)
    return out


# ------------------------------------------------------------------------------ uniform core
def uniform_core_row(notes: list[str], n_rates: int = 100) -> dict[str, Any] | None:
    """Runs/second of tegap's uniform core on a 100-rate flow curve vs scipy Radau (skipped if absent)."""
    try:
        uni = importlib.import_module("tegap.uniform")
    except Exception:
        uni = None
    if uni is None or not hasattr(uni, "flow_curve"):
        notes.append("tegap.uniform.flow_curve missing: uniform-core row skipped")
        return None
    from tegap.bench.uniform_ref import flow_curve_radau, flow_curve_tegap

    t_teg, sig_teg = flow_curve_tegap(uni, n_rates)
    t_rad, sig_rad = flow_curve_radau(n_rates)
    err = float(np.max(np.abs(sig_teg - sig_rad) / np.abs(sig_rad)))
    return {
        "n_rates": n_rates,
        "tegap_runs_per_s": n_rates / t_teg,
        "radau_runs_per_s": n_rates / t_rad,
        "ratio_time_tegap_over_radau": t_teg / t_rad,
        "max_rel_sigma_diff": err,
    }
