"""Run the full-size gap cases (cases/gap) and draw the README figures into docs/figures/.

    .venv/bin/python scripts/gap_figures.py [--out runs/gap-figures] [--workers 2]

Prints the measured-vs-analytic table (markdown) that docs/gap-cases.md quotes. Each full-size run takes
seconds to about a minute on one core; the two sweeps use `--workers` processes.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
from pathlib import Path

import numpy as np

from tegap import gap
from tegap.analysis import decay_length, lock_in, run_analysis
from tegap.config import load_case
from tegap.config.load import read_yaml
from tegap.model import analytic_gap as ag
from tegap.plots import reference
from tegap.results import Frame, Recorder
from tegap.sweep import run_sweep, sweep_points

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases" / "gap"
FIGS = ROOT / "docs" / "figures"


def _solve(name: str, overrides: tuple[str, ...] = ()) -> tuple[object, list[Frame], dict]:
    """Run one case (without its sweep) in memory: (case, frames, analysis)."""
    case = load_case(CASES / name, overrides=list(overrides))
    case = dataclasses.replace(case, sweep=None)
    rec = Recorder()
    gap.solve(case, rec)
    return case, rec.frames, run_analysis(case, rec.frames)


def _sweep(name: str, out: Path, workers: int) -> list[dict[str, str]]:
    path = CASES / name
    case = load_case(path)
    points = sweep_points(case, read_yaml(path), source=str(path))
    run_sweep(points, out / name.removesuffix(".yaml"), workers=workers, quiet=True, plots=True)
    with open(out / name.removesuffix(".yaml") / "sweep.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _f(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def shear_band(out: Path, workers: int, table: list[str]) -> None:
    """S1: the V sweep, Fig. 7."""
    rows = _sweep("shear-band-width.yaml", out, workers)
    m = load_case(CASES / "shear-band-width.yaml").material
    K, eta, lam, T0 = m.K, m.eta, m.relaxation.lambda1, m.relaxation.T0
    L = load_case(CASES / "shear-band-width.yaml").gap.L
    sig_star, gd_F = ag.equal_area_stress(K, eta, lam, T0)
    data = [
        {
            "V": _f(r["drive.value"]),
            "d": _f(r["analysis.band_width.d"]),
            "gamma_dot_band": _f(r["analysis.band_width.gamma_dot_max"]),
            "sigma": _f(r["analysis.band_width.sigma"]),
        }
        for r in rows
        if r["status"] == "ok"
    ]
    reference.plot_band_sweep(
        data, L=L, K=K, eta=eta, lambda1=lam, T0=T0, out=FIGS / "shear-band-width.png"
    )
    banded = [r for r in data if r["d"] < 0.99 * L]
    for r in data:
        V = r["V"]
        if r["d"] < 0.99 * L:
            table.append(
                f"| S1 | V = {V:g}: wall stress / d / band rate | {r['sigma']:.6f} / "
                f"{r['d']:.2f} / {r['gamma_dot_band']:.4f} | σ* = {sig_star:.6f} / "
                f"V/(2γ̇_F) = {V / (2 * gd_F):.2f} / γ̇_F = {gd_F:.4f} |"
            )
        else:
            sh = float(ag.hybrid_flow_curve(V / (2 * L), K, eta, lam, T0))
            table.append(
                f"| S1 | V = {V:g} (homogeneous): wall stress | {r['sigma']:.6f} | "
                f"σ(V/2L) = {sh:.6f} |"
            )
    fit = [r for r in banded if r["V"] >= 24]
    s = np.polyfit([r["V"] for r in fit], [r["d"] for r in fit], 1)
    vs = ", ".join(f"{r['V']:g}" for r in fit)
    table.append(f"| S1 | slope dd/dV (V = {vs}) | {s[0]:.4f} | 1/(2γ̇_F) = {1 / (2 * gd_F):.4f} |")


def nonlocal_fluidization(table: list[str]) -> None:
    """S2: decay of T_m and θ into the solid."""
    case, frames, an = _solve("nonlocal-fluidization.yaml")
    m = case.material
    sigma = case.drive.value
    lam_S = dict(m.density.lambda1.table)[1.0]
    lam_F = dict(m.density.lambda1.table)[0.0]
    nd = ag.nonlocal_decay(sigma, m.K, lam_S, m.meso.D, m.meso.r_m)
    fr = frames[-1]
    dl = an["decay_length"]
    th = decay_length(
        fr, field="theta", side="lower", window=tuple(dl["fit_window"]), interface=30.0
    )
    reference.plot_decay(
        fr.y_nodes,
        fr.point_data["T_m"],
        fr.point_data["theta"],
        interface=30.0,
        window=tuple(dl["fit_window"]),
        measured_length=dl["length"],
        sigma=sigma,
        K_S=m.K,
        lambda_S=lam_S,
        D=m.meso.D,
        r_m=m.meso.r_m,
        out=FIGS / "nonlocal-fluidization.png",
    )
    table.append(
        f"| S2 | T_m decay length (r = {nd.r:g}) | {dl['length']:.4f} (r² = {dl['r2']:.6f}) | "
        f"2ℓ_θ = {nd.ell_T:.4f} (paper ξ_m = {nd.xi_m:.4f}) |"
    )
    table.append(f"| S2 | θ decay length | {th['length']:.4f} | ℓ_θ = {nd.ell_theta:.4f} |")
    # Eq. (43): band rate from V, the band width d and ξ_m (our convention 2γ̇ = v/(d + ξ_m ε/ε^c))
    V = fr.scalars["wall_velocity"]
    d = case.gap.L - 30.0
    gd_43 = V / (2.0 * (d + nd.xi_m * nd.r))
    gd_band = (sigma - m.K / lam_F) / m.eta
    table.append(
        f"| S2 | band rate vs Eq. (43) (V = {V:.4f}) | {gd_band:.4f} (= (σ − K/λ_F)/η) | "
        f"Eq. (43): {gd_43:.4f} ({100 * (gd_43 / gd_band - 1):+.1f}%) |"
    )


def narrow_band(table: list[str]) -> None:
    """S3: selected stress of a band of width W."""
    case, frames, an = _solve("narrow-band.yaml")
    m = case.material
    p = m.density.profile
    lam = dict(m.density.lambda1.table)
    fr = frames[-1]
    sigma = fr.scalars["wall_stress"]
    W = p.y2 - p.y1
    args = (m.K, lam[0.0], m.K, lam[1.0], m.meso.D, m.meso.r_m)
    sig_c = ag.narrow_band_stress(W, *args)
    xi = ag.narrow_band_xi_hat(sig_c, m.K, lam[0.0], m.meso.D, m.meso.r_m)
    reference.plot_narrow_band(
        fr.y_nodes,
        fr.point_data["theta"],
        fr.point_data["gamma_dot"],
        y1=p.y1,
        y2=p.y2,
        sigma=sigma,
        K_F=m.K,
        lambda_F=lam[0.0],
        K_S=m.K,
        lambda_S=lam[1.0],
        D=m.meso.D,
        r_m=m.meso.r_m,
        out=FIGS / "narrow-band.png",
    )
    table.append(
        f"| S3 | selected stress, W = {W:g} | {sigma:.6f} | k tan(kW/2) = q: {sig_c:.6f} |"
    )
    table.append(
        f"| S3 | band width (half-max of γ̇) | {an['band_width']['d']:.3f} | W = {W:g} "
        f"(paper πξ̂_m = {xi['pi_xi_hat']:.3f}) |"
    )


def shear_wave(out: Path, workers: int, table: list[str]) -> None:
    """S4: envelope at one ω, decay length and phase speed over the ω sweep."""
    rows = _sweep("shear-wave.yaml", out, workers)
    case, frames, an = _solve("shear-wave.yaml", ("drive.oscillation.omega=2.0",))
    m = case.material
    tau = m.relaxation.tau
    y, A = lock_in(frames, 2.0, "v", case.analysis.wave.periods)
    data = []
    for r in rows:
        if r["status"] != "ok":
            continue
        om = _f(r["drive.oscillation.omega"])
        ex = ag.shear_wave(om, m.K, m.rho, tau, m.eta)
        dl, ps = _f(r["analysis.wave.decay_length"]), _f(r["analysis.wave.phase_speed"])
        data.append({"omega": om, "decay_length": dl, "phase_speed": ps})
        table.append(
            f"| S4 | ωτ = {om * tau:g}: decay length / phase speed | {dl:.4f} / {ps:.4f} | "
            f"1/Im q = {ex['decay_length']:.4f} / ω/Re q = {ex['phase_speed']:.4f} "
            f"(Eq. (62): {ex['decay_length_eq62']:.4f} / c = {ex['c']:.4f}) |"
        )
    reference.plot_wave(
        y,
        np.abs(A),
        data,
        omega=2.0,
        L=case.gap.L,
        K=m.K,
        rho=m.rho,
        tau=tau,
        eta=m.eta,
        out=FIGS / "shear-wave.png",
    )


def creep_banding(table: list[str]) -> None:
    """Viscosity bifurcation in space under stress control."""
    case, frames, an = _solve("creep-banding.yaml")
    m = case.material
    fr = frames[-1]
    y = np.asarray(fr.y_nodes)
    lam = 10.0 * (1.0 + y / case.gap.L)
    sc = m.K / lam
    sigma = case.drive.value
    reference.plot_creep_banding(
        y,
        fr.point_data["gamma_dot"],
        fr.point_data["T_m"],
        sc,
        sigma=sigma,
        eta=m.eta,
        out=FIGS / "creep-banding.png",
    )
    g = np.asarray(fr.point_data["gamma_dot"])
    for yy in (70.0, 90.0):
        j = int(np.argmin(np.abs(y - yy)))
        table.append(
            f"| creep | γ̇ at y = {yy:g} (flowing part) | {g[j]:.4f} | "
            f"(σ − K/λ(y))/η = {(sigma - sc[j]) / m.eta:.4f} |"
        )
    j = int(np.argmin(np.abs(y - 20.0)))
    table.append(
        f"| creep | γ̇ at y = 20 (resting part) / γ̇ at the wall | {g[j] / g[-1]:.2e} | → 0 |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=str(ROOT / "runs" / "gap-figures"))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    out = Path(args.out)
    FIGS.mkdir(parents=True, exist_ok=True)
    table = ["| case | quantity | measured | analytic |", "|---|---|---|---|"]
    shear_band(out, args.workers, table)
    nonlocal_fluidization(table)
    narrow_band(table)
    creep_banding(table)
    shear_wave(out, args.workers, table)
    print("\n".join(table))


if __name__ == "__main__":
    main()
