"""JSON conversion shared by the CLI and the output writers (NumPy values to plain Python)."""

from __future__ import annotations

import numpy as np


def jsonable(obj):
    """A copy of ``obj`` that :func:`json.dumps` accepts: arrays to lists, NumPy scalars to Python,
    non-finite floats to ``None`` (JSON has no NaN or infinity)."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj
