"""The input contract at the edges: calibrations that were not accepted,
malformed calibration JSON, bad scalars given to the public API, masked
arrays, and the online engine's copies. Bad input is one InputError naming
the argument (CLI: one line, exit 2); a refused verdict is never applied
silently."""

import json

import numpy as np
import pytest
from cli_run import run

import ecompass
from ecompass.errors import InputError

V = [40.0, -25.0, 60.0]
W_INV = [[0.91, -0.05, 0.0], [-0.05, 1.11, 0.0], [0.0, 0.0, 1.0]]


@pytest.fixture
def sim_csv(tmp_path):
    sim = ecompass.simulate("ned", n=40, seed=4, orientations="uniform", hard_iron_ut=V)
    path = tmp_path / "sim.csv"
    sim.to_csv(path)
    return path


def _write_json(path, obj):
    path.write_text(json.dumps(obj))
    return path


def _statuses(text):
    lines = text.splitlines()
    col = lines[0].split(",").index("status")
    return [line.split(",")[col] for line in lines[1:]]


@pytest.mark.parametrize(
    "option,payload",
    [
        ("--calibration", {"hard_iron_ut": V, "inv_soft_iron": W_INV, "reasons": ["uncertain"]}),
        (
            "--accel-calibration",
            {
                "sensor": "accel",
                "model": 7,
                "offset_g": [0.0, 0.0, 0.0],
                "gain": [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]],
                "reasons": ["insufficient_coverage"],
            },
        ),
    ],
)
def test_heading_refuses_a_calibration_that_was_not_accepted(
    tmp_path, sim_csv, capsys, option, payload
):
    refused = _write_json(tmp_path / "refused.json", dict(payload, accepted=False))
    good = _write_json(tmp_path / "good.json", dict(payload, accepted=True))
    out = tmp_path / "out.csv"
    out.write_text("OLD")
    code, stdout, err = run(
        ["heading", "--frame", "ned", option, str(refused), str(sim_csv), "-o", str(out)], capsys
    )
    assert code == 1 and stdout == ""
    assert len(err.splitlines()) == 1 and "not accepted" in err and option in err
    assert out.read_text() == "OLD"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "good.json",
        "out.csv",
        "refused.json",
        "sim.csv",
    ]
    # --force applies it; the rows say so, with the numbers an accepted copy gives
    code, forced, err = run(
        ["heading", "--frame", "ned", "--force", option, str(refused), str(sim_csv)], capsys
    )
    assert code == 0 and err == ""
    code, plain, _ = run(["heading", "--frame", "ned", option, str(good), str(sim_csv)], capsys)
    assert code == 0
    assert "ok" in _statuses(plain)
    assert _statuses(forced) == [
        "unaccepted_calibration" if s == "ok" else s for s in _statuses(plain)
    ]
    strip = [line.rsplit(",", 1)[0] for line in forced.splitlines()[1:]]
    assert strip == [line.rsplit(",", 1)[0] for line in plain.splitlines()[1:]]
    # the streamed path labels its rows the same way
    code, followed, _ = run(
        ["heading", "--frame", "ned", "--force", "--follow", option, str(refused), str(sim_csv)],
        capsys,
    )
    assert code == 0 and _statuses(followed) == _statuses(forced)
    code, _, err = run(
        ["heading", "--frame", "ned", "--follow", option, str(refused), str(sim_csv)], capsys
    )
    assert code == 1 and "not accepted" in err


