"""The watch on θ = T_m² over a gap run: its lowest value at every step, the rule that fails a run
where θ < 0 beyond round-off at an output time (MODEL.md §2.4: reported, not clipped), and the hints
the failure messages carry (`tegap.gap.stepper` owns one and feeds it every accepted step)."""

from __future__ import annotations

import numpy as np

from tegap.errors import RunFailure
from tegap.gap.problem import GapProblem


class ThetaWatch:
    """θ's lowest value of the accepted steps (when and where), its largest, and the first step where
    it went below 0 beyond round-off; `check` fails a run at an output time."""

    def __init__(self, P: GapProblem, rtol: float, atol: float) -> None:
        self.P = P
        self.rtol = rtol
        self.atol = atol
        self.minimum = {"value": np.inf, "t": None, "index": None}  # over the accepted steps
        self.first_negative: dict | None = None  # the first step with θ beyond round-off < 0
        self.top = 0.0  # the largest θ of the accepted steps (`mass_hint`)

    def tol(self, th: np.ndarray) -> float:
        """θ below −tol is beyond round-off and the error test."""
        atol = self.P.case.time.atol_theta
        atol = self.atol if atol is None else atol
        return 10.0 * (atol + self.rtol * float(np.max(np.abs(th))))

    def see_step(self, t: float, y: np.ndarray) -> None:
        """Record one accepted step (output times only decide failure: `check`)."""
        lay = self.P.layout
        th = y[lay.theta]
        self.top = max(self.top, float(np.max(th)))
        i = int(np.argmin(th))
        if th[i] < self.minimum["value"]:
            self.minimum = {"value": float(th[i]), "t": float(t), "index": i}
        if self.first_negative is None and th[i] < -self.tol(th):
            pos = float(lay.pos[lay.theta[i]])
            self.first_negative = {"value": float(th[i]), "t": float(t), "y": pos}

    def check(self, t: float, y: np.ndarray, stats: dict) -> None:
        """Raise a located RunFailure (kind `theta_negative`) if θ < 0 beyond round-off at t."""
        lay = self.P.layout
        th = y[lay.theta]
        i = int(np.argmin(th))
        if th[i] < -self.tol(th):
            reason = f"meso-temperature θ = T_m² < 0 ({th[i]:.3g})" + self.first_negative_text(t)
            if "first below 0" not in reason:
                reason += self.mass_hint(float(th[i]))
            failure = RunFailure(
                reason,
                t=t,
                y=float(lay.pos[lay.theta[i]]),
                field="T_m",
                kind="theta_negative",
            )
            failure.stats = stats
            failure.extra = self.failure_extra()
            raise failure

    def failure_extra(self) -> dict:
        """What a failed summary.json adds: θ's lowest value over the steps so far (and the first
        step where it went below 0 beyond round-off)."""
        out = {"theta_min": self.report()}
        if self.first_negative is not None:
            out["theta_first_negative"] = dict(self.first_negative)
        return out

    def first_negative_text(self, t: float) -> str:
        """'; θ first below 0 … at the step t = …, y = …' when a step before t had θ < 0 beyond
        round-off (a run that then fails for another reason, e.g. IDA's step count, says so too)."""
        first = self.first_negative
        if first is None or not first["t"] < t:
            return ""
        return (
            f"; θ = T_m² first below 0 ({first['value']:.3g}) at the step t = {first['t']:.6g}, "
            f"y = {first['y']:.6g}"
        ) + self.mass_hint(min(first["value"], self.minimum["value"]))

    def mass_hint(self, dip: float) -> str:
        """With P1's consistent θ mass (`gap.theta_mass: auto` at a resolved healing length): the
        lumped one is an M-matrix and keeps θ ≥ 0 (QA 10b: two runs with θ < 0 next to a jump from
        θ = 0 at h = 0.34–0.36ℓ ran with it, one in 1.4 s instead of failing after 74 s). Not for a
        dip at round-off of the largest θ (QA 10c: −1.3e-11 in a localizing elastic solid, where the
        mass has nothing to do with the failure; there θ ≡ 0 elsewhere, so also 1e3 θ tolerances)."""
        a_theta = self.P.case.time.atol_theta
        floor = 1e3 * (self.atol if a_theta is None else a_theta)  # θ ≡ 0 has no θ scale
        if -dip <= max(1e-6 * self.top, floor):
            return ""
        if self.P.layout.theta_dg or self.P.nodal is not self.P.quad:  # diagonal: nothing to lump
            return ""
        return " (the θ mass is P1's consistent one: gap.theta_mass: lumped keeps θ ≥ 0)"

    def cold_start_hint(self, y: np.ndarray) -> str:
        """For a failure at a leg's first step from θ = 0 somewhere with 1/τ ∝ T_mⁿ, n < 2 (power or
        Herschel–Bulkley law): the rate's slope at θ = 0 is θ_reg^{n/2−1} (QA 10b: n = 0.5, θ_reg =
        2e-23, slope 1e17; IDA's first steps failed; θ_reg = 1e-12 ran it)."""
        r = self.P.model.material.relaxation
        if r.law not in ("power", "herschel_bulkley") or r.n >= 2 or r.theta_reg is None:
            return ""
        if float(np.min(y[self.P.layout.theta])) > 0:
            return ""
        slope = r.theta_reg ** (0.5 * r.n - 1.0)
        return (
            f"; the start is from T_m = 0, where 1/τ ∝ T_m^{r.n:g} has the slope "
            f"θ_reg^(n/2−1) = {slope:.2g} (material.relaxation.theta_reg = {r.theta_reg:.2g}): a "
            "larger theta_reg (its relative error is (1 − n/2)·θ_reg/θ) or T_m > 0 may let it start"
        )

    def report(self) -> dict:
        """The lowest θ = T_m² of all steps, when and where (`summary.json` `theta_min`): only output
        times fail a run (`check`), so a transient undershoot between them shows here."""
        tm = self.minimum
        if tm["index"] is None:
            return {}
        pos = float(self.P.layout.pos[self.P.layout.theta[tm["index"]]])
        return {"value": tm["value"], "t": tm["t"], "y": pos}
