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
SRC = INCLUDE.parents[1] / "src"
# Every public header: each enumerator any of them declares is exported.
HEADERS = tuple(sorted(p.name for p in INCLUDE.glob("*.h")))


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
    assert {"accelcal.h", "motion.h", "online.h", "sensor.h"} <= set(HEADERS)
    enumerators = _header_enumerators()
    # status.h (every code), frames, modes, compass statuses, models, reasons, poses,
    # problems, accelcal reasons, motion kinds, online events
    assert len(enumerators) >= 22 + 3 + 2 + 5 + 3 + 8 + 7 + 5 + 6 + 5 + 4
    assert {"EC_MOTION_VEHICLE", "EC_ONLINE_RESET", "EC_ACCELCAL_CROSS_AXIS"} <= set(enumerators)
    for key, value in enumerators.items():
        assert getattr(_core, key) == value, key


def test_status_codes_are_dense_and_named():
    text = (INCLUDE / "status.h").read_text()
    count = int(re.search(r"#define EC_STATUS_COUNT (\d+)", text).group(1))
    assert _core.EC_STATUS_COUNT == count
    codes = sorted(
        v for k, v in _header_enumerators().items() if k.startswith(("EC_OK", "EC_ERR_"))
    )
    assert codes == list(range(count))
    assert all(_core.status_str(c) != _core.status_str(count) for c in codes)


def test_limits_are_exported_as_floats():
    for name, header in (
        ("EC_SIM_MAX_ABS_ANGLE_DEG", "sim.h"),
        ("EC_MAGCAL_REFINE_MIN_COVERAGE_PCT", "magcal.h"),
        ("EC_COMPASS_MIN_ACCEL_G", "compass.h"),
        ("EC_COMPASS_MIN_FIELD_UT", "compass.h"),
        ("EC_COMPASS_MIN_HORIZONTAL", "compass.h"),
        ("EC_AIDED_STATIC_TOL_G", "aided.h"),
        ("EC_AIDED_STATIC_MAX_STD_G", "aided.h"),
    ):
        text = (INCLUDE / header).read_text()
        literal = re.search(rf"#define {name} ([0-9.e+-]+)f", text).group(1)
        assert getattr(_core, name) == pytest.approx(float(literal), rel=1e-7), name


def test_results_are_named_records():
    sim = ecompass.simulate("ned", n=200, seed=2, orientations="uniform", hard_iron_ut=(10, 0, 0))
    out = _core.magcal_calibrate(
        _core.EC_MAGCAL_MODEL_10, np.ascontiguousarray(sim.mag_ut), 0.0, True
    )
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


@pytest.mark.parametrize(
    "alias, model", [("eye", 4), ("diag", 7), ("sym", 10), ("EYE", 4), ("Diag", 7)]
)
def test_matlab_fitkind_names_are_aliases(alias, model):
    sim = ecompass.simulate(
        "ned", n=300, seed=3, orientations="uniform", hard_iron_ut=(20, -10, 5), mag_noise_ut=0.2
    )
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
    ecompass.simulate(
        "ned", n=300, seed=4, orientations="uniform", hard_iron_ut=(40, -25, 60)
    ).to_csv(path)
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
    public = {
        "compass": ("attitude", "tilt", "Attitude"),
        "magcal": ("calibrate", "dip_figures", "parse_model", "CalibrationResult"),
        "calibration": ("as_calibration", "load_calibration", "Calibration"),
        "hal": ("parse_map", "format_map", "is_proper", "apply", "solve", "detect", "to_c"),
        "simulation": ("simulate", "Simulation"),
        "validate": ("validate", "to_counts", "ecompass_inputs", "heading_rms_with"),
    }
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
        if (
            any(part in (".git", ".venv", "build") for part in path.parts)
            or path.suffix not in (".c", ".h", ".py", ".md", ".toml", ".txt")
            or path.is_dir()
        ):
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        if old_name in text:
            stale.append(str(path))
        cited += [
            (str(path), n) for n in re.findall(r"references\.md(?:\s+section\s+|\s*§)(\d+)", text)
        ]
    assert not stale, f"cite docs/references.md, not {old_name}: {stale}"
    assert len(cited) >= 10
    assert all(n in sections for _, n in cited), cited


def _doc_names(header, function):
    """The quoted names, in order, of the doc comment just above `function`."""
    text = (INCLUDE / header).read_text()
    doc = re.search(r"/\*\*((?:(?!\*/).)*)\*/\s*const char \*" + function, text, flags=re.S)
    assert doc, function
    return re.findall(r'"([^"]+)"', doc.group(1))


