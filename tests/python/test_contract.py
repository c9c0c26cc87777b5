"""The Python<->C contract (docs/python-c-contract.md): the extension exports
every C constant under its C name with the header's value, returns named
records, and the Python layer accepts MATLAB's fitkind names."""
import json
import pathlib
import re

import numpy as np
import pytest

import ecompass
from ecompass import _core
from ecompass.cli import main
from ecompass.errors import InputError

INCLUDE = pathlib.Path(__file__).resolve().parents[2] / "c" / "include" / "ecompass"
# Enumerators of the non-online headers; online.h belongs to the online engine's type.
HEADERS = ("status.h", "frame.h", "sim.h", "compass.h", "magcal.h", "hal.h")


def _header_enumerators():
    """{name: value} of every `EC_X = value` enumerator in HEADERS, read from the text."""
    found = {}
    for name in HEADERS:
        text = re.sub(r"/\*.*?\*/", "", (INCLUDE / name).read_text(), flags=re.S)
        for body in re.findall(r"enum\s*\{(.*?)\}", text, flags=re.S):
            for key, expr in re.findall(r"\b(EC_[A-Z0-9_]+)\s*=\s*([^,]+)", body):
                m = re.fullmatch(r"\s*(-?\d+)u?\s*(?:<<\s*(\d+))?\s*", expr)
                assert m, (name, key, expr)
                found[key] = int(m.group(1)) << int(m.group(2) or 0)
    return found


def test_every_header_enumerator_is_exported_with_its_value():
    enumerators = _header_enumerators()
    # status.h (every code), frames, modes, compass statuses, models, reasons, poses, problems
    assert len(enumerators) >= 22 + 3 + 2 + 5 + 3 + 8 + 7 + 5
    for key, value in enumerators.items():
        assert getattr(_core, key) == value, key


def test_status_codes_are_dense_and_named():
    text = (INCLUDE / "status.h").read_text()
    count = int(re.search(r"#define EC_STATUS_COUNT (\d+)", text).group(1))
    assert _core.EC_STATUS_COUNT == count
    codes = sorted(v for k, v in _header_enumerators().items()
                   if k.startswith(("EC_OK", "EC_ERR_")))
    assert codes == list(range(count))
    assert all(_core.status_str(c) != _core.status_str(count) for c in codes)


def test_limits_are_exported_as_floats():
    for name, header in (("EC_SIM_MAX_ABS_ANGLE_DEG", "sim.h"),
                         ("EC_MAGCAL_REFINE_MIN_COVERAGE_PCT", "magcal.h"),
                         ("EC_COMPASS_MIN_ACCEL_G", "compass.h"),
                         ("EC_COMPASS_MIN_FIELD_UT", "compass.h"),
                         ("EC_COMPASS_MIN_HORIZONTAL", "compass.h"),
                         ("EC_AIDED_STATIC_TOL_G", "aided.h"),
                         ("EC_AIDED_STATIC_MAX_STD_G", "aided.h")):
        text = (INCLUDE / header).read_text()
        literal = re.search(rf"#define {name} ([0-9.e+-]+)f", text).group(1)
        assert getattr(_core, name) == pytest.approx(float(literal), rel=1e-7), name


def test_results_are_named_records():
    sim = ecompass.simulate("ned", n=200, seed=2, orientations="uniform", hard_iron_ut=(10, 0, 0))
    out = _core.magcal_calibrate(_core.EC_MAGCAL_MODEL_10, np.ascontiguousarray(sim.mag_ut),
                                 0.0, True)
    assert out.status == _core.EC_OK and out.fit.model == 10
    assert len(out.fit.hard_iron_ut) == 3 and len(out.fit.inv_soft_iron) == 9
    assert out.fit.hard_iron_ut[0] == pytest.approx(10, abs=1e-3)
    assert out.figures.coverage_pct > 50 and out.reasons == 0
    # Still tuples: the field names label the positions.
    assert out[1] is out.fit and type(out.fit).n_fields == 7
    limits = _core.magcal_default_limits()
    assert limits.min_samples == (12, 21, 30) and limits.max_field_ut == 90  # magcal.h's doc
    flat = _core.hal_check((0, 1, 2, 1, 1, 1))
    assert flat.status == _core.EC_OK and flat.proper == 1
    bad = _core.hal_check((0, 0, 2, 1, 1, 1))
    assert bad.status == _core.EC_ERR_HAL_MAP