def test_calibrate_refuses_an_accel_calibration_that_was_not_accepted(tmp_path, capsys):
    sim = ecompass.simulate(
        "ned",
        n=300,
        seed=5,
        orientations="uniform",
        hard_iron_ut=V,
        mag_noise_ut=0.3,
        accel_noise_g=0.003,
    )
    log = tmp_path / "sim.csv"
    sim.to_csv(log)
    acal = {
        "sensor": "accel",
        "model": 7,
        "offset_g": [0.02, 0.0, 0.0],
        "gain": [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]],
    }
    refused = _write_json(
        tmp_path / "refused.json", dict(acal, accepted=False, reasons=["insufficient_coverage"])
    )
    good = _write_json(tmp_path / "good.json", dict(acal, accepted=True, reasons=[]))
    out = tmp_path / "cal.json"
    out.write_text("OLD")
    code, stdout, err = run(
        ["calibrate", "--accel-calibration", str(refused), str(log), "-o", str(out)], capsys
    )
    assert code == 1 and stdout == ""
    assert len(err.splitlines()) == 1 and "not accepted" in err and "--accel-calibration" in err
    assert out.read_text() == "OLD"
    # --force applies it: the same fit as from an accepted copy of the same numbers
    code, _, _ = run(
        ["calibrate", "--force", "--accel-calibration", str(refused), str(log), "-o", str(out)],
        capsys,
    )
    forced = json.loads(out.read_text())
    code_good, _, _ = run(
        ["calibrate", "--accel-calibration", str(good), str(log), "-o", str(out)], capsys
    )
    plain = json.loads(out.read_text())
    assert code == code_good
    assert forced["hard_iron_ut"] == plain["hard_iron_ut"]


@pytest.mark.parametrize("value", ["no", 0, 1, "true", [False]])
def test_heading_refuses_an_accepted_field_that_is_not_a_boolean(tmp_path, sim_csv, capsys, value):
    cal = _write_json(
        tmp_path / "c.json", {"hard_iron_ut": V, "inv_soft_iron": W_INV, "accepted": value}
    )
    code, out, err = run(
        ["heading", "--frame", "ned", "--calibration", str(cal), str(sim_csv)], capsys
    )
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "accepted" in err


def test_a_calibration_json_without_a_verdict_is_applied(tmp_path, sim_csv, capsys):
    cal = _write_json(tmp_path / "c.json", {"hard_iron_ut": V, "inv_soft_iron": W_INV})
    code, out, _ = run(
        ["heading", "--frame", "ned", "--calibration", str(cal), str(sim_csv)], capsys
    )
    assert code == 0 and "ok" in _statuses(out)
    assert ecompass.load_calibration(cal).accepted is None


def test_six_poses_whose_sum_overflows_float32_are_never_accepted():
    poses = {
        "x_down": [3.39615136e38] * 3,
        "x_up": [3.39615136e38] * 3,
        "y_down": [-25443.248, -25443.387, -25443.387],
        "y_up": [1.78e-4, 0.0268, 7.25e-41],
        "z_down": [0.0, 0.0, 0.0],
        "z_up": [0.0, 0.0, 0.0],
    }
    cal = ecompass.calibrate_accel(poses=poses, counts_per_g=1.0)
    assert cal.usable and np.all(np.isfinite(cal.offset_g))
    # the mean of the six poses, computed in float64
    np.testing.assert_allclose(cal.offset_g, np.mean(list(poses.values()), axis=0), rtol=1e-6)
    assert not cal.accepted and "fit_error_too_high" in cal.reasons


def test_a_nan_echo_never_matches_the_calibration_sent():
    from ecompass import motioncal

    cal1, cal2 = motioncal.expected_echo([40.0, -25.0, 60.0], 50.0, W_INV)
    assert motioncal.echo_mismatch("Cal1", cal1, cal1) is None
    assert motioncal.echo_mismatch("Cal2", cal2, cal2) is None
    tag, nan1 = motioncal.parse_echo("Cal1:0,0,0,0,0,0,nan,nan,nan,nan")
    assert "Cal1[6]" in motioncal.echo_mismatch(tag, nan1, cal1)
    tag, nan2 = motioncal.parse_echo("Cal2:" + ",".join(["nan"] * 9))
    assert motioncal.echo_mismatch(tag, nan2, cal2).count("!=") == 9
    inf2 = [float("inf")] + cal2[1:]
    assert motioncal.echo_mismatch("Cal2", inf2, cal2) is not None