@pytest.mark.parametrize(
    "table, count, header, function, first",
    [
        (
            "MOTION_KINDS",
            "EC_MOTION_KIND_COUNT",
            "motion.h",
            "ec_motion_kind_str",
            "EC_MOTION_STATIC",
        ),
        (
            "ONLINE_EVENTS",
            "EC_ONLINE_EVENT_COUNT",
            "online.h",
            "ec_online_event_str",
            "EC_ONLINE_NONE",
        ),
        ("HAL_POSES", "EC_HAL_POSE_COUNT", "hal.h", "ec_hal_pose_str", "EC_HAL_X_DOWN"),
    ],
)
def test_enum_names_come_from_c_indexed_by_code(table, count, header, function, first):
    names = getattr(_core, table)
    assert isinstance(names, tuple) and len(names) == getattr(_core, count)
    assert getattr(_core, first) == 0
    assert list(names) == _doc_names(header, function)[: len(names)]
    # the header counts its enumerators: one past the largest code
    codes = [
        v
        for k, v in _header_enumerators().items()
        if k.startswith(first.rsplit("_", 1)[0] if "HAL" not in first else "EC_HAL_")
        and "PROBLEM" not in k
        and v >= 0
    ]
    assert max(codes) + 1 == len(names)


def test_python_keeps_no_copy_of_the_c_name_tables():
    from ecompass import accelcal, hal, motion, online

    assert motion.KINDS is _core.MOTION_KINDS
    assert online.EVENTS is _core.ONLINE_EVENTS
    assert hal.POSES is _core.HAL_POSES and accelcal.POSES is _core.HAL_POSES


def _c_initialiser(path, name):
    """{field: [numbers]} of `const T name = {...};` in a C source, read from
    its text; a macro value is looked up among the headers' #defines."""
    text = re.sub(r"/\*.*?\*/", "", (SRC / path).read_text(), flags=re.S)
    body = re.search(rf"\b{name}\s*=\s*\{{(.*?)\n\}};", text, flags=re.S).group(1)
    defines = {}
    for h in INCLUDE.glob("*.h"):
        defines.update(re.findall(r"#define (EC_\w+) ([^\n]+)", h.read_text()))
    out = {}
    for field, value in re.findall(r"^\s{4}\.(\w+)\s*=\s*(.*?),?$", body, flags=re.M):
        value = defines.get(value.strip().rstrip(","), value)
        out[field] = [float(x) for x in re.findall(r"-?\d+(?:\.\d*)?(?:e[-+]?\d+)?", value)]
    return out


def _as_numbers(v):
    return [float(x) for x in (v if isinstance(v, tuple) else (v,))]


def test_record_defaults_are_the_c_initialisers():
    sim = _c_initialiser("sim.c", "EC_SIM_CONFIG_DEFAULT")
    assert set(sim) == set(_core.SIM_CONFIG_DEFAULT)
    for field, value in _core.SIM_CONFIG_DEFAULT.items():
        assert _as_numbers(value) == sim[field], field
    ideal = _c_initialiser("sensor.c", "EC_SENSOR_IDEAL")
    assert set(ideal) == set(_core.SENSOR_IDEAL)
    for field, value in _core.SENSOR_IDEAL.items():
        assert _as_numbers(value) == ideal[field], field
    online = _c_initialiser("online.c", "EC_ONLINE_CONFIG_DEFAULT")
    online["max_dip_std_deg"] = online["aided"][:1]  # ec_aided_bounds' first field
    for field, value in _core.ONLINE_CONFIG_DEFAULT.items():
        assert np.float32(_as_numbers(value)).tolist() == np.float32(online[field]).tolist(), field


