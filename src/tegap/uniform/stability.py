"""Where homogeneous flow is mechanically unstable, so the uniform core's answer is one a gap does not
keep (MODEL.md S1, S7; QA 13a).

The ODE core computes homogeneous shear by construction. Where the flow curve falls, dσ/dγ̇ < 0 (a
negative differential viscosity), a fluctuation of the local rate grows: a gap splits into bands and
its wall stress differs from the homogeneous one (QA 13a: a Herschel–Bulkley material held at
γ̇ = 0.05, where dσ/dγ̇ = −8.05, ends 48 % below the uniform core's σ = 3.58126 on the gap solver; a
co-rotational quartic material under a rate ramp yields at t = 28.1 in a gap and 46.3 on the core).
S7's gap = ODE equality holds on stable branches only. Two signs are reported, neither changes the run:

- `decreasing_branch_notes`: a rate the drive holds at which the steady flow curve falls (a note of
  `tegap check` and of the run's summary `notes`);
- `SofteningWatch`: along a rate-controlled run without oscillation, output frames where |γ̇| rose
  while σ (signed with γ̇) fell — the path's own dσ/dγ̇ < 0, as past the stress peak of a slow ramp
  (summary `homogeneous_unstable`, with a warning). A hold after a start-up overshoot does not count:
  the rate does not rise there; nor does a pair of frames across a drive breakpoint (a rate jump).
"""

from __future__ import annotations

import math

import numpy as np

from tegap.drive import DriveSignal
from tegap.model.material import MaterialModel, uniform_density_material
from tegap.uniform.steady import steady_state
from tegap.uniform.system import UniformSystem

SLOPE_STEP = 1e-4  # relative rate step of the flow curve's central difference
SLOPE_ROUNDOFF = 1e-9  # a stress difference below this fraction of σ is round-off, not a slope


def steady_stress(mm: MaterialModel, gamma_dot: float) -> float:
    """σ = σ^e(ε^c) + ηγ̇ of the steady state at rate γ̇ (the flow curve, MODEL.md U2), from the
    same fixed point as `tegap.uniform.flow_curve`'s `method: steady`."""
    drive = DriveSignal("rate", ((0.0, math.inf, "hold", gamma_dot, gamma_dot),), None, gamma_dot)
    system = UniformSystem(mm, drive, False, E_scale=mm.K)
    y, _ = steady_state(system, float(gamma_dot))
    sig_e, _ = system.sigma_e(system.decode(0.0, y))
    return float(sig_e) + system.eta * float(gamma_dot)


def flow_curve_slope(mm: MaterialModel, gamma_dot: float) -> float | None:
    """dσ/dγ̇ of the steady flow curve at γ̇ > 0 by a central difference (relative step SLOPE_STEP);
    0 where the two stresses differ by round-off only, None where a steady state is not finite."""
    lo, hi = gamma_dot * (1.0 - SLOPE_STEP), gamma_dot * (1.0 + SLOPE_STEP)
    try:
        s_lo, s_hi = steady_stress(mm, lo), steady_stress(mm, hi)
    except ArithmeticError:  # a rate whose θ = (fγ̇)² underflows (γ̇ = 3e-223: 1/τ = 0)
        return None
    if not (math.isfinite(s_lo) and math.isfinite(s_hi)):
        return None
    if abs(s_hi - s_lo) <= SLOPE_ROUNDOFF * max(abs(s_lo), abs(s_hi)):
        return 0.0
    return (s_hi - s_lo) / (hi - lo)


def held_rates(drive) -> list[float]:
    """The shear rates a rate-controlled drive holds: its constant value, or its protocol's holds."""
    if drive.control != "rate" or drive.oscillation is not None:
        return []
    if drive.protocol is None:
        return [float(drive.value)] if drive.value is not None else []
    return [float(seg.value) for seg in drive.protocol if seg.value is not None]


