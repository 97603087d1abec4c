"""Fixed meshes used where runs must be comparable."""

from planner.ocp.transcription import Collocation

#: The benchmark's mesh: 40 Radau intervals of degree 3 (one start, no refinement).
BENCH_MESH = Collocation(intervals=40, degree=3, scheme="radau")
#: The speed reference mesh of the issue: 100 intervals.
REFERENCE_MESH = Collocation(intervals=100, degree=3, scheme="radau")