def test_python_defaults_are_read_from_c():
    import dataclasses
    import inspect

    from ecompass.sensors import SensorModel

    params = inspect.signature(ecompass.OnlineCalibrator).parameters
    for field, value in _core.ONLINE_CONFIG_DEFAULT.items():
        assert (
            np.float32(_as_numbers(params[field].default)).tolist()
            == np.float32(_as_numbers(value)).tolist()
        ), field
    assert params["static_tol_g"].default == 0.05  # shown as online.c writes it
    params = inspect.signature(ecompass.simulate).parameters
    for field, value in _core.SIM_CONFIG_DEFAULT.items():
        if field != "soft_iron":  # None: the default, identity
            assert _as_numbers(params[field].default) == _as_numbers(value), field
    from ecompass.scenarios import Scenario

    fields = {f.name: f.default for f in dataclasses.fields(Scenario)}
    for field, value in _core.SIM_CONFIG_DEFAULT.items():
        if field != "soft_iron":
            assert _as_numbers(fields[field]) == _as_numbers(value), field
    fields = {f.name: f.default for f in dataclasses.fields(SensorModel)}
    for field, value in _core.SENSOR_IDEAL.items():
        if field != "misalignment":  # None: the default, identity
            assert _as_numbers(fields[field]) == _as_numbers(value), field


def test_no_input_crosses_by_position_or_repeats_a_default():
    import runpy

    script = runpy.run_path(str(INCLUDE.parents[2] / "scripts" / "boundary_count.py"))
    positional, keyword, slots = script["glue_counts"]()
    assert slots == 0  # no parameter vector read by index
    assert script["duplicated_defaults"]() == []


def test_exported_defaults_are_read_only_records():
    for defaults in (_core.SIM_CONFIG_DEFAULT, _core.SENSOR_IDEAL, _core.ONLINE_CONFIG_DEFAULT):
        with pytest.raises(TypeError):
            defaults["field_ut"] = 1.0
    assert _core.check_config(_core.EC_FRAME_NED, _core.SIM_CONFIG_DEFAULT) == _core.EC_OK
    assert _core.sensor_check(_core.SENSOR_IDEAL) == _core.EC_OK
    assert _core.OnlineEngine(_core.ONLINE_CONFIG_DEFAULT).storage_bytes > 0


def test_input_records_are_read_by_name_and_refuse_unknown_fields():
    sim = dict(_core.SIM_CONFIG_DEFAULT)
    assert _core.check_config(_core.EC_FRAME_NED, sim) == _core.EC_OK
    assert _core.check_config(_core.EC_FRAME_NED, dict(sim, field_ut=-1.0)) == _core.EC_ERR_FIELD
    with pytest.raises(ValueError, match="unknown field 'field'"):
        _core.check_config(_core.EC_FRAME_NED, dict(sim, field=50.0))
    del sim["mag_noise_ut"]
    with pytest.raises(ValueError, match="missing field 'mag_noise_ut'"):
        _core.check_config(_core.EC_FRAME_NED, sim)
    with pytest.raises(ValueError, match="soft_iron must be 9 numbers"):
        _core.check_config(_core.EC_FRAME_NED, dict(_core.SIM_CONFIG_DEFAULT, soft_iron=(1.0,)))
    # a value beyond float32 becomes inf, as NumPy's cast makes it: refused by the check
    assert (
        _core.check_config(_core.EC_FRAME_NED, dict(_core.SIM_CONFIG_DEFAULT, field_ut=1e39))
        == _core.EC_ERR_FIELD
    )
    assert _core.sensor_check(dict(_core.SENSOR_IDEAL)) == _core.EC_OK
    assert _core.sensor_check(dict(_core.SENSOR_IDEAL, noise_rms=-1.0)) == _core.EC_ERR_NOISE
    with pytest.raises(ValueError, match="unknown field 'noise'"):
        _core.sensor_check(dict(_core.SENSOR_IDEAL, noise=0.0))
    with pytest.raises(ValueError, match="unknown field"):
        _core.OnlineEngine(dict(_core.ONLINE_CONFIG_DEFAULT, capacty=64))


def test_a_fit_record_goes_back_as_it_came():
    sim = ecompass.simulate(
        "ned", n=400, seed=5, orientations="uniform", hard_iron_ut=(30, -10, 20), mag_noise_ut=0.3
    )
    mag = np.ascontiguousarray(sim.mag_ut, np.float32)
    out = _core.magcal_calibrate(_core.EC_MAGCAL_MODEL_10, mag, 0.0, True)
    assert out.status == _core.EC_OK
    again = _core.magcal_quality(mag, out.fit)  # the record itself, no flattening
    assert again.status == _core.EC_OK
    assert again.figures == out.figures and again.reasons == out.reasons
    as_dict = {
        name: getattr(out.fit, name)
        for name in ("model", "hard_iron_ut", "inv_soft_iron", "field_ut", "fitted_field_ut")
    }
    assert _core.magcal_quality(mag, as_dict).figures == out.figures
