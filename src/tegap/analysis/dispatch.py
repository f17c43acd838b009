"""`run_analysis(case, frames)`: the `summary.json` `analysis` block (INTERFACE.md), never raising."""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from tegap.analysis._common import AnalysisError
from tegap.analysis.band import band_width
from tegap.analysis.decay import decay_length
from tegap.analysis.moduli import moduli_from_rate
from tegap.analysis.wave import lock_in, wave
from tegap.results import Frame

log = logging.getLogger(__name__)


# The keys INTERFACE.md gives each section: a measurement that fails keeps them, with null.
CONTRACT_KEYS: dict[str, tuple[str, ...]] = {
    "band_width": ("d", "gamma_dot_band", "sigma"),
    "decay_length": ("length", "field", "fit_window", "r2"),
    "wave": ("decay_length", "phase_speed"),
    "moduli": ("G1", "G2"),
}


def _guard(
    section: str, fn: Callable[[], dict[str, Any]], known: dict[str, Any] | None = None
) -> dict[str, Any]:
    """fn(), or — when the measurement is not defined — the section's INTERFACE.md keys with null
    (`known` fills what the case itself fixes, e.g. decay_length's field), a `reason` and the same
    text as `error` (its first key; QA 14a MED-1: a sweep of such runs had ragged columns)."""
    try:
        return fn()
    except Exception as exc:  # a degenerate profile must not fail the run
        msg = f"{type(exc).__name__}: {exc}"
        return (
            {k: None for k in CONTRACT_KEYS[section]}
            | (known or {})
            | {
                "reason": msg,
                "error": msg,
            }
        )


def unavailable(case: Any, reason: str) -> dict[str, Any]:
    """Every section `case.analysis` asks for, with its INTERFACE.md keys null and `reason` (a run
    that failed or recorded no frame: QA 14b, its summary had `analysis: {}`)."""
    spec = getattr(case, "analysis", None)
    out: dict[str, Any] = {}
    for section, keys in CONTRACT_KEYS.items():
        if getattr(spec, section, None) is not None:
            out[section] = {k: None for k in keys} | {"reason": reason}
    return out


def _omega(case: Any) -> float:
    osc = getattr(case.drive, "oscillation", None)
    if osc is None:
        raise AnalysisError("needs drive.oscillation (its omega)")
    return float(osc.omega)


def _eta(case: Any) -> float | None:
    """The viscosity η of the case's material (None when absent)."""
    eta = getattr(getattr(case, "material", None), "eta", None)
    return float(eta) if isinstance(eta, (int, float)) else None


def _rtol(case: Any) -> float:
    """The integrator's relative tolerance time.rtol (schema default 1e-8 when absent)."""
    rtol = getattr(getattr(case, "time", None), "rtol", None)
    return float(rtol) if isinstance(rtol, (int, float)) else 1e-8


def _config_interface(case: Any) -> float | None:
    """Interface of a frozen step/tanh density profile (its y0); None otherwise."""
    dens = getattr(case.material, "density", None)
    prof = getattr(dens, "profile", None) if dens is not None else None
    if prof is not None and prof.type in ("step", "tanh") and prof.y0 is not None:
        return float(prof.y0)
    return None


