"""Parser of the golden vector files in tests/vectors (see its README)."""

import pathlib


def read(path: pathlib.Path):
    """(tolerances, rows): rows are lists of words, '#' lines give tolerances."""
    tolerances, rows = {}, []
    for line in path.read_text().splitlines():
        if line.startswith("# tolerance "):
            _, _, name, value = line.split()[:4]
            tolerances[name] = float(value)
        elif line and not line.startswith("#"):
            rows.append(line.split())
    return tolerances, rows


def wrap_diff(a, b):
    import numpy as np

    d = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)) % 360.0
    return np.minimum(d, 360.0 - d)
