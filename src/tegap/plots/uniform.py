"""Figures of uniform (ODE core) runs: the paper-style curve chosen by what the case is, plus the
time histories of σ, γ̇, εₑ and T_m."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tegap.plots.common import (
    RATE,
    finite,
    get,
    label,
    new_figure,
    save,
    set_log_if_positive,
    spans_decades,
    title,
)
from tegap.plots.stress_refs import stress_references

log = logging.getLogger(__name__)


def case_kind(case: Mapping[str, Any] | None, summary: Mapping[str, Any] | None) -> str:
    """'flow_curve' | 'oscillation' | 'stress' (creep) | 'rate' (start-up / protocol)."""
    if get(summary, "solver") == "flow_curve" or get(case, "flow_curve") is not None:
        return "flow_curve"
    if get(case, "drive.oscillation") is not None:
        return "oscillation"
    if get(case, "drive.control") == "stress":
        return "stress"
    return "rate"


def _time_axis(ax, t: np.ndarray) -> None:
    tp = t[t > 0]
    if spans_decades(tp, 2.0):
        ax.set_xscale("log")


def plot_histories(
    h: Mapping[str, np.ndarray], case: Mapping[str, Any] | None, name: str, out: Path
) -> Path:
    """2×2 panels: σ, γ̇, εₑ, T_m against t (γ̇ on a log axis under stress control)."""
    t = h["t"]
    fig, axes = new_figure(2, 2)
    stress = get(case, "drive.control") == "stress"
    for ax, col in zip(axes.ravel(), ("sigma", "gamma_dot", "eps_e", "T_m")):
        if col not in h:
            ax.set_visible(False)
            continue
        m = finite(t, h[col])
        ax.plot(t[m], h[col][m], lw=1.5)
        if col == "eps_e" and "eps_d" in h and np.any(h["eps_d"][finite(h["eps_d"])] != 0):
            ax.plot(t[m], h["eps_d"][m], lw=1.2, ls="--", label="εd")
            ax.legend()
        ax.set_xlabel(label("t"))
        ax.set_ylabel(label(col))
        ax.grid(alpha=0.3)
        if t.size and t.min() >= 0 and np.any(t > 0):
            _time_axis(ax, t)
        if col == "gamma_dot" and stress:
            set_log_if_positive(ax, "y", h[col][m])
    fig.suptitle(title(case, name, "Time histories"))
    return save(fig, out)


def plot_main_curve(
    h: Mapping[str, np.ndarray],
    case: Mapping[str, Any] | None,
    summary: Mapping[str, Any] | None,
    name: str,
    out: Path,
) -> Path:
    """The figure a reader of the paper expects for this kind of case."""
    kind = case_kind(case, summary)
    if kind == "flow_curve":
        return plot_flow_curve(h, case, name, out)
    if kind == "oscillation":
        return plot_lissajous(h, case, summary, name, out)
    t = h["t"]
    fig, axes = new_figure(1, 1, size=(6.5, 4.6))
    ax = axes[0, 0]
    if kind == "stress":
        col, what = "gamma_dot", "Shear rate under stress control"
        m = finite(t, h[col]) & (t > 0)
        g = h[col][m]
        set_log_if_positive(ax, "x", t[m])
        if np.any(g > 0) and np.any(g < 0):  # a reversal (a stress jump down): keep the sign
            ax.plot(t[m], g, lw=1.8)
            ax.set_yscale("symlog", linthresh=1e-3 * float(np.max(np.abs(g))))
            ax.axhline(0.0, color="k", lw=0.6)
            ax.set_ylabel(f"shear rate γ̇ {RATE} (symlog)")
        else:
            ax.plot(t[m], np.abs(g), lw=1.8)
            set_log_if_positive(ax, "y", np.abs(g))
            ax.set_ylabel(f"shear rate |γ̇| {RATE}")
        _reference_rates(ax, case, signed=ax.get_yscale() == "symlog")
    else:
        col, what = "sigma", "Stress response"
        m = finite(t, h[col])
        ax.plot(t[m], h[col][m], lw=1.8, label="σ")
        if "sigma_e" in h:
            ax.plot(t[m], h["sigma_e"][m], lw=1.2, ls="--", label="σᵉ (elastic part)")
            ax.legend()
        if m.any():
            i = int(np.argmax(h[col][m]))
            ax.annotate(
                f"peak σ = {h[col][m][i]:.4g} at t = {t[m][i]:.4g}",
                (t[m][i], h[col][m][i]),
                xytext=(0.45, 0.15),
                textcoords="axes fraction",
                arrowprops={"arrowstyle": "->", "lw": 0.8},
            )
        _time_axis(ax, t)
        ax.set_ylabel(label(col))
    ax.set_xlabel(label("t"))
    ax.grid(alpha=0.3, which="both")
    ax.set_title(title(case, name, what))
    return save(fig, out)


_REF_STYLES = {
    "steady": {"color": "k", "ls": "--"},
    "before": {"color": "C2", "ls": ":"},
    "after": {"color": "C1", "ls": ":"},
    "fast": {"color": "C3", "ls": "-."},
}


def _reference_rates(ax, case: Mapping[str, Any] | None, signed: bool) -> None:
    """Lines at the rates `tegap.plots.stress_refs` derives from the material (the steady state,
    and for a jump from a critical start γ̇ᵢ, the rate right after it and Eq. (39)'s γ̇₂)."""
    lines = stress_references(case)
    for kind, gd, text in lines:
        y = gd if signed else abs(gd)
        if ax.get_yscale() == "log" and not y > 0:
            continue
        ax.axhline(y, lw=1.0, label=text, **_REF_STYLES[kind])
    if lines:
        ax.legend(fontsize=8)


def _plateau(case: Mapping[str, Any] | None, h: Mapping[str, np.ndarray]) -> tuple[float, str]:
    """Kεᶜ and how it was obtained (closed form when the law gives one, else from the data)."""
    K = float(get(case, "material.K", 1.0))
    law = get(case, "material.relaxation.law")
    corot = bool(get(case, "material.corotational", False))
    if corot and law == "constant":
        return K / 4.0, "Kεᶜ, εᶜ = 1/4"
    if not corot and law in ("hybrid", "herschel_bulkley"):
        lam, f = get(case, "material.relaxation.lambda1"), get(case, "material.meso.f", 1.0)
        if lam:
            return K / (float(f) * float(lam)), "Kεᶜ, εᶜ = 1/(fλ₁)"
    if "eps_e" in h and h["eps_e"].size:
        e = np.abs(h["eps_e"][finite(h["eps_e"])])
        if e.size:
            gd = np.abs(h["gamma_dot"][finite(h["eps_e"])])
            ec = float(e.max() if corot else e[np.argmax(gd)])
            return K * ec, f"Kεᶜ, εᶜ ≈ {ec:.3g} (data)"
    return float("nan"), ""


def plot_flow_curve(
    h: Mapping[str, np.ndarray], case: Mapping[str, Any] | None, name: str, out: Path
) -> Path:
    """log–log σ vs γ̇ with the Newtonian asymptotes ηγ̇ (and (Kτ+η)γ̇ for a constant τ) and Kεᶜ."""
    gd, sig = np.abs(h["gamma_dot"]), np.abs(h["sigma"])
    m = finite(gd, sig) & (gd > 0) & (sig > 0)
    order = np.argsort(gd[m])
    gd, sig = gd[m][order], sig[m][order]
    fig, axes = new_figure(1, 1, size=(6.5, 4.8))
    ax = axes[0, 0]
    ax.plot(gd, sig, "o-", ms=3.5, lw=1.5, label="σ(γ̇), steady states")
    if gd.size:
        g = np.geomspace(gd.min(), gd.max(), 200)
        eta = float(get(case, "material.eta", 0.0))
        K = float(get(case, "material.K", 1.0))
        if eta > 0:
            ax.plot(g, eta * g, "k--", lw=1.0, label=f"ηγ̇ (η = {eta:g})")
        tau = get(case, "material.relaxation.tau")
        if get(case, "material.relaxation.law") == "constant" and tau:
            eta0 = K * float(tau) + eta
            ax.plot(g, eta0 * g, "k:", lw=1.0, label=f"(Kτ + η)γ̇ = {eta0:.3g}γ̇")
        elif gd.size >= 2 and gd[1] > gd[0]:
            slope = np.log(sig[1] / sig[0]) / np.log(gd[1] / gd[0])
            if abs(slope - 1.0) < 0.05:  # Newtonian at the lowest rates: η₀ from the data
                eta0 = sig[0] / gd[0]
                ax.plot(g, eta0 * g, "k:", lw=1.0, label=f"η₀γ̇, η₀ = {eta0:.3g} (lowest rate)")
        plateau, how = _plateau(case, h)
        if np.isfinite(plateau) and plateau > 0:
            ax.axhline(plateau, color="C3", ls="-.", lw=1.0, label=f"{how} = {plateau:.3g}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        lo, hi = sig.min(), sig.max()
        ax.set_ylim(lo / 3.0, hi * 3.0)
    ax.set_xlabel(label("gamma_dot"))
    ax.set_ylabel(label("sigma"))
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title(case, name, "Flow curve"))
    return save(fig, out)


def _strain(t: np.ndarray, gd: np.ndarray) -> np.ndarray:
    """γ(t) = ∫₀ᵗ γ̇ dt (trapezoid on the output times)."""
    if t.size < 2:
        return np.zeros_like(t)
    inc = 0.5 * (gd[1:] + gd[:-1]) * np.diff(t)
    return np.concatenate([[0.0], np.cumsum(inc)])


def plot_lissajous(
    h: Mapping[str, np.ndarray],
    case: Mapping[str, Any] | None,
    summary: Mapping[str, Any] | None,
    name: str,
    out: Path,
) -> Path:
    """Elastic (σ vs γ) and viscous (σ vs γ̇) Lissajous curves over the last periods; G′, G″ noted."""
    t, gd, sig = h["t"], h["gamma_dot"], h["sigma"]
    m = finite(t, gd, sig)
    t, gd, sig = t[m], gd[m], sig[m]
    omega = float(get(case, "drive.oscillation.omega", 0.0) or 0.0)
    periods = float(get(case, "analysis.moduli.periods", 2.0) or 2.0)
    gamma = _strain(t, gd)
    if omega > 0 and t.size:
        last = t >= t.max() - periods * 2 * np.pi / omega
        if last.sum() >= 4:
            t, gd, sig, gamma = t[last], gd[last], sig[last], gamma[last]
    if gamma.size:
        gamma = gamma - 0.5 * (gamma.max() + gamma.min())
    fig, axes = new_figure(1, 2, size=(11.0, 4.6))
    sc = axes[0, 0].scatter(gamma, sig, c=t, s=6, cmap="viridis")
    axes[0, 0].plot(gamma, sig, lw=0.6, color="0.5")
    axes[0, 0].set_xlabel(label("strain"))
    axes[0, 0].set_ylabel(label("sigma"))
    axes[0, 0].set_title("elastic Lissajous σ(γ)")
    axes[0, 1].scatter(gd, sig, c=t, s=6, cmap="viridis")
    axes[0, 1].plot(gd, sig, lw=0.6, color="0.5")
    axes[0, 1].set_xlabel(label("gamma_dot"))
    axes[0, 1].set_ylabel(label("sigma"))
    axes[0, 1].set_title("viscous Lissajous σ(γ̇)")
    fig.colorbar(sc, ax=axes[0, 1], label=label("t"))
    G1, G2 = get(summary, "analysis.moduli.G1"), get(summary, "analysis.moduli.G2")
    if G1 is not None or G2 is not None:
        text = "\n".join(
            s
            for s in (
                f"G′ = {G1:.4g}" if G1 is not None else "",
                f"G″ = {G2:.4g}" if G2 is not None else "",
            )
            if s
        )
        axes[0, 0].text(
            0.03,
            0.97,
            text,
            transform=axes[0, 0].transAxes,
            va="top",
            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8},
        )
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    fig.suptitle(title(case, name, "Oscillatory shear"))
    return save(fig, out)


def plot_uniform(
    h: Mapping[str, np.ndarray],
    case: Mapping[str, Any] | None,
    summary: Mapping[str, Any] | None,
    name: str,
    fig_dir: Path,
) -> list[Path]:
    """All uniform-run figures into `fig_dir`."""
    kind = case_kind(case, summary)
    files = [plot_main_curve(h, case, summary, name, fig_dir / f"{kind}.png")]
    if kind != "flow_curve" and h["t"].size:
        files.append(plot_histories(h, case, name, fig_dir / "histories.png"))
    return files