def _rate_stress(case: Any, frames: Sequence[Frame]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, mean shear rate γ̇ = V/(2L) or the uniform γ̇, stress) from the history rows."""
    t = np.array([fr.t for fr in frames], dtype=float)
    first = frames[0].scalars
    if "gamma_dot" in first and "sigma" in first:
        rate = np.array([fr.scalars["gamma_dot"] for fr in frames], dtype=float)
        stress = np.array([fr.scalars["sigma"] for fr in frames], dtype=float)
        return t, rate, stress
    if "wall_velocity" in first and "wall_stress" in first:
        if case.gap is not None:
            L = float(case.gap.L)
        elif frames[0].y_nodes is not None:
            L = float(frames[0].y_nodes[-1] - frames[0].y_nodes[0])
        else:
            L = 1.0  # solver: gap on a uniform-form case (ARCHITECTURE.md)
        rate = np.array([fr.scalars["wall_velocity"] for fr in frames], dtype=float) / (2.0 * L)
        stress = np.array([fr.scalars["wall_stress"] for fr in frames], dtype=float)
        return t, rate, stress
    raise AnalysisError("frames carry neither (gamma_dot, sigma) nor (wall_velocity, wall_stress)")


GAP_RATE_SPREAD = 0.10  # relative spread of the γ̇ oscillation amplitude across the gap


def _with_gap_homogeneity(
    res: dict[str, Any], frames: Sequence[Frame], omega: float, periods: float
) -> dict[str, Any]:
    """Add "gamma_dot_amplitude_spread" and a warning when the γ̇ oscillation is not homogeneous.

    On the gap the moduli use the mean rate V/(2L); that is the local rate only if the shear is
    homogeneous. The lock-in amplitude |γ̇̂(y)| at ω of the frames' nodal γ̇ gives the spread
    (max − min)/max across the gap; above GAP_RATE_SPREAD = 10 % G′, G″ are apparent moduli of the gap
    (inertia or banding), not the material's Eq. (50) values. Frames without nodal γ̇: unchanged."""
    if not frames or frames[-1].y_nodes is None or "gamma_dot" not in frames[-1].point_data:
        return res
    try:
        _, A = lock_in(frames, omega, "gamma_dot", periods)
    except AnalysisError:
        return res
    amp = np.abs(A)
    top = float(np.max(amp))
    if not top > 0:
        return res
    spread = (top - float(np.min(amp))) / top
    out = {**res, "gamma_dot_amplitude_spread": spread}
    if spread > GAP_RATE_SPREAD:
        msg = (
            f"the shear is not homogeneous across the gap: the γ̇ oscillation amplitude ranges "
            f"{float(np.min(amp)):.3g}–{top:.3g} ({100 * spread:.3g} % > {100 * GAP_RATE_SPREAD:g} %), "
            "so the strain from V/(2L) is not the local strain: G′, G″ are apparent moduli of the gap"
        )
        out["warning"] = f"{res['warning']}; {msg}" if "warning" in res else msg
    return out


def run_analysis(case: Any, frames: Sequence[Frame]) -> dict[str, Any]:
    """Measure what `case.analysis` asks for (sections that are None are skipped).

    band_width, decay_length: on the last frame. wave: lock-in over the last `periods` periods at
    ω = case.drive.oscillation.omega. moduli: G′, G″ from the rate (uniform γ̇, or V/(2L) in a gap) and
    the stress (σ or the wall stress), `moduli_from_rate`. A measurement that is not defined returns
    {"error": "..."} under its key instead of raising.
    """
    spec = case.analysis
    out: dict[str, Any] = {}
    last = frames[-1] if frames else None

    def need_last() -> Frame:
        if last is None:
            raise AnalysisError("no frames recorded")
        return last

    if spec.band_width is not None:
        bw = spec.band_width
        out["band_width"] = _guard(
            "band_width",
            lambda: band_width(
                need_last(),
                threshold=bw.threshold,
                eta=_eta(case),
                rtol=_rtol(case),
                control=case.drive.control if case is not None else None,
            ),
        )
    if spec.decay_length is not None:
        dl = spec.decay_length
        iface = dl.interface if dl.interface is not None else _config_interface(case)
        out["decay_length"] = _guard(
            "decay_length",
            lambda: decay_length(
                need_last(), field=dl.field, side=dl.side, window=dl.window, interface=iface
            ),
            {"field": dl.field, "fit_window": list(dl.window) if dl.window is not None else None},
        )
    if spec.wave is not None:
        wv = spec.wave
        out["wave"] = _guard(
            "wave",
            lambda: wave(
                frames,
                _omega(case),
                field=wv.field,
                periods=wv.periods,
                window=wv.window,
                rtol=_rtol(case),
            ),
        )
    if spec.moduli is not None:
        md = spec.moduli

        def _mod() -> dict[str, Any]:
            need_last()
            t, rate, stress = _rate_stress(case, frames)
            res = moduli_from_rate(t, rate, stress, _omega(case), periods=md.periods)
            return _with_gap_homogeneity(res, frames, _omega(case), res["periods_used"])

        out["moduli"] = _guard("moduli", _mod)
    return out
