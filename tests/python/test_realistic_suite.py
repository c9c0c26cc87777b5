"""Suite files with realistic sensors and world:
presets, trajectories, disturbances, locations and per-scenario thresholds
as TOML fields, each bad value one line naming its field. Expected figures
come from the datasheet table (docs/presets.md), NOAA's WMM2025 test values
and the disturbances' definitions, not from the code under test."""

import json
import math
import textwrap

import c_header
import pytest
from cli_run import assert_refused, run
from generated_inputs import TOML_VALUES, check_generated, toml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ecompass.scenarios import load_suite

# NOAA WMM2025 test value: 2025.0, 65 km, 43 N 93 E: F 55626.621348 nT, I 64.1 deg
NOAA = dict(location=[43, 93, 65], date="2025-01-01", F=55.626621348, I=64.1)
# docs/presets.md, FXOS8700CQ: 4096 /g, 126 ug/sqrt(Hz); 10 /uT, 0.1 uT/sqrt(Hz)
FXOS = dict(cpg=4096.0, cpu=10.0, da=126e-6, dm=0.1, lsb_a=1 / 4096, lsb_m=0.1)

# A TOML 1.0 inline table is one line: the backslashes join the source lines.
HANDHELD = """
[[scenario]]
name = "handheld"
preset = "fxos8700cq"
motion = "handheld"
duration_s = 30
odr_hz = 50
location = [43, 93, 65]
date = 2025-01-01
thresholds = { max_heading_rms_deg = 5, max_heading_p99_deg = 15, \
max_heading_max_deg = 30, max_inclination_rms_deg = 2 }
"""

VEHICLE = """
[[scenario]]
name = "vehicle"
frame = "win8"
preset = "fxos8700cq"
motion = "vehicle"
duration_s = 60
odr_hz = 20
location = [43, 93, 65]
date = "2025-01-01"
disturbances = [{kind = "linear", start_s = 5, duration_s = 3, vector = [0.3, 0, 0]},
                {kind = "transient", start_s = 20, duration_s = 5, vector = [0, 20, 0]}]
thresholds = { max_heading_rms_deg = 5, max_heading_p99_deg = 15, \
max_heading_max_deg = 30, max_inclination_rms_deg = 2 }
"""


def _suite(tmp_path, body):
    path = tmp_path / "suite.toml"
    path.write_text(textwrap.dedent(body))
    return path


def _validate(tmp_path, capsys, body, *extra):
    code, out, err = run(["validate", "--json", "--suite", _suite(tmp_path, body), *extra], capsys)
    return code, json.loads(out), err


def test_presets_motion_and_location_fields_resolve(tmp_path):
    (s,) = load_suite(_suite(tmp_path, HANDHELD))
    assert s.field_ut == pytest.approx(NOAA["F"], abs=5e-4)
    assert s.inclination_deg == pytest.approx(NOAA["I"], abs=0.005)
    assert (s.counts_per_g, s.counts_per_ut) == (FXOS["cpg"], FXOS["cpu"])
    assert s.motion == "handheld" and s.thresholds == (
        ("max_heading_rms_deg", 5),
        ("max_heading_p99_deg", 15),
        ("max_heading_max_deg", 30),
        ("max_inclination_rms_deg", 2),
    )


def test_white_noise_of_a_preset_scenario_is_its_datasheet_figure(tmp_path):
    from ecompass.validate import white_noise

    (s,) = load_suite(_suite(tmp_path, HANDHELD))
    sa, sm = white_noise(s)
    # density at the ODR (white over the Nyquist band) and the LSB's quantisation
    assert sa == pytest.approx(math.sqrt(FXOS["da"] ** 2 * 25 + FXOS["lsb_a"] ** 2 / 12), rel=1e-9)
    assert sm == pytest.approx(math.sqrt(FXOS["dm"] ** 2 * 25 + FXOS["lsb_m"] ** 2 / 12), rel=1e-9)


def test_realistic_scenarios_meet_the_noise_implied_figure(tmp_path, capsys):
    code, rep, err = _validate(tmp_path, capsys, HANDHELD + VEHICLE)
    assert code == 0, rep
    for r in rep["scenarios"]:
        m = r["metrics"]
        # the project's eCompass against the first-order figure: within 10 %
        assert 0.9 < m["heading_rms_ratio"] < 1.1, (r["name"], m)
        assert m["expected_heading_rms_deg"] > 0.5  # the datasheet noise is not negligible
    hand, veh = rep["scenarios"]
    assert hand["metrics"]["n"] == 30 * 50 + 1 and veh["metrics"]["n"] == 60 * 20 + 1
    assert hand["thresholds"]["max_heading_rms_deg"] == 5


def test_disturbed_samples_are_counted_apart(tmp_path, capsys):
    code, rep, _ = _validate(tmp_path, capsys, VEHICLE)
    m = rep["scenarios"][0]["metrics"]
    # [5, 8] s at 20 Hz: 61 samples; the transient's (20, 25) s without its zero ends: 99
    assert m["disturbed"] == 61 + 99
    assert m["disturbed_heading_rms_deg"] > 5 * m["heading_rms_deg"]
    assert m["false_flags"] == 0


