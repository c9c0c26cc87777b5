import pathlib
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
ROOT = HERE.parent.parent
VECTORS = ROOT / "tests" / "vectors"


@pytest.fixture
def vectors_dir():
    return VECTORS