@pytest.mark.parametrize("field", ["1e-320", "1e-20", "1e-40", "5", "1e30", "nan"])
def test_calibrate_refuses_a_reference_field_no_accepted_fit_can_have(tmp_path, capsys, field):
    sim = ecompass.simulate(
        "ned", n=300, seed=2, orientations="uniform", hard_iron_ut=V, mag_noise_ut=0.3
    )
    path = tmp_path / "sim.csv"
    sim.to_csv(path)
    code, out, err = run(
        ["calibrate", str(path), "--field-ut", field, "-o", str(tmp_path / "c.json")], capsys
    )
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "--field-ut" in err
    assert not (tmp_path / "c.json").exists()
    with pytest.raises(InputError, match="field_ut"):
        ecompass.calibrate(sim.mag_ut, field_ut=float(field))
    # inside the bounds the reference sets |Bc|
    cal = ecompass.calibrate(sim.mag_ut, field_ut=50.0)
    assert cal.accepted and cal.field_ut == 50.0


def test_masked_readings_are_missing_rows_never_their_hidden_values():
    sim = ecompass.simulate(
        "ned", n=400, seed=9, orientations="uniform", hard_iron_ut=V, mag_noise_ut=0.3
    )
    hidden = sim.mag_ut.astype(np.float64).copy()
    mask = np.zeros(hidden.shape, dtype=bool)
    mask[:100] = True
    hidden[:100] = 5000.0  # what a dropped mask would read
    masked = np.ma.masked_array(hidden, mask)
    # the fit sees the 300 unmasked rows, as if the others were absent
    cal = ecompass.calibrate(masked)
    alone = ecompass.calibrate(sim.mag_ut[100:])
    assert cal.accepted and cal.n_samples == alone.n_samples == 300
    np.testing.assert_array_equal(cal.hard_iron_ut, alone.hard_iron_ut)
    # the eCompass marks the masked rows, the others solve as unmasked
    att = ecompass.attitude("ned", sim.accel_g, masked)
    names = att.status_names
    assert list(names[:100]) == ["nonfinite"] * 100
    plain = ecompass.attitude("ned", sim.accel_g[100:], sim.mag_ut[100:])
    np.testing.assert_array_equal(att.status[100:], plain.status)
    np.testing.assert_array_equal(att.heading_deg[100:], plain.heading_deg)
    # a masked accelerometer entry likewise
    acc = np.ma.masked_array(sim.accel_g, np.zeros(sim.accel_g.shape, dtype=bool))
    acc[5, 1] = np.ma.masked
    assert ecompass.attitude("ned", acc, sim.mag_ut).status_names[5] == "nonfinite"
    # a mask on strings cannot mean missing
    with pytest.raises(InputError, match="mag"):
        ecompass.attitude(
            "ned", sim.accel_g[:1], np.ma.masked_array([["a", "b", "c"]], [[True, False, False]])
        )


ACCEL_OK = {
    "sensor": "accel",
    "model": 10,
    "offset_g": [0.01, -0.02, 0.0],
    "gain": [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]],
    "accepted": True,
    "reasons": [],
}


@pytest.mark.parametrize("command", ["heading", "calibrate"])
@pytest.mark.parametrize(
    "text",
    [
        '"model": "abc"',
        '"model": Infinity',
        '"model": 1e400',
        '"model": [1]',
        '"model": true',
        '"reasons": 5',
        '"reasons": "abc"',
        '"reasons": [1]',
        '"accepted": "yes"',
        '"gain": [[1e39, 0, 0], [0, 1, 0], [0, 0, 1]]',
        '"offset_g": [1e39, 0, 0]',
        '"offset_g": ["a", 0, 0]',
        '"offset_g": [[1, 0], 0, 0]',
    ],
)
def test_accel_calibration_json_of_the_wrong_kind_is_one_line_exit_2(
    tmp_path, sim_csv, capsys, command, text
):
    key = text.split(":")[0].strip('"')
    body = json.dumps({k: v for k, v in ACCEL_OK.items() if k != key})
    path = tmp_path / "acc.json"
    path.write_text(body[:-1] + ", " + text + "}")
    code, out, err = run(
        [command]
        + (["--frame", "ned"] if command == "heading" else [])
        + ["--accel-calibration", str(path), str(sim_csv)],
        capsys,
    )
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("ecompass: error:") and key in err


