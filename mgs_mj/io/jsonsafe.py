"""Plain JSON types for the documents the tools write (summary.json, diagnosis.json,
design.json): numpy scalars and arrays become Python numbers and lists, keys strings,
and non-finite floats ``null`` (strict JSON has no NaN)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def json_safe(obj: Any) -> Any:
    """A JSON-safe copy of ``obj`` (dicts, lists, tuples, numpy values nested at any depth)."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, (np.integer, np.bool_)):
        return obj.item()
    return obj
