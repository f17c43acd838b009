"""Shared test set-up: headless matplotlib, floating-point errors raise, a seeded generator."""

from __future__ import annotations

import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")
# Overflow, invalid operations and division by zero raise; gradual underflow to 0 is legitimate here
# (θ decays to 1e-160 on the rest branch of a bifurcation, strains of 1e-152 square to 0).
np.seterr(all="raise", under="ignore")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


@pytest.fixture
def repo_root() -> str:
    return ROOT