def test_a_failed_call_names_only_its_status():
    one = np.zeros((1, 3), np.float32)
    out = _core.magcal_calibrate(_core.EC_MAGCAL_MODEL_10, one, 0.0, True)
    assert out.status == _core.EC_ERR_TOO_FEW and out.fit is None and out.figures is None


@pytest.mark.parametrize("alias, model", [("eye", 4), ("diag", 7), ("sym", 10),
                                          ("EYE", 4), ("Diag", 7)])
def test_matlab_fitkind_names_are_aliases(alias, model):
    sim = ecompass.simulate("ned", n=300, seed=3, orientations="uniform",
                            hard_iron_ut=(20, -10, 5), mag_noise_ut=0.2)
    by_alias = ecompass.calibrate(sim.mag_ut, model=alias)
    by_number = ecompass.calibrate(sim.mag_ut, model=model)
    assert by_alias.model == model
    assert by_alias.to_json() == by_number.to_json()


@pytest.mark.parametrize("bad", ["ellipsoid", "", "auto10", 5, True])
def test_unknown_model_names_are_refused(bad):
    with pytest.raises(InputError, match="model"):
        ecompass.calibrate(np.ones((30, 3)), model=bad)


def test_cli_model_aliases(tmp_path, capsys):
    path = tmp_path / "sim.csv"
    ecompass.simulate("ned", n=300, seed=4, orientations="uniform",
                      hard_iron_ut=(40, -25, 60)).to_csv(path)
    results = {}
    for model in ("diag", "7"):
        assert main(["calibrate", "--model", model, str(path)]) == 0
        results[model] = json.loads(capsys.readouterr().out)
    assert results["diag"]["model"] == 7 and results["diag"] == results["7"]
    assert main(["calibrate", "--model", "ellipsoid", str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--model" in err


def test_the_package_is_typed():
    import importlib
    import importlib.resources
    import typing

    assert importlib.resources.files("ecompass").joinpath("py.typed").is_file()
    public = {"compass": ("attitude", "tilt", "Attitude"),
              "magcal": ("calibrate", "dip_figures", "parse_model", "CalibrationResult"),
              "calibration": ("as_calibration", "load_calibration", "Calibration"),
              "hal": ("parse_map", "format_map", "is_proper", "apply", "solve", "detect", "to_c"),
              "simulation": ("simulate", "Simulation"),
              "validate": ("validate", "to_counts", "ecompass_inputs", "heading_rms_with")}
    for module, names in public.items():
        mod = importlib.import_module(f"ecompass.{module}")
        for name in names:
            hints = typing.get_type_hints(getattr(mod, name))  # every annotation resolves
            assert hints, f"{module}.{name} has no type hints"
    from numpy.typing import ArrayLike
    assert typing.get_type_hints(ecompass.attitude)["accel"] == ArrayLike
    assert typing.get_type_hints(ecompass.calibrate)["mag_ut"] == ArrayLike


def test_every_reference_citation_resolves():
    root = INCLUDE.parents[2]
    refs = (root / "docs" / "references.md").read_text(encoding="utf-8")
    sections = set(re.findall(r"^## (\d+)\. ", refs, flags=re.M))
    assert sections == {str(k) for k in range(1, 10)}
    cited, stale, old_name = [], [], "REFERENCES" + ".md"  # split: this file is scanned too
    for path in root.rglob("*"):
        if any(part in (".git", ".venv", "build") for part in path.parts) or \
                path.suffix not in (".c", ".h", ".py", ".md", ".toml", ".txt") or path.is_dir():
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        if old_name in text:
            stale.append(str(path))
        cited += [(str(path), n) for n in
                  re.findall(r"references\.md(?:\s+section\s+|\s*§)(\d+)", text)]
    assert not stale, f"cite docs/references.md, not {old_name}: {stale}"
    assert len(cited) >= 10
    assert all(n in sections for _, n in cited), cited
