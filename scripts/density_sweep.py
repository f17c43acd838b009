"""V-sweep of a mobile structure density ρ₂ (issue 8; MODEL.md §2.6, paper Sec. "Shear Band").

Runs `cases/gap/density-band.yaml` (double-well w₀, K(ρ₂): demixing) and a convex-w₀ variant (quadratic
w₀, K(ρ₂) and λ(ρ₂): the contrast comes from the shear coupling alone, the paper's scenario of
Eq. (26a)/(EQ37)) for a list of wall velocities V, to a stationary state, and reports per V:
band width d (half maximum of γ̇), the density interface position d_ρ (where ρ₂ crosses the mean of
its wall values), the selected stress σ, the band rate γ̇_F, the coexisting densities ρ₂^F (moving
wall) and ρ₂^S (resting wall), the spread of μ₂ (stationarity, Eq. (26a)) and the mass drift.

Usage: .venv/bin/python scripts/density_sweep.py [--quick] [--out docs/figures]
Writes density_sweep.csv, density_band_profiles.png and density_sweep.png to --out.
The solver is called in a loop in memory (`tegap.gap.solve.run_problem` with a `Recorder`): the same
path as `run_case`, without writing run folders.
"""

from __future__ import annotations

import argparse
import csv
import logging
from pathlib import Path

import numpy as np

from tegap.config import load_case
from tegap.gap.problem import build_problem
from tegap.gap.solve import run_problem
from tegap.results import Recorder

log = logging.getLogger("density_sweep")
ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "cases" / "gap" / "density-band.yaml"

FAMILIES = {
    "double_well": [],
    "convex": [
        # the whole w0 mapping: the double well's b, rho_a, rho_b would be refused under 'quadratic'
        "material.density.w0={type: quadratic, a: 0.05, rho_bar: 1.0}",
        "material.density.profile.left=1.0",
        "material.density.profile.right=1.0",
        "material.density.lambda1.law=linear",
        "material.density.lambda1.slope=-0.5",
    ],
}
STATIONARY = 1e-4  # relative σ change over the last output interval that counts as stationary
V_LIST = (1.0, 2.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0)


def run(family: str, V: float, t_end: float) -> tuple[dict, list]:
    """One stationary run; returns (measurements, frames)."""
    over = FAMILIES[family] + [
        f"drive.value={V}",
        f"time.t_end={t_end}",
        "output.times.count=21",
        "output.vtu=false",
    ]
    case = load_case(CASE, over)
    P = build_problem(case)
    rec = Recorder()
    final, _ = run_problem(P, rec)
    return measure(P, rec.frames, final, V), rec.frames


def measure(P, frames, final, V: float) -> dict:
    f = frames[-1]
    y = f.y_nodes
    rho = f.point_data["rho2"]
    gd = f.point_data["gamma_dot"]
    rho_S, rho_F = float(rho[0]), float(rho[-1])
    mid = 0.5 * (rho_S + rho_F)
    s = np.sign(rho - mid)
    cross = np.nonzero(s[:-1] != s[1:])[0]
    if len(cross):
        i = cross[-1]
        y_c = y[i] + (mid - rho[i]) * (y[i + 1] - y[i]) / (rho[i + 1] - rho[i])
        d_rho = float(P.L - y_c)
    else:
        d_rho = float("nan")
    m = np.array([fr.scalars["mass_rho2"] for fr in frames])
    sig = [fr.scalars["wall_stress"] for fr in frames]
    return {
        "V": V,
        "d": f.scalars["band_width"],
        "d_rho": d_rho,
        "sigma": f.scalars["wall_stress"],
        "sigma_change_last": abs(sig[-1] - sig[-2]) / abs(sig[-1]),
        "gamma_dot_F": float(gd[-1]),
        "rho_F": rho_F,
        "rho_S": rho_S,
        "mu2_spread": float(np.ptp(f.cell_data["mu2"])),
        "mass_drift": float(np.max(np.abs(m - m[0])) / m[0]),
        "energy_residual": float(final.energy["residual"]),
        "L": P.L,
    }


