"""Paper-style figures of the uniform experiments that need more than one run or a derived axis.

* `sweep_histories` — every point's history on one axes (the paper's figures with several curves:
  Fig. 2 both jumps, Fig. 4 over- and undershoot, Fig. 5 both final stresses): ε^e(t) under rate control,
  |γ̇|(t) on log–log axes under stress control; labelled by the swept values.
* `sweep_moduli` — G′, G″ vs strain amplitude from a sweep of the oscillation amplitude, beside Eq. (60)
  with ḡ read as the rms strain (MODEL.md §6), on the paper's axis log₁₀(γ[%]) = log₁₀(100ḡ/2π).
* `hysteresis` — Fig. 3 right: ε^e against the total strain γ = ∫γ̇ dt of a protocol with rate inversions
  (the paper's "time backwards" construction is exactly γ decreasing while γ̇ < 0).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tegap.io.history import read_history
from tegap.plots.common import get, label, new_figure, save, title
from tegap.plots.stress_refs import stress_references

log = logging.getLogger(__name__)


def _point_dirs(sweep_dir: Path, rows: Sequence[Mapping[str, str]]) -> list[tuple[dict, Path]]:
    out = []
    for r in rows:
        if r.get("status", "ok") != "ok":
            continue
        d = sweep_dir / r.get("folder", "")
        if (d / "history.csv").exists() and (d / "case.yaml").exists():
            out.append((dict(r), d))
    return out


def _case(d: Path) -> dict:
    return yaml.safe_load((d / "case.yaml").read_text(encoding="utf-8")) or {}


def _reference_shared(
    sweep_dir: Path, points: Sequence[tuple[dict, Path]], keys: Sequence[str], figure: str
) -> bool:
    """True when every point's case.yaml has the same value at each key path of `keys` (what a
    figure's reference curve is computed from); otherwise the curve drawn from the first point would
    be wrong for the others, and the figure is skipped with an info log naming the keys."""
    cases = [_case(d) for _, d in points]
    varied = [k for k in keys if any(get(c, k) != get(cases[0], k) for c in cases[1:])]
    if varied:
        log.info(
            "%s: no %s figure: its reference differs between the points (%s)",
            sweep_dir,
            figure,
            ", ".join(varied),
        )
    return not varied


def sweep_histories(
    sweep_dir: Path, params: Sequence[str], rows: Sequence[Mapping[str, str]]
) -> list[Path]:
    """One axes with the main history curve of every point (uniform sweeps only)."""
    points = _point_dirs(sweep_dir, rows)
    if not points:
        return []
    case0 = _case(points[0][1])
    if case0.get("gap") is not None or case0.get("flow_curve") is not None:
        return []
    stress = get(case0, "drive.control") == "stress"
    ycol = "gamma_dot" if stress else "eps_e"
    fig, axes = new_figure(1, 1, size=(7.0, 4.6))
    ax = axes[0, 0]
    shown_steady = False
    for r, d in points:
        h = read_history(d / "history.csv")
        if ycol not in h:
            continue
        t, y = h["t"], h[ycol]
        lab = ", ".join(f"{p} = {r.get(p)}" for p in params)
        if stress:
            m = (t > 0) & (np.abs(y) > 0)
            (curve,) = ax.loglog(t[m], np.abs(y[m]), lw=1.6, label=lab)
            steady = [gd for kind, gd, _ in stress_references(_case(d)) if kind == "steady"]
            if steady:
                ax.axhline(steady[0], color=curve.get_color(), ls="--", lw=0.9)
                shown_steady = True
        else:
            ax.plot(t, y, lw=1.6, label=lab)
    if shown_steady:
        ax.plot([], [], "k--", lw=0.9, label="steady state of each Σ (flow curve)")
    ax.set_xlabel(label("t"))
    ax.set_ylabel("|γ̇| (1/time)" if stress else label("eps_e"))
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title(case0, sweep_dir.name, "All points"), fontsize=10)
    return [save(fig, sweep_dir / "figures" / "sweep_histories.png")]


# what the reference curves of each figure are computed from
_MODULI_KEYS = ("material.K", "material.eta", "material.relaxation", "drive.oscillation.omega")
_BAND_KEYS = ("gap.L", "material.K", "material.eta", "material.relaxation", "material.meso.f")


def _relax_prefactor(case: Mapping[str, Any]) -> float | None:
    r = get(case, "material.relaxation") or {}
    if r.get("law") == "power" and r.get("n") == 1.0:
        return r.get("lambda")
    return None


def sweep_moduli(
    sweep_dir: Path, params: Sequence[str], rows: Sequence[Mapping[str, str]]
) -> list[Path]:
    """G′, G″ of the time-domain runs vs amplitude, with Eq. (60) (only for 1/τ = λ₁T_m)."""
    from tegap.model.analytic_uniform import moduli_eq60

    key = "drive.oscillation.amplitude"
    points = _point_dirs(sweep_dir, rows)
    if key not in params or not points or "analysis.moduli.G1" not in points[0][0]:
        return []
    if not _reference_shared(sweep_dir, points, _MODULI_KEYS, "sweep_moduli"):
        return []
    case0 = _case(points[0][1])
    lam = _relax_prefactor(case0)
    omega = float(get(case0, "drive.oscillation.omega"))
    K, eta = float(get(case0, "material.K")), float(get(case0, "material.eta"))
    amp = np.array([float(r[key]) for r, _ in points])
    g1 = np.array([float(r["analysis.moduli.G1"]) for r, _ in points])
    g2 = np.array([float(r["analysis.moduli.G2"]) for r, _ in points])
    order = np.argsort(amp)
    amp, g1, g2 = amp[order], g1[order], g2[order]
    gbar = amp / (omega * math.sqrt(2.0))  # rms strain of γ = (A/ω) sin ωt
    x = np.log10(100.0 * gbar / (2.0 * math.pi))
    fig, axes = new_figure(1, 2, size=(11.0, 4.4))
    ax, axd = axes[0]
    ax.plot(x, g1, "o", color="C0", label="G′ time domain")
    ax.plot(x, g2, "s", color="C1", label="G″ time domain")
    dev = []
    if lam is not None:
        gg = np.geomspace(gbar.min() / 3, gbar.max() * 3, 200)
        e1, e2 = moduli_eq60(gg, K, lam, eta, omega)
        xx = np.log10(100.0 * gg / (2.0 * math.pi))
        ax.plot(xx, e1, "-", color="C0", label="G′ Eq. (60), ḡ = rms strain")
        ax.plot(xx, e2, "--", color="C1", label="G″ Eq. (60)")
        r1, r2 = moduli_eq60(gbar, K, lam, eta, omega)
        dev = [(g1 - r1) / r1, (g2 - r2) / r2]
        axd.semilogy(x, np.abs(dev[0]) + 1e-16, "o-", label="|ΔG′/G′|")
        axd.semilogy(x, np.abs(dev[1]) + 1e-16, "s-", label="|ΔG″/G″|")
        axd.set_ylabel("deviation of the time domain from Eq. (60)")
        axd.legend(fontsize=8)
    else:
        axd.set_visible(False)
    for a in (ax, axd):
        a.set_xlabel("log₁₀(γ[%]),  γ[%] = 100 ḡ / 2π")
        a.grid(alpha=0.3, which="both")
    ax.set_ylabel("G′, G″ (units of K)")
    ax.legend(fontsize=8)
    ax.set_title(title(case0, sweep_dir.name, "Moduli vs amplitude"), fontsize=10)
    return [save(fig, sweep_dir / "figures" / "sweep_moduli.png")]


def sweep_band(
    sweep_dir: Path, params: Sequence[str], rows: Sequence[Mapping[str, str]]
) -> list[Path]:
    """S1 / Fig. 7 from a wall-velocity sweep of a homogeneous hybrid gap with `analysis.band_width`:
    `plots.reference.plot_band_sweep` with σ*, γ̇_F and the flow curve of `analytic_gap`."""
    from tegap.plots.reference import plot_band_sweep

    points = _point_dirs(sweep_dir, rows)
    if params[:1] != ["drive.value"] or not points:
        return []
    case0 = _case(points[0][1])
    rel = get(case0, "material.relaxation") or {}
    if (
        case0.get("gap") is None
        or get(case0, "analysis.band_width") is None
        or rel.get("law") != "hybrid"
        or get(case0, "drive.control") != "rate"
        or (get(case0, "material.density") or {}).get("profile", {}).get("type", "uniform")
        != "uniform"
    ):
        return []
    if not _reference_shared(sweep_dir, points, _BAND_KEYS, "sweep_fig7"):
        return []

    def num(r: Mapping[str, str], k: str) -> float:
        try:
            return float(r.get(k, "nan"))
        except ValueError:
            return math.nan

    data = [
        {
            "V": num(r, "drive.value"),
            "d": num(r, "analysis.band_width.d"),
            "gamma_dot_band": num(r, "analysis.band_width.gamma_dot_max"),
            "sigma": num(r, "analysis.band_width.sigma"),
        }
        for r, _ in points
    ]
    out = plot_band_sweep(
        data,
        L=float(get(case0, "gap.L")),
        K=float(get(case0, "material.K")),
        eta=float(get(case0, "material.eta")),
        lambda1=float(rel["lambda1"]),
        T0=float(rel["T0"]),
        f=float(get(case0, "material.meso.f") or 1.0),
        out=sweep_dir / "figures" / "sweep_fig7.png",
    )
    return [out]


def sweep_figures(
    sweep_dir: Path, params: Sequence[str], rows: Sequence[Mapping[str, str]]
) -> list[Path]:
    files: list[Path] = []
    for fn in (sweep_histories, sweep_moduli, sweep_band):
        try:
            files += fn(sweep_dir, params, rows)
        except Exception as exc:  # an optional figure never fails the sweep
            log.warning("%s: %s not drawn: %s", sweep_dir, fn.__name__, exc)
    return files


def hysteresis(
    history: Mapping[str, np.ndarray], case: Mapping[str, Any] | None, name: str, fig_dir: Path
) -> list[Path]:
    """Fig. 3 right: ε^e vs total strain γ for a rate protocol whose rate changes sign."""
    gd = history.get("gamma_dot")
    if gd is None or "gamma" not in history or get(case, "drive.control") != "rate":
        return []
    if get(case, "drive.oscillation") is not None:
        return []  # a cycle, not inversions: the Lissajous figure shows it (QA 8b: 41 "legs")
    if not (np.any(gd > 0) and np.any(gd < 0)):
        return []
    t, gam, eps = history["t"], history["gamma"], history["eps_e"]
    fig, axes = new_figure(1, 2, size=(11.0, 4.2))
    a, b = axes[0]
    sign = np.sign(gd)
    edges = np.flatnonzero(np.diff(sign) != 0) + 1
    for i, (lo, hi) in enumerate(zip(np.r_[0, edges], np.r_[edges, len(t)], strict=True)):
        sl = slice(max(lo - 1, 0), hi)
        a.plot(t[sl], eps[sl], lw=1.6, ls=("-", "--", ":")[i % 3])
        b.plot(gam[sl], eps[sl], lw=1.6, ls=("-", "--", ":")[i % 3], label=f"leg {i + 1}")
    a.set_xlabel(label("t"))
    b.set_xlabel("total strain γ = ∫γ̇ dt (dimensionless)")
    for ax in (a, b):
        ax.set_ylabel(label("eps_e"))
        ax.grid(alpha=0.3)
    if len(edges) < 8:  # a legend of a long protocol would cover the panel
        b.legend(fontsize=8)
    fig.suptitle(title(case, name, "Rate inversions: ε^e vs t and vs total strain (hysteresis)"))
    return [save(fig, fig_dir / "hysteresis.png")]


def static_yield(
    history: Mapping[str, np.ndarray],
    case: Mapping[str, Any] | None,
    summary: Mapping[str, Any] | None,
    name: str,
    fig_dir: Path,
) -> list[Path]:
    """Tilted plane (Sec. "Static Yield-Stress"): σ and σ^e rising until the state leaves the yield circle
    of Eq. (18), with σ^Y = [K₁ − K₂ε_Y²]ε_Y, ε_Y = √(K₁/3K₂) (ε_d = 0), and the yield point marked."""
    ev = (summary or {}).get("static_yield")
    if not ev or get(case, "material.elasticity.law") != "quartic":
        return []
    K1 = float(get(case, "material.K"))
    K2 = float(get(case, "material.elasticity.K2"))
    eps_y = math.sqrt(K1 / (3.0 * K2))
    sig_y = (K1 - K2 * eps_y**2) * eps_y
    t = history["t"]
    fig, axes = new_figure(1, 2, size=(11.0, 4.2))
    a, b = axes[0]
    a.plot(t, history["sigma"], lw=1.6, label="σ (wall stress)")
    if "sigma_e" in history:
        a.plot(t, history["sigma_e"], "--", lw=1.4, label="σ^e")
    a.axhline(sig_y, color="C3", ls=":", label=f"σ^Y = {sig_y:.6g} (Eq. (18), (19))")
    a.plot(
        [ev["t"]],
        [ev.get("sigma_e", ev.get("sigma"))],
        "kx",
        ms=9,
        label=f"yield at t = {ev['t']:.4g}",
    )
    a.set_xlabel(label("t"))
    a.set_ylabel(label("sigma"))
    a.legend(fontsize=8)
    e = np.linspace(0, 1.2 * eps_y, 300)
    b.plot(e, (K1 - K2 * e**2) * e, color="0.5", label="σ^e(ε) of the quartic energy")
    b.plot(
        history["eps_e"], history.get("sigma_e", history["sigma"]), lw=1.8, label="path of the run"
    )
    b.axvline(eps_y, color="C3", ls=":", label=f"yield radius √(K₁/3K₂) = {eps_y:.6g}")
    b.set_xlabel(label("eps_e"))
    b.set_ylabel("σ^e (units of K)")
    b.legend(fontsize=8)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle(title(case, name, "Static yield on a tilted plane: stress rising until yield"))
    return [save(fig, fig_dir / "static_yield.png")]