@pytest.mark.parametrize("option", ["--calibration", "--accel-calibration", "--hal"])
def test_a_json_integer_beyond_the_digit_limit_is_one_line_exit_2(
    tmp_path, sim_csv, capsys, option
):
    path = tmp_path / "big.json"
    path.write_text('{"hard_iron_ut": [' + "9" * 5000 + ", 0, 0]}")
    code, out, err = run(["heading", "--frame", "ned", option, str(path), str(sim_csv)], capsys)
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("ecompass: error:") and "big.json" in err


def test_no_numpy_warning_for_a_transient_far_beyond_the_run(capsys):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code, out, err = run(
            [
                "simulate",
                "--frame",
                "ned",
                "--motion",
                "handheld",
                "--mag-transient",
                "1e308,1,0,0,0",
            ],
            capsys,
        )
    assert code == 0 and err == "" and len(out.splitlines()) > 1


# --- every public callable, every numeric parameter, every bad scalar kind ---

BAD_KINDS = {
    "None": None,
    "str": "1",
    "complex": 1 + 1j,
    "np.complex64": np.complex64(1),
    "10**400": 10**400,
    "nan": float("nan"),
    "inf": float("inf"),
    "list": [1.0],
}
_EYE = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def _walk_table():
    """(public name, parameter, call taking the value, kinds the parameter
    legitimately takes): None where it is the default, inf where it means
    no bound. Every other kind must raise InputError."""
    sim = ecompass.simulate("ned", n=12, seed=1, orientations="uniform")
    a, m = sim.accel_g, sim.mag_ut
    fit = ecompass.calibrate(
        ecompass.simulate("ned", n=300, seed=2, orientations="uniform", mag_noise_ut=0.3).mag_ut
    )
    suite = [ecompass.Scenario("walk", n=10)]
    rows = []

    def add(name, params, call, ok=("None",)):
        for p in params:
            rows.append((name, p, lambda v, p=p: call(**{p: v}), set(ok)))

    add(
        "attitude",
        ["declination_deg", "counts_per_g", "counts_per_ut"],
        lambda **k: ecompass.attitude("ned", a, m, **k),
    )
    add(
        "attitude",
        ["calibration"],
        lambda **k: ecompass.attitude(
            "ned",
            a,
            m,
            calibration=ecompass.Calibration(
                hard_iron_ut=k["calibration"], inv_soft_iron=np.eye(3)
            ),
        ),
        ok=(),
    )
    add(
        "attitude",
        ["accel_calibration"],
        lambda **k: ecompass.attitude(
            "ned",
            a,
            m,
            accel_calibration=ecompass.AccelCalibration(
                offset_g=k["accel_calibration"], gain=np.eye(3)
            ),
        ),
        ok=(),
    )
    add("tilt", ["counts_per_g"], lambda **k: ecompass.tilt("ned", a, **k))
    add(
        "heading", ["counts_per_g", "counts_per_ut"], lambda **k: ecompass.heading("ned", a, m, **k)
    )
    add(
        "calibrate",
        ["field_ut", "counts_per_ut", "static_window", "model"],
        lambda **k: ecompass.calibrate(m, **k),
        ok=("None",),
    )
    add(
        "calibrate_accel",
        ["static_window", "counts_per_g", "model"],
        lambda **k: ecompass.calibrate_accel(a, **k),
    )
    add("dip_figures", ["static_window"], lambda **k: ecompass.dip_figures(a, m, **k))
    add(
        "simulate",
        [
            "n",
            "field_ut",
            "inclination_deg",
            "counts_per_g",
            "counts_per_ut",
            "accel_noise_g",
            "mag_noise_ut",
            "hard_iron_ut",
        ],
        lambda **k: ecompass.simulate("ned", **{"n": 5, **k}),
        ok=(),
    )
    add("simulate", ["seed"], lambda **k: ecompass.simulate("ned", n=5, **k))
    add(
        "geomag",
        ["lat_deg", "lon_deg", "alt_km"],
        lambda **k: ecompass.geomag(**{"lat_deg": 52.0, "lon_deg": 0.0, **k}),
        ok=(),
    )
    add("geomag", ["date"], lambda **k: ecompass.geomag(52.0, 0.0, **k))
    for p in ["noise_rms", "bias_walk", "lsb", "range", "bias", "scale_error"]:
        add(
            "SensorModel",
            [p],
            lambda **k: ecompass.simulate(
                "ned", n=5, seed=1, accel_sensor=ecompass.SensorModel(**k)
            ),
            ok=(),
        )
    for p in ["noise_density", "odr_hz", "misalignment"]:
        add(
            "SensorModel",
            [p],
            lambda **k: ecompass.simulate(
                "ned",
                n=5,
                seed=1,
                accel_sensor=ecompass.SensorModel(
                    **({"odr_hz": 100.0} if "odr_hz" not in k else {}), **k
                ),
            ),
        )
    add(
        "OnlineCalibrator",
        [
            "capacity",
            "slice_samples",
            "fit_interval",
            "min_distance_ut",
            "age_pct_per_day",
            "update_rate_hz",
            "change_window",
            "change_misfit_pct",
            "static_tol_g",
            "static_max_std_g",
            "max_dip_std_deg",
            "min_samples",
        ],
        lambda **k: ecompass.OnlineCalibrator(**k),
        ok=(),
    )
    add("OnlineCalibrator.update", ["t_s"], lambda **k: ecompass.OnlineCalibrator().update(m, **k))
    add(
        "OnlineCalibrator.restore",
        ["blob"],
        lambda **k: ecompass.OnlineCalibrator().restore(**k),
        ok=(),
    )
    for f in ecompass.Thresholds.__dataclass_fields__:
        bounded = f == "max_false_flags" or f.endswith("_pct")
        add("Thresholds", [f], lambda **k: ecompass.Thresholds(**k), ok=() if bounded else ("inf",))
    add(
        "validate",
        ["thresholds", "frame", "suite", "kinds", "ecompass", "calibration", "progress"],
        lambda **k: ecompass.validate(**{"suite": suite, "kinds": ("ecompass",), **k}),
    )
    for p in [
        "n",
        "seed",
        "field_ut",
        "inclination_deg",
        "accel_noise_g",
        "mag_noise_ut",
        "counts_per_g",
        "counts_per_ut",
        "degenerate",
        "odr_hz",
        "duration_s",
        "hold_s",
        "hard_iron_ut",
        "frame",
        "name",
    ]:
        add(
            "Scenario",
            [p],
            lambda **k: ecompass.validate(
                suite=[ecompass.Scenario(**{"name": "walk", "n": 10, **k})], kinds=("ecompass",)
            ),
            ok=("str",) if p == "name" else (),
        )
    add(
        "export",
        ["cal", "fmt"],
        lambda **k: ecompass.export(**{"cal": fit, "fmt": "json", **k}),
        ok=(),
    )
    add("load_calibration", ["path"], lambda **k: ecompass.load_calibration(**k), ok=())
    add("load_suite", ["path"], lambda **k: ecompass.load_suite(**k), ok=())
    return rows


