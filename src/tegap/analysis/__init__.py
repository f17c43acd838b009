"""Measurements on recorded frames → the `summary.json` `analysis` block (INTERFACE.md).

Pure numpy/scipy; inputs are `tegap.results.Frame`s (y_nodes, point_data, cell_data, scalars) and the
config `Analysis`. Every public function returns a plain, JSON-safe dict (non-finite → None).

* `band_width(frame, threshold=0.5)` — MODEL.md S1 (`band.py`)
* `decay_length(frame, field, side, window, interface)` — MODEL.md S2 (`decay.py`)
* `wave(frames, omega, field, periods, window)`, `lock_in` — MODEL.md S4 (`wave.py`)
* `moduli(t, strain, stress, omega, periods)`, `moduli_from_rate` — Eq. (50), MODEL.md U7 (`moduli.py`)
* `run_analysis(case, frames)` — dispatch on `case.analysis`, never raises (`dispatch.py`)

References to compare against live in `tegap.model.analytic_gap`.
"""

from tegap.analysis._common import AnalysisError
from tegap.analysis.band import band_width
from tegap.analysis.decay import decay_length, density_interface
from tegap.analysis.dispatch import run_analysis
from tegap.analysis.moduli import moduli, moduli_from_rate
from tegap.analysis.wave import lock_in, wave

__all__ = [
    "AnalysisError",
    "band_width",
    "decay_length",
    "density_interface",
    "lock_in",
    "moduli",
    "moduli_from_rate",
    "run_analysis",
    "wave",
]
