"""Finite-element solver for the 1D shear gap (MODEL.md §2, §5): `solve(case, observer) -> Final`."""

from tegap.gap.problem import GapProblem, build_problem
from tegap.gap.solve import run_problem, solve

__all__ = ["GapProblem", "build_problem", "run_problem", "solve"]