#: Public names that are results the library returns (their fields are
#: checked where they come back in: attitude(calibration=...)), or take no
#: numbers.
RESULT_TYPES = {
    "AccelCalibration",
    "Attitude",
    "Calibration",
    "CalibrationResult",
    "GeoField",
    "InputError",
    "Simulation",
    "ValidationReport",
    "default_suite",
}


def test_every_public_callable_refuses_bad_scalar_kinds_with_input_error():
    import warnings

    rows = _walk_table()
    walked = {name.split(".")[0] for name, *_ in rows}
    public = {n for n in ecompass.__all__ if callable(getattr(ecompass, n))}
    assert public - walked - RESULT_TYPES == set(), "a public callable the walk does not cover"
    escaped = []
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a ComplexWarning is an acceptance, not a refusal
        for name, param, call, ok in rows:
            for kind, value in BAD_KINDS.items():
                if kind in ok:
                    continue
                try:
                    call(value)
                except InputError:
                    continue
                except Exception as exc:  # noqa: BLE001 - collected, then asserted
                    escaped.append(f"{name}({param}={kind}): {type(exc).__name__}: {exc}"[:160])
                    continue
                escaped.append(f"{name}({param}={kind}): accepted")
    assert escaped == []


def test_copies_of_an_online_calibrator_subclass_keep_its_attributes():
    import copy

    class Tagged(ecompass.OnlineCalibrator):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.tags = ["bench", {"run": 3}]

    sim = ecompass.simulate("ned", n=200, seed=5, orientations="uniform", hard_iron_ut=V)
    engine = Tagged(capacity=128)
    engine.update(sim.mag_ut)
    deep, shallow = copy.deepcopy(engine), copy.copy(engine)
    for c in (deep, shallow):
        assert type(c) is Tagged and c.tags == ["bench", {"run": 3}]
        np.testing.assert_array_equal(c.events, engine.events)
        assert repr(c.state) == repr(engine.state)
    assert deep.tags is not engine.tags and deep.tags[1] is not engine.tags[1]
    assert shallow.tags is engine.tags  # copy.copy shares attributes, as for any object
    deep.events[:] = 0  # the events array is each copy's own
    shallow.update(sim.mag_ut[:10])
    assert repr(engine.state) == repr(deep.state) != repr(shallow.state)


