"""Output writers: atomic files, history.csv, summary.json, VTU/PVD series, checkpoints, observers.

Every file is written to a temporary name and renamed onto its final name, so a killed run never
leaves a truncated file. Used by the drivers and the CLI, never by the model or the solvers.
"""

from tegap.io.atomic import atomic_open, atomic_write_bytes, atomic_write_text
from tegap.io.checkpoint import Checkpoint, read_checkpoint, write_checkpoint
from tegap.io.history import HistoryWriter, read_history
from tegap.io.observers import OutputObserver
from tegap.io.rundir import RunData, load_run
from tegap.io.summary import make_summary, read_summary, write_summary
from tegap.io.vtu import VtuSeriesWriter, read_pvd, read_vtu_frame, write_vtu

__all__ = [
    "Checkpoint",
    "HistoryWriter",
    "OutputObserver",
    "RunData",
    "VtuSeriesWriter",
    "atomic_open",
    "atomic_write_bytes",
    "atomic_write_text",
    "load_run",
    "make_summary",
    "read_checkpoint",
    "read_history",
    "read_pvd",
    "read_summary",
    "read_vtu_frame",
    "write_checkpoint",
    "write_summary",
    "write_vtu",
]
