"""Mesh convergence of the S1 band stress and the S2 T_m decay length on three meshes (P1).

    .venv/bin/python scripts/gap_convergence.py

S1: cases/gap/shear-band-width.yaml at V = 40 (d ≈ 32), wall stress against the equal-area σ*.
S2: cases/gap/nonlocal-fluidization.yaml, T_m decay length in the solid against 2ℓ_θ.
Prints a markdown table: elements, h, value, relative error, observed order p (log error ratio over log mesh ratio).
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

from tegap import gap
from tegap.analysis import run_analysis
from tegap.config import load_case
from tegap.model import analytic_gap as ag
from tegap.results import Recorder

CASES = Path(__file__).resolve().parents[1] / "cases" / "gap"


def _measure(name: str, overrides: list[str]) -> tuple[object, dict, float]:
    case = dataclasses.replace(load_case(CASES / name, overrides=overrides), sweep=None)
    rec = Recorder()
    t0 = time.perf_counter()
    gap.solve(case, rec)
    return case, run_analysis(case, rec.frames), time.perf_counter() - t0


def _rows(label: str, L: float, meshes: list[int], values: list[float], exact: float, secs):
    out = []
    errs = [abs(v / exact - 1.0) for v in values]
    for i, (n, v, e, s) in enumerate(zip(meshes, values, errs, secs)):
        p = ""
        if i > 0 and errs[i] > 0 and errs[i - 1] > 0:
            p = f"{math.log(errs[i - 1] / errs[i]) / math.log(meshes[i] / meshes[i - 1]):.2f}"
        out.append(
            f"| {label} | {n} | {L / n:.4g} | {v:.7g} | {exact:.7g} | {e:.2e} | {p} | {s:.1f} |"
        )
    return out


def main() -> None:
    lines = [
        "| quantity | elements | h | measured | analytic | rel. error | order | wall s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    meshes = [150, 200, 300]
    vals, secs = [], []
    for n in meshes:
        case, an, s = _measure(
            "shear-band-width.yaml",
            ["drive.value=40.0", f"gap.elements={n}", "time.t_end=600.0", "output.vtu=false"],
        )
        vals.append(an["band_width"]["sigma"])
        secs.append(s)
    m = case.material
    sig, _ = ag.equal_area_stress(m.K, m.eta, m.relaxation.lambda1, m.relaxation.T0, m.meso.f)
    lines += _rows("S1 wall stress σ (V = 40)", case.gap.L, meshes, vals, sig, secs)

    meshes = [80, 160, 320]
    vals, secs = [], []
    for n in meshes:
        case, an, s = _measure("nonlocal-fluidization.yaml", [f"gap.elements={n}"])
        vals.append(an["decay_length"]["length"])
        secs.append(s)
    m = case.material
    nd = ag.nonlocal_decay(
        case.drive.value, m.K, dict(m.density.lambda1.table)[1.0], m.meso.D, m.meso.r_m
    )
    lines += _rows("S2 T_m decay length", case.gap.L, meshes, vals, nd.ell_T, secs)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
