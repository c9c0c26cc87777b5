"""The project's JSON text: standard indented JSON, every non-finite float
as null (JSON has no NaN), each vector and matrix row on one line so that a
calibration file reads like the note's equations."""

from __future__ import annotations

import json
import re

import numpy as np


def json_text(d: dict[str, object]) -> str:
    """Standard indented JSON (non-finite floats as null) with each vector
    and matrix row on one line."""
    text = json.dumps(json_safe(d), indent=2, allow_nan=False)
    flat = re.sub(
        r"\[\s+([^\[\]{}]*?)\s+\]",
        lambda m: "[" + ", ".join(p.strip() for p in m.group(1).split(",")) + "]",
        text,
    )
    return flat + "\n"


def json_safe(obj: object) -> object:
    """obj with every non-finite float replaced by None (JSON null)."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj
