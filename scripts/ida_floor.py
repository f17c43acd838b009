"""IDA's own cost per Newton iteration, beside one `dgbsv` of the benchmark's system (issue 6).

Criterion 2 of issue 6 compares tegap's cost per Newton iteration with one LAPACK `dgbsv` of its
Newton system. Part of that cost is SUNDIALS IDA itself (predictor, error test, weights, GMRES's
vector work, scikit-sundae's callbacks), which no residual or Jacobian code can remove. This script
measures it: IDA with tegap's options (GMRES, Krylov dimension 5, an exact preconditioner, BDF order
≤ 3, rtol 3e-4 and atol 3e-7 as the benchmark's calibrated transient) on a diagonal linear DAE
ẏ = −k y of the same size (3N + 2 unknowns of the P1 gap at N elements, half-bandwidths 4), whose
callbacks cost one vector operation each, so that nearly all of its time is IDA's. In the same run it
times `dgbsv` of that size and bandwidth (`tegap.bench.limit`), and prints IDA's time per Newton
iteration in units of one `dgbsv`.

    .venv/bin/python scripts/ida_floor.py            # N = 10³, 10⁴, 10⁵ (about 10 s)
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from sksundae.ida import IDA, IDAJacTimes, IDAPrecond

from tegap.bench.limit import dgbsv_times


def ida_run(n: int, rtol: float = 3e-4, atol: float = 3e-7, t_end: float = 20.0) -> dict:
    """Wall time, steps, residual calls and y(t_end) of IDA on ẏ = −k y, k spread over [1e-2, 1]."""
    k = np.geomspace(1e-2, 1.0, n)
    calls = {"res": 0, "steps": 0, "t": -np.inf}

    def res(t, y, yp, r):
        calls["res"] += 1
        np.multiply(k, y, out=r)
        r += yp

    def setup(t, y, yp, r, cj):
        pass

    def psolve(t, y, yp, r, rv, zv, cj, delta):
        np.divide(rv, cj + k, out=zv)

    def jtimes(t, y, yp, r, v, Jv, cj):
        np.multiply(v, cj + k, out=Jv)

    def events(t, y, yp, out):  # tegap counts its steps the same way
        if t > calls["t"]:
            calls["t"] = t
            calls["steps"] += 1
        out[0] = 1.0

    events.terminal = [False]
    solver = IDA(
        res,
        rtol=rtol,
        atol=atol,
        linsolver="gmres",
        krylov_dim=5,
        precond=IDAPrecond(setup, psolve),
        jactimes=IDAJacTimes(None, jtimes),
        max_order=3,
        max_num_steps=100_000,
        eventsfn=events,
        num_events=1,
    )
    y0 = np.ones(n)
    t0 = time.perf_counter()
    solver.init_step(0.0, y0, -k * y0)
    out = solver.step(t_end, tstop=t_end)
    wall = time.perf_counter() - t0
    if not out.success:
        raise RuntimeError(out.message)
    return {"wall_s": wall, "steps": calls["steps"], "newton": calls["res"], "y": out.y}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, nargs="+", default=[1000, 10_000, 100_000])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print(
        f"{'N':>7} {'unknowns':>9} {'steps':>6} {'Newton':>7} {'IDA ms':>9} "
        f"{'µs/Newton':>10} {'dgbsv µs':>9} {'IDA/dgbsv':>10}"
    )
    for N in args.elements:
        n = 3 * N + 2
        runs = [ida_run(n) for _ in range(args.repeats)]
        wall = statistics.median(r["wall_s"] for r in runs)
        newton = runs[-1]["newton"]
        lu = statistics.median(dgbsv_times(n, 4, 4, 11))
        per = wall / newton
        print(
            f"{N:>7} {n:>9} {runs[-1]['steps']:>6} {newton:>7} {1e3 * wall:>9.1f} "
            f"{1e6 * per:>10.1f} {1e6 * lu:>9.1f} {per / lu:>10.2f}"
        )


if __name__ == "__main__":
    main()