def test_a_scenarios_own_threshold_wins(tmp_path, capsys):
    tight = HANDHELD.replace("thresholds = {", "thresholds = { max_heading_rms_ratio = 0.5,")
    code, rep, _ = _validate(tmp_path, capsys, tight)
    assert code == 1 and "heading_rms_ratio" in rep["scenarios"][0]["failures"][0]
    # the global bound of 0.5 deg would fail it; its own 5 deg lets it pass
    code, rep, _ = _validate(tmp_path, capsys, HANDHELD, "--max-heading-rms-deg", "0.5")
    assert code == 0, rep["scenarios"][0]["failures"]


def test_calibration_on_a_trajectory(tmp_path, capsys):
    code, rep, _ = _validate(
        tmp_path,
        capsys,
        """
        [[scenario]]
        name = "dance"
        kind = "calibration"
        preset = "fxos8700cq"
        motion = "calibration-dance"
        duration_s = 60
        odr_hz = 20
        hard_iron_ut = [40, -20, 10]
        location = [43, 93, 65]
        date = 2025-01-01
        """,
    )
    m = rep["scenarios"][0]["metrics"]
    assert code == 0 and m["accepted"] and m["n"] == 1201 and m["motion"] == "calibration-dance"
    assert m["hard_iron_error_ut"] < 0.5


def test_a_location_outside_the_models_years_warns_once(tmp_path, capsys):
    code, rep, err = _validate(tmp_path, capsys, HANDHELD.replace("2025-01-01", "2031-01-01"))
    assert err.count("outside WMM2025") == 1 and len(err.splitlines()) == 1


BASE = '[[scenario]]\nname = "s"\n'
MOTION = BASE + 'motion = "vehicle"\nduration_s = 10\nodr_hz = 10\n'


@pytest.mark.parametrize(
    "body, fragment",
    [
        (BASE + 'preset = "nope"\n', "preset: unknown preset 'nope'"),
        (BASE + 'preset = "fxos8700cq:16g"\n', "preset: fxos8700cq has no range '16g'"),
        (BASE + 'mag_preset = "mpu6050"\n', "mag_preset: mpu6050 has no magnetometer"),
        (BASE + "preset = 5\n", "preset must be a non-empty string"),
        (BASE + 'preset = "fxos8700cq"\ncounts_per_g = 1024\n', "give preset or counts_per_g"),
        (BASE + "odr_hz = 0\n", "odr_hz must be"),
        (BASE + 'motion = "jog"\n', "motion must be one of"),
        (BASE + 'motion = "six-pose"\nduration_s = 5\n', "too short for six-pose"),
        (BASE + 'motion = "static"\nduration_s = 0.01\n', "motion of 2 samples"),
        (BASE + 'motion = "static"\nduration_s = -1\n', "duration_s must be"),
        (BASE + 'motion = "static"\nduration_s = 1e6\nodr_hz = 1000\n', "motion"),
        (BASE + 'motion = "static"\nduration_s = 0.001\nodr_hz = 2e6\n', "odr_hz must be at most"),
        (BASE + 'motion = "six-pose"\nhold_s = 2e5\nodr_hz = 0.001\n', "hold_s at most"),
        (BASE + "location = [91, 0]\n", "latitude"),
        (BASE + "location = [10]\n", "location must be"),
        (BASE + 'location = [10, "x"]\n', "location must be"),
        (BASE + 'location = [10, 0]\ndate = "2025-13-01"\n', "YYYY-MM-DD"),
        (BASE + "location = [10, 0]\ndate = 5\n", "date must be"),
        (BASE + "date = 2025-01-01\n", "date needs a location"),
        (BASE + "location = [10, 0]\nfield_ut = 40\n", "give location or field_ut"),
        (BASE + "thresholds = { max_foo = 1 }\n", "unknown threshold 'max_foo'"),
        (
            BASE + "thresholds = { max_heading_rms_ratio = -1 }\n",
            "thresholds.max_heading_rms_ratio",
        ),
        (
            BASE + "thresholds = { max_heading_rms_ratio = nan }\n",
            "thresholds.max_heading_rms_ratio",
        ),
        (BASE + "thresholds = { max_false_flags = 1.5 }\n", "thresholds.max_false_flags"),
        (
            BASE + "thresholds = { min_degenerate_flagged_pct = 101 }\n",
            "min_degenerate_flagged_pct",
        ),
        (BASE + 'thresholds = { max_heading_rms_deg = "big" }\n', "thresholds.max_heading_rms_deg"),
        (BASE + "thresholds = 3\n", "thresholds must be a table"),
        (
            BASE + 'disturbances = [{kind = "linear", start_s = 1, vector = [0, 0, 0]}]\n',
            "disturbances need a motion",
        ),
        (
            MOTION + 'disturbances = [{kind = "quake", start_s = 1, vector = [0, 0, 0]}]\n',
            "unknown kind 'quake'",
        ),
        (
            MOTION + 'disturbances = [{kind = "linear", start_s = 1}]\n',
            "disturbances[0]: needs vector",
        ),
        (
            MOTION
            + 'disturbances = [{kind = "linear", start_s = 1, vector = [0, 0, 0], colour = 1}]\n',
            "unknown field 'colour'",
        ),
        (
            MOTION + 'disturbances = [{kind = "linear", start_s = -1, vector = [0, 0, 0]}]\n',
            "start_s",
        ),
        (MOTION + 'disturbances = [{kind = "linear", start_s = 1, vector = [0, 0]}]\n', "vector"),
        (MOTION + "disturbances = 5\n", "disturbances must be a list"),
    ],
)
def test_bad_realistic_fields_are_one_line_naming_the_field(body, fragment, tmp_path, capsys):
    assert_refused(
        run(["validate", "--suite", _suite(tmp_path, body)], capsys), "suite.toml", fragment
    )