@pytest.mark.parametrize("bad_map", [[0, 1, 2, 1, 1, 1], None, "012", 5, {"a": 1}])
def test_the_private_hal_calls_refuse_a_map_that_is_not_a_tuple_with_type_error(bad_map):
    from ecompass import _core

    with pytest.raises(TypeError, match="map"):
        _core.hal_check(bad_map)
    data = np.zeros((2, 3), np.float32)
    with pytest.raises(TypeError, match="map"):
        _core.hal_apply(bad_map, False, data, np.empty_like(data))
    # a tuple still works
    assert _core.hal_check((0, 1, 2, 1, 1, 1)).status == _core.EC_OK


def test_a_masked_pose_entry_is_missing_not_its_hidden_value():
    poses = {
        "x_down": [1.03, 0.01, 0.0],
        "x_up": [-0.97, 0.01, 0.0],
        "y_down": [0.03, 1.0, 0.01],
        "y_up": [0.03, -1.0, 0.01],
        "z_down": [0.03, 0.0, 1.02],
        "z_up": [0.03, 0.0, -0.98],
    }
    assert ecompass.calibrate_accel(poses=poses).usable
    masked = dict(poses, z_up=np.ma.masked_array([0.03, 0.0, 9.0], [False, False, True]))
    with pytest.raises(InputError, match="poses: non-finite"):
        ecompass.calibrate_accel(poses=masked)


def _patched_blob(blob, model=None, w_inv=None, fitted_ut=None):
    """The blob with fields replaced and its CRC-32 recomputed (online.h's layout)."""
    import struct
    import zlib

    b = bytearray(blob)
    if model is not None:
        b[8] = model
    if w_inv is not None:
        b[24:60] = struct.pack("<9f", *np.reshape(w_inv, 9))
    if fitted_ut is not None:
        b[64:68] = struct.pack("<f", fitted_ut)
    b[72:76] = struct.pack("<I", zlib.crc32(bytes(b[:72])))
    return bytes(b)


def test_restore_refuses_crc_valid_blobs_the_engine_cannot_write():
    sim = ecompass.simulate(
        "ned", n=3000, seed=11, orientations="uniform", hard_iron_ut=V, mag_noise_ut=0.3
    )
    engine = ecompass.OnlineCalibrator()
    engine.update(sim.mag_ut)
    blob = engine.to_bytes()
    fresh = ecompass.OnlineCalibrator()
    fresh.restore(_patched_blob(blob))  # the CRC recomputed on unchanged bytes: taken
    full = [[1.1, 0.05, 0.0], [0.05, 0.9114, 0.0], [0.0, 0.0, 1.0]]
    for bad in (
        dict(model=4, w_inv=full),
        dict(model=7, w_inv=[[1.0, 0.2, 0], [0.2, 1.04, 0], [0, 0, 1.0]]),
        dict(fitted_ut=3e38),
        dict(fitted_ut=1e-38),
        dict(fitted_ut=1e-44),
        dict(fitted_ut=1e6),
    ):
        other = ecompass.OnlineCalibrator()
        with pytest.raises(InputError, match="blob"):
            other.restore(_patched_blob(blob, **bad))
        assert other.result is None
