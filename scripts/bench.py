#!/usr/bin/env python
"""Benchmark tegap's gap solver against the scipy peer and the dgbsv limit, side by side in one run.

Usage:
    .venv/bin/python scripts/bench.py            # N = 1e2 … 1e5 (stationary up to 1e4), P1 and P2
    .venv/bin/python scripts/bench.py --quick    # N ≤ 1e3, CI smoke (a few minutes on a loaded box)
    .venv/bin/python scripts/bench.py --json     # one JSON object on stdout (keys ratio_vs_peer,
                                                 # ratio_vs_limit, scaling_exponent, rows, …)

See `tegap.bench.runner` for the protocol (equal probe accuracy, medians, the limit) and
`tegap.bench.peer` for the peer's formulation (small ρ, documented). Timings on a shared machine are
noisy: compare ratios within one run.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys

from tegap.bench import runner


def quick_config() -> dict:
    """Small sizes for CI: ≤ 1e3 elements, calibration and references at N = 100 (rtol 1e-9)."""
    return {
        "sizes": (100, 1000),
        "orders": (1, 2),
        "repeats": 1,
        "n_cal": 100,
        "ref_max_n": 100,
        "ref_rtol": 1e-9,
        "max_n": {"stationary": 100},
    }


def full_config() -> dict:
    """Full sweep: 1e2 … 1e5 for the transient, the stationary band up to 1e4."""
    return {
        "sizes": (100, 1000, 10_000, 100_000),
        "orders": (1, 2),
        "repeats": 3,
        "n_cal": 1000,
        "ref_max_n": 1000,
        "max_n": {"stationary": 10_000},
    }


def format_table(summary: dict) -> str:
    """The result rows as a fixed-width text table, then ratios and exponents."""
    head = (
        f"{'problem':<11}{'N':>7} {'P':>2} {'solver':<6}{'dof':>8}{'rtol':>8}{'rep':>4}"
        f"{'wall s':>10}{'steps':>7}{'newton':>8}{'res ev':>8}{'jac':>6}"
        f"{'us/step':>10}{'ns/dof/st':>10}{'probe err':>10}"
    )
    lines = [head, "-" * len(head)]
    for r in summary["rows"]:
        err = "-" if r["probe_err"] is None else f"{r['probe_err']:.1e}"
        newton = str(r["newton"])  # counted exactly (tegap: IDA's residual calls)
        lines.append(
            f"{r['problem']:<11}{r['N']:>7} {r['order']:>2} {r['solver']:<6}{r['n_dof']:>8}"
            f"{r['rtol']:>8.0e}{r['repeats']:>4}{r['wall_s']:>10.4f}{r['steps']:>7}{newton:>8}"
            f"{r['res_evals']:>8}{r['jac_evals']:>6}{r['us_per_step']:>10.1f}"
            f"{r['ns_per_dof_step']:>10.1f}{err:>10}"
        )
    lines.append("")
    for name in ("ratio_vs_peer", "ratio_vs_limit"):
        lines.append(f"{name} (tegap wall / other wall):")
        for k, v in summary[name].items():
            lines.append(f"  {k:<28}{v:8.2f}")
    lines.append(f"scaling_exponent (wall ~ N^p, N >= {summary['scaling_fit_n_min']}):")
    for k, v in summary["scaling_exponent"].items():
        lines.append(f"  {k:<28}{v:8.3f}")
    u = summary.get("uniform")
    if u:
        lines.append(
            f"uniform core, {u['n_rates']}-rate flow curve: tegap {u['tegap_runs_per_s']:.1f} "
            f"runs/s, scipy Radau {u['radau_runs_per_s']:.1f} runs/s "
            f"(max rel σ diff {u['max_rel_sigma_diff']:.1e})"
        )
    for n in summary["notes"]:
        lines.append(f"note: {n}")
    return "\n".join(lines)


def _clean(x):
    """JSON-safe (nan → None)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="N <= 1e3, CI smoke")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--save", metavar="PATH", help="also write the JSON object to PATH")
    ap.add_argument("--sizes", type=int, nargs="*", help="override element counts")
    ap.add_argument("--problems", nargs="*", default=["transient", "stationary"])
    ap.add_argument("--orders", type=int, nargs="*", help="tegap orders (default 1 2)")
    ap.add_argument("--repeats", type=int, help="timing repeats (>= 3 where affordable)")
    ap.add_argument("--target", type=float, default=1e-4, help="relative probe accuracy")
    ap.add_argument("--no-uniform", action="store_true", help="skip the uniform-core row")
    ap.add_argument("--ref-max-n", type=int, help="largest N with a tight reference run")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        stream=sys.stderr,
        format="%(asctime)s %(name)s: %(message)s",
    )
    cfg = quick_config() if args.quick else full_config()
    if args.sizes:
        cfg["sizes"] = tuple(args.sizes)
    if args.orders:
        cfg["orders"] = tuple(args.orders)
    if args.repeats:
        cfg["repeats"] = args.repeats
    if args.ref_max_n is not None:
        cfg["ref_max_n"] = args.ref_max_n
    if not runner.gap_available():
        print(
            "note: tegap.gap is missing -> skipping (a), timing peer and limit only",
            file=sys.stderr,
        )
    summary = runner.benchmark(
        problems=tuple(args.problems),
        target=args.target,
        uniform=not args.no_uniform,
        **cfg,
    )
    if args.save:
        with open(args.save, "w", encoding="utf-8") as fh:
            json.dump(_clean(summary), fh, indent=1)
    if args.json:
        print(json.dumps(_clean(summary), indent=1))
    else:
        print(format_table(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
