"""The uniform ODE core (MODEL.md §3): `solve(case, observer) -> Final` for rate/stress control with
any protocol, and `flow_curve(case, observer) -> Final` for steady or transient flow curves."""

from tegap.uniform.core import solve
from tegap.uniform.flowcurve import flow_curve

__all__ = ["flow_curve", "solve"]