REALISTIC = {
    "preset": st.sampled_from(["fxos8700cq", "fxos8700cq:8g", "mpu6050", "nope"]),
    "accel_preset": st.sampled_from(["mpu6050:4g", "hmc5883l"]),
    "mag_preset": st.sampled_from(["ak8963", "lis3mdl:16ga", "fxos8700cq"]),
    "odr_hz": st.floats(1, 200),
    "motion": st.sampled_from(["static", "vehicle", "six-pose", "x"]),
    "duration_s": st.floats(0.01, 30),
    "hold_s": st.floats(0.1, 5),
    "location": st.lists(st.floats(-100, 100), min_size=1, max_size=4),
    "date": st.sampled_from(["2026-01-01", "2031-01-01", "2026-02-30", "soon"]),
}


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(picks=st.data())
def test_generated_realistic_suites(picks, capsys):
    """The contract (one line and exit 2, or a verdict) on drawn realistic fields."""
    fields = {k: picks.draw(v) for k, v in REALISTIC.items() if picks.draw(st.booleans())}
    for key in picks.draw(
        st.lists(st.sampled_from(sorted(REALISTIC) + ["thresholds"]), max_size=2)
    ):
        fields[key] = picks.draw(TOML_VALUES)
    lines = ["[[scenario]]", 'name = "s"', "n = 20"] + [
        f"{k} = {toml(v)}" for k, v in fields.items()
    ]
    check_generated(
        lambda src: ["validate", "--suite", str(src), "--json"],
        capsys,
        ("\n".join(lines) + "\n").encode(),
        output=False,
    )


# ---- the realistic band of the default suite ----


def test_the_bands_pinned_fields_are_wmm2025s():
    import ecompass
    from ecompass.scenarios import PLACES, PLACES_DATE

    for name, ((lat, lon), f, i) in PLACES.items():
        g = ecompass.geomag(lat, lon, date=PLACES_DATE)
        # pinned to 3 decimals: within half of the last digit
        assert abs(g.field_ut - f) <= 5e-4 + 1e-12, name
        assert abs(g.inclination_deg - i) <= 5e-4 + 1e-12, name


def test_the_default_suite_has_its_realistic_band():
    import ecompass

    band = [s for s in ecompass.default_suite() if "realistic" in s.tags]
    assert {s.motion for s in band} >= {"handheld", "vehicle"}
    assert len({s.tags[1] for s in band}) >= 2 and any(s.disturbances for s in band)
    assert all(s.preset or s.accel_preset or s.mag_preset for s in band)
    assert any(s.kind == "calibration" for s in band)
    rep = ecompass.validate(suite=band)
    assert rep.passed, rep.failures
    for r in rep.results:
        if r.kind == "ecompass":  # measured against the datasheet noise's figure
            assert 0.9 < r.metrics["heading_rms_ratio"] < 1.1, (r.name, r.metrics)


def test_the_band_fails_an_ecompass_without_tilt_compensation():
    import numpy as np

    import ecompass

    band = [
        s
        for s in ecompass.default_suite()
        if "realistic" in s.tags and s.kind == "ecompass" and s.frame == "ned"
    ]

    def flat(frame, accel, mag):  # the heading of the raw horizontal components
        return {"heading_deg": np.degrees(np.arctan2(-mag[:, 1], mag[:, 0])) % 360}

    rep = ecompass.validate(ecompass=flat, suite=band)
    assert all(not r.passed and "heading_rms_ratio" in " ".join(r.failures) for r in rep.results)


@pytest.mark.needs_cc
def test_exported_vectors_name_the_motion_and_presets(tmp_path, capsys):
    code, out, _ = run(
        ["export-vectors", "--scenario", "real-vehicle-fxos8700cq-capetown-disturbed", "--n", "4"],
        capsys,
    )
    # not "orientations uniform" for a trajectory with datasheet noise
    assert code == 0 and "motion vehicle at 20 Hz, preset fxos8700cq" in out
    assert "orientations uniform" not in out.split("*/")[0]
    # and the header compiles
    (tmp_path / "v.h").write_text(out)
    names, _ = c_header.names_defined(tmp_path / "v.h", tmp_path)
    assert "REAL_VEHICLE_FXOS8700CQ_CAPETOWN_DISTURBED_HEADING_DEG" in names
