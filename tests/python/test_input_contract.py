"""The input contract at the edges: calibrations that were not accepted,
malformed calibration JSON, bad scalars given to the public API, masked
arrays, and the online engine's copies. Bad input is one InputError naming
the argument (CLI: one line, exit 2); a refused verdict is never applied
silently."""
import json

import numpy as np
import pytest

import ecompass
from ecompass.cli import main
from ecompass.errors import InputError

V = [40.0, -25.0, 60.0]
W_INV = [[0.91, -0.05, 0.0], [-0.05, 1.11, 0.0], [0.0, 0.0, 1.0]]


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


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


@pytest.mark.parametrize("option,payload", [
    ("--calibration", {"hard_iron_ut": V, "inv_soft_iron": W_INV, "reasons": ["uncertain"]}),
    ("--accel-calibration", {"sensor": "accel", "model": 7, "offset_g": [0.0, 0.0, 0.0],
                             "gain": [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]],
                             "reasons": ["insufficient_coverage"]}),
])
def test_heading_refuses_a_calibration_that_was_not_accepted(tmp_path, sim_csv, capsys,
                                                             option, payload):
    refused = _write_json(tmp_path / "refused.json", dict(payload, accepted=False))
    good = _write_json(tmp_path / "good.json", dict(payload, accepted=True))
    out = tmp_path / "out.csv"
    out.write_text("OLD")
    code, stdout, err = run(["heading", "--frame", "ned", option, str(refused), str(sim_csv),
                             "-o", str(out)], capsys)
    assert code == 1 and stdout == ""
    assert len(err.splitlines()) == 1 and "not accepted" in err and option in err
    assert out.read_text() == "OLD"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.json", "out.csv", "refused.json",
                                                          "sim.csv"]
    # --force applies it; the rows say so, with the numbers an accepted copy gives
    code, forced, err = run(["heading", "--frame", "ned", "--force", option, str(refused),
                             str(sim_csv)], capsys)
    assert code == 0 and err == ""
    code, plain, _ = run(["heading", "--frame", "ned", option, str(good), str(sim_csv)], capsys)
    assert code == 0
    assert "ok" in _statuses(plain)
    assert _statuses(forced) == ["unaccepted_calibration" if s == "ok" else s
                                 for s in _statuses(plain)]
    strip = [line.rsplit(",", 1)[0] for line in forced.splitlines()[1:]]
    assert strip == [line.rsplit(",", 1)[0] for line in plain.splitlines()[1:]]
    # the streamed path labels its rows the same way
    code, followed, _ = run(["heading", "--frame", "ned", "--force", "--follow", option,
                             str(refused), str(sim_csv)], capsys)
    assert code == 0 and _statuses(followed) == _statuses(forced)
    code, _, err = run(["heading", "--frame", "ned", "--follow", option, str(refused),
                        str(sim_csv)], capsys)
    assert code == 1 and "not accepted" in err


@pytest.mark.parametrize("value", ["no", 0, 1, "true", [False]])
def test_heading_refuses_an_accepted_field_that_is_not_a_boolean(tmp_path, sim_csv, capsys, value):
    cal = _write_json(tmp_path / "c.json", {"hard_iron_ut": V, "inv_soft_iron": W_INV,
                                            "accepted": value})
    code, out, err = run(["heading", "--frame", "ned", "--calibration", str(cal), str(sim_csv)],
                         capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "accepted" in err


def test_a_calibration_json_without_a_verdict_is_applied(tmp_path, sim_csv, capsys):
    cal = _write_json(tmp_path / "c.json", {"hard_iron_ut": V, "inv_soft_iron": W_INV})
    code, out, _ = run(["heading", "--frame", "ned", "--calibration", str(cal), str(sim_csv)],
                       capsys)
    assert code == 0 and "ok" in _statuses(out)
    assert ecompass.load_calibration(cal).accepted is None


def test_six_poses_whose_sum_overflows_float32_are_never_accepted():
    poses = {"x_down": [3.39615136e38] * 3, "x_up": [3.39615136e38] * 3,
             "y_down": [-25443.248, -25443.387, -25443.387], "y_up": [1.78e-4, 0.0268, 7.25e-41],
             "z_down": [0.0, 0.0, 0.0], "z_up": [0.0, 0.0, 0.0]}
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
    sim = ecompass.simulate("ned", n=300, seed=2, orientations="uniform", hard_iron_ut=V,
                            mag_noise_ut=0.3)
    path = tmp_path / "sim.csv"
    sim.to_csv(path)
    code, out, err = run(["calibrate", str(path), "--field-ut", field, "-o",
                          str(tmp_path / "c.json")], capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "--field-ut" in err
    assert not (tmp_path / "c.json").exists()
    with pytest.raises(InputError, match="field_ut"):
        ecompass.calibrate(sim.mag_ut, field_ut=float(field))
    # inside the bounds the reference sets |Bc|
    cal = ecompass.calibrate(sim.mag_ut, field_ut=50.0)
    assert cal.accepted and cal.field_ut == 50.0


def test_masked_readings_are_missing_rows_never_their_hidden_values():
    sim = ecompass.simulate("ned", n=400, seed=9, orientations="uniform", hard_iron_ut=V,
                            mag_noise_ut=0.3)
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
        ecompass.attitude("ned", sim.accel_g[:1], np.ma.masked_array([["a", "b", "c"]],
                                                                   [[True, False, False]]))


ACCEL_OK = {"sensor": "accel", "model": 10, "offset_g": [0.01, -0.02, 0.0],
            "gain": [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], "accepted": True, "reasons": []}


@pytest.mark.parametrize("command", ["heading", "calibrate"])
@pytest.mark.parametrize("text", [
    '"model": "abc"', '"model": Infinity', '"model": 1e400', '"model": [1]', '"model": true',
    '"reasons": 5', '"reasons": "abc"', '"reasons": [1]', '"accepted": "yes"',
    '"gain": [[1e39, 0, 0], [0, 1, 0], [0, 0, 1]]', '"offset_g": [1e39, 0, 0]',
    '"offset_g": ["a", 0, 0]', '"offset_g": [[1, 0], 0, 0]',
])
def test_accel_calibration_json_of_the_wrong_kind_is_one_line_exit_2(tmp_path, sim_csv, capsys,
                                                                      command, text):
    key = text.split(":")[0].strip('"')
    body = json.dumps({k: v for k, v in ACCEL_OK.items() if k != key})
    path = tmp_path / "acc.json"
    path.write_text(body[:-1] + ", " + text + "}")
    code, out, err = run([command] + (["--frame", "ned"] if command == "heading" else [])
                         + ["--accel-calibration", str(path), str(sim_csv)], capsys)
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("ecompass: error:") and key in err


@pytest.mark.parametrize("option", ["--calibration", "--accel-calibration", "--hal"])
def test_a_json_integer_beyond_the_digit_limit_is_one_line_exit_2(tmp_path, sim_csv, capsys,
                                                                  option):
    path = tmp_path / "big.json"
    path.write_text('{"hard_iron_ut": [' + "9" * 5000 + ', 0, 0]}')
    code, out, err = run(["heading", "--frame", "ned", option, str(path), str(sim_csv)], capsys)
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("ecompass: error:") and "big.json" in err


def test_no_numpy_warning_for_a_transient_far_beyond_the_run(capsys):
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code, out, err = run(["simulate", "--frame", "ned", "--motion", "handheld",
                              "--mag-transient", "1e308,1,0,0,0"], capsys)
    assert code == 0 and err == "" and len(out.splitlines()) > 1