def decreasing_branch_notes(case) -> list[str]:
    """Notes for the held rates of a uniform run at which the steady flow curve falls."""
    rates = sorted({abs(r) for r in held_rates(case.drive) if r != 0.0})
    if not rates:
        return []
    with np.errstate(all="ignore"):
        mm = MaterialModel(uniform_density_material(case.material))
        slopes = [(gd, flow_curve_slope(mm, gd)) for gd in rates]
    falling = [(gd, sl) for gd, sl in slopes if sl is not None and sl < 0.0]
    if not falling:
        return []
    where = ", ".join(f"γ̇ = {gd:.4g} (dσ/dγ̇ = {sl:.3g})" for gd, sl in falling)
    return [
        f"the steady flow curve falls at the held rate {where}: homogeneous flow there is "
        "mechanically unstable, and the uniform core computes a state a gap does not keep — a gap "
        "shear-bands (MODEL.md S1) and its stress differs, so solver: gap need not agree with this run "
        "(S7 holds on stable branches)"
    ]


class SofteningWatch:
    """Watches a rate-controlled run's frames for |γ̇| rising while σ·sign(γ̇) falls (module docstring).

    `see(t, gamma_dot, sigma)` per output frame; `report()` the first such stretch, or None. A fall
    counts beyond `tol`·max|σ| so far (tol = max(10·rtol, SLOPE_ROUNDOFF)), a rise beyond rtol·|γ̇|."""

    def __init__(self, case) -> None:
        d = case.drive
        self.active = d.control == "rate" and d.oscillation is None
        self.rtol = float(case.time.rtol)
        self.tol = max(10.0 * self.rtol, SLOPE_ROUNDOFF)
        self._last: tuple[float, float, float] | None = None
        self._top = 0.0
        self.found: dict | None = None
        self._open = False  # the found stretch still runs

    def restart(self) -> None:
        """Forget the last frame at a drive breakpoint: across a rate jump the stress may have
        fallen at the held rate before it (a start-up overshoot decaying) while the next frame
        shows the new rate (QA 13b: a step 2 → 2.5 on an output frame during the overshoot decay
        of a flat flow curve was flagged)."""
        self._last = None
        self._open = False

    def see(self, t: float, gamma_dot: float, sigma: float) -> None:
        if not self.active:
            return
        self._top = max(self._top, abs(sigma))
        now = (float(t), float(gamma_dot), float(sigma))
        last, self._last = self._last, now
        if last is None:
            return
        t0, g0, s0 = last
        same_sign = g0 * gamma_dot > 0.0
        rises = abs(gamma_dot) - abs(g0) > self.rtol * abs(gamma_dot)
        sgn = math.copysign(1.0, gamma_dot)
        falls = sgn * (sigma - s0) < -self.tol * self._top
        if not (same_sign and rises and falls):
            self._open = False
            return
        if self.found is None:
            self.found = {"t_from": t0, "gamma_dot_from": g0, "sigma_from": s0}
            self._open = True
        if self._open:
            self.found.update({"t_to": now[0], "gamma_dot_to": now[1], "sigma_to": now[2]})

    def report(self) -> dict | None:
        """{"t_from", "gamma_dot_from", "sigma_from", "t_to", "gamma_dot_to", "sigma_to", "warning"}
        from the frame where the first fall began to the last frame of that unbroken fall, or None."""
        if self.found is None:
            return None
        f = dict(self.found)
        f["warning"] = (
            f"σ fell from {f['sigma_from']:.6g} at t = {f['t_from']:.6g} (γ̇ = "
            f"{f['gamma_dot_from']:.4g}) while the rate rose (to γ̇ = {f['gamma_dot_to']:.4g} at "
            f"t = {f['t_to']:.6g}): dσ/dγ̇ < 0 along the path, where homogeneous flow is "
            "mechanically unstable; a gap (solver: gap) may localise there and depart from this "
            "homogeneous answer (S7 holds on stable branches)"
        )
        return f