def plot(rows: list[dict], profiles: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fr0, fr = profiles["frames"][0], profiles["frames"][-1]
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    y = fr.y_nodes
    ax[0].plot(y, fr0.point_data["rho2"], "k--", lw=1, label="t = 0")
    ax[0].plot(y, fr.point_data["rho2"], "C0", label=f"t = {fr.t:g}")
    ax[0].set_ylabel("ρ₂")
    ax[1].plot(y, fr.point_data["T_m"], "C3")
    ax[1].set_ylabel("T_m")
    ax[2].plot(y, fr.point_data["gamma_dot"], "C2")
    ax[2].set_ylabel("γ̇")
    for a in ax:
        a.set_xlabel("y")
    ax[0].legend(fontsize=8)
    fig.suptitle(f"density-band.yaml, V = {profiles['V']:g}: stationary profiles")
    fig.savefig(out / "density_band_profiles.png", dpi=130)
    plt.close(fig)

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
    for k, fam in enumerate(FAMILIES):
        allr = [x for x in rows if x["family"] == fam]
        L = allr[0]["L"]
        bad = [x for x in allr if x["sigma_change_last"] > STATIONARY]
        r = [x for x in allr if x["sigma_change_last"] <= STATIONARY]
        V = np.array([x["V"] for x in r])
        c = f"C{k}"
        if bad:
            ax[0].plot(
                [x["V"] for x in bad],
                [x["d"] / L for x in bad],
                "x",
                color=c,
                label=f"{fam}: not stationary",
            )
        ax[0].plot(V, [x["d"] / L for x in r], "o-", color=c, label=f"{fam}: band (½ max γ̇)")
        ax[0].plot(
            V, [x["d_rho"] / L for x in r], "s--", color=c, mfc="none", label=f"{fam}: ρ₂ interface"
        )
        ax[1].plot([x["d"] / L for x in r], [x["sigma"] for x in r], "o-", color=c, label=fam)
        ax[2].plot(V, [x["rho_F"] for x in r], "v-", color=c, label=f"{fam}: ρ₂^F")
        ax[2].plot(V, [x["rho_S"] for x in r], "^--", color=c, label=f"{fam}: ρ₂^S")
    Vs = np.array(V_LIST)
    ax[0].plot(
        Vs, np.minimum(Vs / (2 * 0.6401) / L, 1), "k:", lw=1, label="S1 homogeneous d = V/2γ̇_F"
    )
    ax[0].set_xlabel("V")
    ax[0].set_ylabel("d / L")
    ax[0].set_xscale("log")
    ax[1].set_xlabel("d / L")
    ax[1].set_ylabel("σ (wall)")
    ax[2].set_xlabel("V")
    ax[2].set_ylabel("coexisting ρ₂")
    ax[2].set_xscale("log")
    for a in ax:
        a.legend(fontsize=7)
    fig.savefig(out / "density_sweep.png", dpi=130)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    ap.add_argument("--t-end", type=float, default=3000.0)
    ap.add_argument("--quick", action="store_true", help="4 velocities, t_end 800")
    ap.add_argument(
        "--replot", action="store_true", help="figures from an existing density_sweep.csv"
    )
    args = ap.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    logging.getLogger("tegap").setLevel(logging.WARNING)
    logging.getLogger("skfem").setLevel(logging.WARNING)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    vs = (2.0, 8.0, 16.0, 32.0) if args.quick else V_LIST
    t_end = 800.0 if args.quick else args.t_end
    rows, profiles = [], {}
    if args.replot:
        with open(out / "density_sweep.csv") as fh:
            rows = [
                {k: (v if k == "family" else float(v)) for k, v in r.items()}
                for r in csv.DictReader(fh)
            ]
        _, frames = run("double_well", 8.0, t_end)
        plot(rows, {"V": 8.0, "frames": frames}, out)
        return
    for fam in FAMILIES:
        for V in vs:
            m, frames = run(fam, V, t_end)
            m["family"] = fam
            rows.append(m)
            if fam == "double_well" and V == 8.0:
                profiles = {"V": V, "frames": frames}
            log.info(
                "%-11s V=%5.1f d=%6.3f d_rho=%6.3f sigma=%.5f gdF=%.4f rhoF=%.4f rhoS=%.4f "
                "mu_spread=%.1e dsig=%.1e mass=%.1e",
                fam,
                V,
                m["d"],
                m["d_rho"],
                m["sigma"],
                m["gamma_dot_F"],
                m["rho_F"],
                m["rho_S"],
                m["mu2_spread"],
                m["sigma_change_last"],
                m["mass_drift"],
            )
    with open(out / "density_sweep.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    if profiles:
        plot(rows, profiles, out)


if __name__ == "__main__":
    main()
