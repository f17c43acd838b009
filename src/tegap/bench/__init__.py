"""Benchmark support for `scripts/bench.py` (issue 6): the problem cases, the scipy peer, the LAPACK limit.

* `cases`: the banding-transient and stationary-band gap cases at any N and order (`tegap.config` cases).
* `peer`: the method-of-lines + scipy BDF solver a user would otherwise write (finite differences).
* `limit`: one banded LU + solve (`dgbsv`) of tegap's Newton-system size, the floor per Newton iteration.
* `runner`: timing, tolerance calibration against tight references, the result rows and the JSON summary.
"""
