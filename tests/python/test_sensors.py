"""Sensor error models: each term alone against its
definition (docs/simulation.md, "Sensor errors"), determinism, the default
path untouched, and the CLI's refusals. Expected values come from the
definitions, never from the code under test."""

import math
import pathlib
import re

import numpy as np
import pytest
from cli_run import assert_refused, run

import ecompass
from ecompass import SensorModel, motion, presets
from ecompass import geomag as _geomag_fn
from ecompass.budget import expected_heading_rms_deg
from ecompass.geomag import ModelValidityWarning

N = 20000


def truth(n=N, seed=3):
    return ecompass.simulate("ned", n=n, seed=seed, orientations="uniform")


def with_sensors(n=N, seed=3, **kw):
    return ecompass.simulate("ned", n=n, seed=seed, orientations="uniform", **kw)


def test_ideal_models_change_nothing():
    a = truth(500)
    b = with_sensors(500, accel_sensor=SensorModel(), mag_sensor=SensorModel())
    for name, col in a.columns().items():
        assert np.array_equal(col, b.columns()[name]), name


def test_orientations_do_not_depend_on_sensor_errors():
    a = truth(300)
    b = with_sensors(300, accel_sensor=SensorModel(noise_rms=0.01, bias_walk=0.001, odr_hz=50))
    assert np.array_equal(a.roll_deg, b.roll_deg) and np.array_equal(a.yaw_deg, b.yaw_deg)
    c = with_sensors(300, accel_sensor=SensorModel(noise_rms=0.01, bias_walk=0.001, odr_hz=50))
    assert np.array_equal(b.accel_g, c.accel_g)  # deterministic per seed
    d = with_sensors(300, seed=4, accel_sensor=SensorModel(noise_rms=0.01))
    assert not np.array_equal(b.accel_g[:, 0] - a.accel_g[:, 0], d.accel_g[:, 0])


def test_bias_recovered_by_averaging():
    bias = np.array([0.02, -0.01, 0.005])
    sigma = 0.003
    a, b = truth(), with_sensors(accel_sensor=SensorModel(bias=bias, noise_rms=sigma))
    mean = (b.accel_g.astype(float) - a.accel_g).mean(axis=0)
    assert np.all(np.abs(mean - bias) < 5 * sigma / math.sqrt(N) + 1e-7), mean


def test_scale_recovered_by_averaging():
    s = np.array([0.03, -0.02, 0.01])
    sigma = 0.3
    a, b = truth(), with_sensors(mag_sensor=SensorModel(scale_error=s, noise_rms=sigma))
    x, y = a.mag_ut.astype(float), b.mag_ut.astype(float)
    gain = (x * y).sum(axis=0) / (x * x).sum(axis=0)
    bound = 5 * sigma / math.sqrt((x * x).sum(axis=0).min())
    assert np.all(np.abs(gain - (1 + s)) < bound), gain


def test_misalignment_by_regression():
    m = np.array([[1.0, 0.01, -0.02], [0.015, 0.995, 0.005], [-0.01, 0.02, 1.002]])
    a, b = truth(), with_sensors(mag_sensor=SensorModel(misalignment=m, noise_rms=0.1))
    coef, *_ = np.linalg.lstsq(a.mag_ut.astype(float), b.mag_ut.astype(float), rcond=None)
    # y = M x: the least-squares coefficients are M transposed; se ~ 0.1 / (29 * 141)
    assert np.max(np.abs(coef.T - m)) < 5 * 0.1 / (a.mag_ut.std() * math.sqrt(N)), coef.T


def test_noise_rms_within_chi_square_bounds():
    sigma = 0.004
    a, b = truth(), with_sensors(accel_sensor=SensorModel(noise_rms=sigma))
    var = ((b.accel_g.astype(float) - a.accel_g) ** 2).mean()
    rel_sd = math.sqrt(2 / (3 * N))
    assert abs(var / sigma**2 - 1) < 5 * rel_sd, var
    assert np.array_equal(a.mag_ut, b.mag_ut)


def test_noise_density_from_the_spectrum():
    """One-sided PSD of white noise of density d is d^2 at every frequency."""
    odr, density, seg = 200.0, 150e-6, 256  # 150 ug/sqrt(Hz)
    n = seg * 64
    zero = np.zeros(n)
    b = ecompass.simulate(
        "ned",
        roll_deg=zero,
        pitch_deg=zero,
        yaw_deg=zero,
        seed=9,
        accel_sensor=SensorModel(noise_density=density, odr_hz=odr),
    )
    e = b.accel_g.astype(float) - np.array([0.0, 0.0, 1.0])
    segs = e.T.reshape(3, -1, seg)
    spec = np.abs(np.fft.rfft(segs, axis=2)) ** 2 * 2 / (odr * seg)
    psd = spec[:, :, 1:-1].mean()  # leave out DC and Nyquist (one-sided factor differs)
    # 3 * 64 * 127 chi-square(2) bins: relative sd 1 / sqrt(24384) = 0.64 %
    assert abs(psd / density**2 - 1) < 5 * 0.0064, psd / density**2
    rms = e.std()
    assert abs(rms / (density * math.sqrt(odr / 2)) - 1) < 5 * math.sqrt(2 / (3 * n))


def test_saturation_at_the_range_flagged():
    a = truth()
    b = with_sensors(mag_sensor=SensorModel(range=40.0))
    assert np.abs(b.mag_ut).max() == np.float32(40.0)
    over = np.any(np.abs(a.mag_ut) > 40.0, axis=1)
    assert over.any() and not over.all()
    assert np.array_equal(b.saturated, over)
    clipped = np.abs(a.mag_ut) > 40.0
    assert np.all(b.mag_ut[clipped] == np.sign(a.mag_ut[clipped]) * np.float32(40.0))
    assert np.array_equal(b.mag_ut[~clipped], a.mag_ut[~clipped])


def test_quantisation_step_is_the_lsb():
    lsb = 0.15
    a, b = truth(), with_sensors(mag_sensor=SensorModel(lsb=lsb))
    steps = b.mag_ut.astype(float) / lsb
    assert np.max(np.abs(steps - np.rint(steps))) < 1e-3
    err = b.mag_ut.astype(float) - a.mag_ut
    assert np.abs(err).max() <= lsb / 2 * (1 + 1e-4)
    # error uniform over one LSB: variance lsb^2 / 12
    assert abs(err.var() / (lsb**2 / 12) - 1) < 0.03
    assert np.min(np.diff(np.unique(b.mag_ut[:, 0]))) == pytest.approx(lsb, rel=1e-4)


def test_bias_walk_variance_grows_linearly():
    q, odr, k = 0.002, 100.0, 400  # 0.002 g/sqrt(s): step q / sqrt(odr)
    zero = np.zeros(k)
    ends = []
    for seed in range(300):
        b = ecompass.simulate(
            "ned",
            roll_deg=zero,
            pitch_deg=zero,
            yaw_deg=zero,
            seed=seed,
            accel_sensor=SensorModel(bias_walk=q, odr_hz=odr),
        )
        ends.append(b.accel_g[-1].astype(float) - [0, 0, 1])
        ends.append(b.accel_g[k // 4 - 1].astype(float) - [0, 0, 1])
    ends = np.array(ends)
    var_end, var_quarter = ends[0::2].var(), ends[1::2].var()
    expect = q**2 * k / odr  # q^2 t at t = k / odr
    rel = 5 * math.sqrt(2 / 900)
    assert abs(var_end / expect - 1) < rel and abs(4 * var_quarter / expect - 1) < rel


def test_counts_use_the_sensitivity():
    b = with_sensors(2000, counts_per_ut=6.6, mag_sensor=SensorModel(bias=(3, -2, 1)))
    expect = np.clip(np.rint(b.mag_ut.astype(np.float32) * np.float32(6.6)), -32768, 32767)
    assert np.array_equal(b.mag_counts, expect.astype(np.int16))


@pytest.mark.parametrize(
    "kw, fragment",
    [
        (dict(noise_density=-1.0, odr_hz=100), "noise_density"),
        (dict(noise_density=float("nan"), odr_hz=100), "noise_density"),
        (dict(noise_density=1e-4), "odr_hz"),
        (dict(noise_rms=-0.1), "noise"),
        (dict(scale_error=(0, -1, 0)), "scale_error"),
        (dict(range=-1.0), "range"),
        (dict(bias=(1, 2)), "bias"),
        (dict(misalignment=[[1, 0], [0, 1]]), "misalignment"),
        (dict(bias_walk=float("inf"), odr_hz=10), "bias_walk"),
    ],
)
def test_bad_models_refused(kw, fragment):
    with pytest.raises(ecompass.InputError, match=fragment):
        ecompass.simulate("ned", n=3, accel_sensor=SensorModel(**kw))


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--accel-noise-density", "-1"], "--accel-noise-density"),
        (["--mag-noise-density", "nan"], "--mag-noise-density"),
        (["--mag-noise-density", "inf"], "--mag-noise-density"),
        (["--odr-hz", "0", "--accel-noise-density", "5"], "--odr-hz"),
        (["--accel-scale-error", "0,-1,0"], "--accel-scale-error"),
        (["--mag-bias-ut", "1,2"], "--mag-bias-ut"),
        (["--mag-misalignment", "1,0,0"], "--mag-misalignment"),
        (["--accel-range-g", "-2"], "--accel-range-g"),
        (["--preset", "nosuchpart"], "unknown preset"),
        (["--mag-preset", "lis3mdl:3ga"], "no range"),
        (["--accel-preset", "lis3mdl"], "no accelerometer"),
        (["--mag-preset", "mpu6050"], "no magnetometer"),
    ],
)
def test_cli_refuses_bad_sensor_options_and_presets(extra, fragment, capsys, tmp_path):
    out = tmp_path / "o.csv"
    assert_refused(
        run(["simulate", "--frame", "ned", "--n", 5, "-o", out, *extra], capsys), fragment
    )
    assert not out.exists()


def test_cli_sensor_options_reach_the_readings(capsys, tmp_path):
    plain, noisy = tmp_path / "a.csv", tmp_path / "b.csv"
    assert run(["simulate", "--frame", "ned", "--n", 2000, "-o", plain], capsys)[0] == 0
    assert (
        run(
            [
                "simulate",
                "--frame",
                "ned",
                "--n",
                2000,
                "-o",
                noisy,
                "--accel-bias-g",
                "-0.01,0,0.02",
                "--mag-range-ut",
                "45",
                "--mag-noise-density",
                "0.1",
                "--odr-hz",
                "50",
            ],
            capsys,
        )[0]
        == 0
    )
    a = np.genfromtxt(plain, delimiter=",", names=True)
    b = np.genfromtxt(noisy, delimiter=",", names=True)
    d = b["accel_x_g"] - a["accel_x_g"]
    assert np.allclose(d, -0.01, atol=1e-6)
    assert np.abs(b["mag_x_ut"]).max() == pytest.approx(45.0)
    resid = (b["mag_z_ut"] - a["mag_z_ut"])[np.abs(a["mag_z_ut"]) < 44]
    assert abs(resid.std() / (0.1 * math.sqrt(25)) - 1) < 0.1


# ---- presets ----

DOC_ROWS = [
    r
    for r in (pathlib.Path(__file__).parents[2] / "docs" / "presets.md")
    .read_text(encoding="utf-8")
    .splitlines()
    if re.match(r"^\| [a-z0-9]+ \| (accel|mag) \|", r)
]


CITED = r"Rev|revision|MS\d|0150|DS0|commit [0-9a-f]{7}"


def _cells(row):
    return [c.strip() for c in row.strip().strip("|").split("|")]


def _num(cell, unit):
    cell = cell.strip()
    if cell == "–":
        return None
    m = re.fullmatch(r"±?([0-9.]+) ?" + unit, cell)
    assert m, (cell, unit)
    return float(m.group(1))


def test_docs_table_covers_every_preset_range():
    listed = {tuple(_cells(r)[:3]) for r in DOC_ROWS}
    ours = {
        (p.name, kind, rname)
        for p in presets.PRESETS.values()
        for kind in ("accel", "mag")
        for rname in getattr(p, kind)
    }
    assert listed == ours


@pytest.mark.parametrize("row", DOC_ROWS, ids=lambda r: "-".join(_cells(r)[:3]))
def test_preset_matches_the_docs_table(row):
    name, kind, rname, fs, cpu, noise, source = _cells(row)
    r = getattr(presets.PRESETS[name], kind)[rname]
    unit = "g" if kind == "accel" else "µT"
    assert r.full_scale == _num(fs, unit)
    assert r.counts_per_unit == pytest.approx(_num(cpu, "/" + unit), rel=1e-5)
    expect_noise = _num(noise, "µg/√Hz" if kind == "accel" else "µT/√Hz")
    got = None if r.noise_density is None else r.noise_density * (1e6 if kind == "accel" else 1)
    assert got == (None if expect_noise is None else pytest.approx(expect_noise))
    # the table cites a datasheet (a revision or document number) or, for a figure
    # only a driver gives, the driver's commit; and the same in the code
    assert source.startswith("as above") or re.search(CITED, source)
    assert re.search(CITED, presets.PRESETS[name].source)


LSB_UNITS = {"mg": ("accel", 1e-3), "mgauss": ("mag", 0.1)}  # in g, in uT


@pytest.mark.parametrize(
    "row",
    [r for r in DOC_ROWS if re.search(r"m(g|gauss)/LSB", r)],
    ids=lambda r: "-".join(_cells(r)[:3]),
)
def test_preset_counts_are_the_lsb_the_docs_quote(row):
    # a row quoting the source's mg/LSB or mgauss/LSB has counts whose inverse is
    # that figure to its printed precision
    name, kind, rname, *_, source = _cells(row)
    lsbs = re.findall(r"([0-9.]+) (mg|mgauss)/LSB", source)
    assert len(lsbs) == 1
    value, unit = lsbs[0]
    assert LSB_UNITS[unit][0] == kind
    r = getattr(presets.PRESETS[name], kind)[rname]
    decimals = len(value.partition(".")[2])
    assert round(1.0 / (r.counts_per_unit * LSB_UNITS[unit][1]), decimals) == float(value)


@pytest.mark.parametrize(
    "row",
    [r for r in DOC_ROWS if re.search(r"(LSB|counts)/gauss", r)],
    ids=lambda r: "-".join(_cells(r)[:3]),
)
def test_preset_counts_are_the_counts_per_gauss_the_docs_quote(row):
    name, kind, rname, *_, source = _cells(row)
    quoted = re.findall(r"([0-9]+) (?:LSB|counts)/gauss", source)
    assert kind == "mag" and len(quoted) == 1
    r = getattr(presets.PRESETS[name], kind)[rname]
    assert r.counts_per_unit * 100.0 == pytest.approx(float(quoted[0]), rel=1e-12)


def test_mmc5983ma_counts_clip_before_its_range():
    # docs/presets.md: int16 counts at 163.84 counts/uT clip (flagged) at +-200 uT,
    # while the float readings keep the part's +-800 uT
    kw = presets.simulate_kwargs(mag_preset="mmc5983ma")
    sim = ecompass.simulate("ned", n=400, seed=3, field_ut=300.0, **kw)
    assert np.abs(sim.mag_counts).max() == 32767 and sim.saturated.any()
    assert 250.0 < np.abs(sim.mag_ut).max() <= 300.0 + 1e-3


def test_preset_sets_counts_range_and_noise():
    zero = np.zeros(4000)
    kw = presets.simulate_kwargs(preset="mpu6050:2g", odr_hz=100.0)
    sim = ecompass.simulate("ned", roll_deg=zero, pitch_deg=zero, yaw_deg=zero, seed=2, **kw)
    # 16384 counts/g: 1 g on z is 16384 counts; the float reading is quantised to 1/16384 g
    assert (
        abs(sim.accel_counts[:, 2].astype(float).mean() - 16384)
        < 5 * 400e-6 * 16384 * math.sqrt(50) / math.sqrt(4000) + 1
    )
    steps = sim.accel_g.astype(float) * 16384
    assert np.max(np.abs(steps - np.rint(steps))) < 1e-3
    sd = (sim.accel_g[:, 0].astype(float)).std()
    assert abs(sd / (400e-6 * math.sqrt(50)) - 1) < 0.1
    hot = presets.simulate_kwargs(mag_preset="hmc5883l:0.88ga")
    big = ecompass.simulate("ned", n=500, seed=1, field_ut=120.0, **hot)
    assert np.abs(big.mag_ut).max() == pytest.approx(88.0) and big.saturated.any()
    assert hot["counts_per_ut"] == pytest.approx(13.7)


def test_cli_presets_lists_every_part(capsys):
    code, out, err = run(["presets"], capsys)
    assert code == 0 and err == ""
    for name, part in presets.PRESETS.items():
        assert name in out and part.source in out


# ---- the geomagnetic field ----

# NOAA's official WMM2025 test values (WMM2025_TestValues.txt in NCEI's
# WMM2025COF.zip): decimal year, height km (WGS 84), lat, lon, D deg, I deg,
# H, X, Y, Z, F nT. Transcribed from two independent public copies of the
# file, which agree where they overlap (43 N 93 E and 33 S 109 E). The
# technical report's own table was not found; docs/references.md section 5's Seattle value
# has no coordinates, so it is not used.
NOAA_WMM2025 = [
    (
        2025.0,
        28,
        89,
        -121,
        -99.77,
        88.47,
        1504.298146,
        -255.388723,
        -1482.460628,
        56194.288771,
        56214.419888,
    ),
    (
        2025.0,
        48,
        80,
        -96,
        -29.91,
        87.77,
        2164.285547,
        1875.98228,
        -1079.269389,
        55623.044051,
        55665.134163,
    ),
    (
        2025.0,
        54,
        82,
        87,
        54.89,
        87.68,
        2302.427342,
        1324.336929,
        1883.42862,
        56740.772059,
        56787.4668,
    ),
    (
        2025.0,
        65,
        43,
        93,
        0.5,
        64.1,
        24300.764692,
        24299.852822,
        210.517066,
        50037.923998,
        55626.621348,
    ),
    (
        2025.0,
        51,
        -33,
        109,
        -5.49,
        -67.5,
        21838.046477,
        21737.778822,
        -2090.274098,
        -52710.00392,
        57054.752538,
    ),
    (
        2025.0,
        39,
        -59,
        -8,
        -15.75,
        -58.55,
        14918.115796,
        14358.095523,
        -4049.10754,
        -24389.086374,
        28589.818346,
    ),
    (
        2025.0,
        3,
        -50,
        -103,
        27.96,
        -54.89,
        22106.041373,
        19526.532799,
        10362.99098,
        -31437.562789,
        38431.724126,
    ),
    (
        2025.0,
        94,
        -29,
        -110,
        15.74,
        -38.25,
        24181.990098,
        23275.47108,
        6559.046509,
        -19063.605287,
        30792.688931,
    ),
    (
        2025.0,
        66,
        14,
        143,
        -0.19,
        12.82,
        35003.635649,
        35003.441364,
        -116.624818,
        7966.315182,
        35898.700342,
    ),
    (
        2025.0,
        18,
        0,
        21,
        1.29,
        -26.06,
        29282.246275,
        29274.811882,
        659.800118,
        -14316.72254,
        32594.761714,
    ),
    (
        2025.5,
        6,
        -36,
        -137,
        20.28,
        -52.11,
        25353.230658,
        23781.930678,
        8786.698927,
        -32577.518648,
        41280.516301,
    ),
    (
        2025.5,
        50,
        -81,
        -67,
        28.13,
        -67.61,
        18292.84272,
        16132.682326,
        8623.494405,
        -44412.283868,
        48032.062762,
    ),
    (
        2026.0,
        74,
        -57,
        3,
        -22.51,
        -58.65,
        14362.206593,
        13268.119649,
        -5498.179626,
        -23576.062921,
        27606.226129,
    ),
    (
        2026.0,
        46,
        -24,
        -122,
        14.01,
        -34.17,
        26638.50009,
        25846.118652,
        6448.863284,
        -18080.399376,
        32194.883578,
    ),
    (
        2026.5,
        43,
        17,
        52,
        1.19,
        23.95,
        36002.676553,
        35994.907968,
        747.876551,
        15990.895993,
        39394.180708,
    ),
    (
        2027.0,
        44,
        -43,
        -111,
        24.31,
        -52.57,
        22462.470699,
        20471.522067,
        9245.50562,
        -29347.556906,
        36957.295441,
    ),
]


@pytest.mark.parametrize("row", NOAA_WMM2025, ids=lambda r: f"{r[0]}-{r[2]}-{r[3]}")
def test_wmm2025_against_noaa_test_values(row):
    year, alt, lat, lon, d, i, h, x, y, z, f = row
    g = _geomag_fn(lat, lon, alt_km=alt, date=year)
    # D and I are printed to 0.01 deg: within half of it. The nT columns are
    # printed to 1e-6 nT; pygeomag agrees to 3e-4 nT (measured), bound 1e-3.
    assert abs(g.declination_deg - d) <= 0.005 + 1e-9
    assert abs(g.inclination_deg - i) <= 0.005 + 1e-9
    for got, want in (
        (g.field_ut, f),
        (g.horizontal_ut, h),
        (g.ned_ut[0], x),
        (g.ned_ut[1], y),
        (g.ned_ut[2], z),
    ):
        assert abs(got * 1000 - want) < 1e-3
    assert g.valid


def test_geomag_dates_and_bad_input():
    a = _geomag_fn(52.2, 0.12, date="2026-01-01")
    assert a.decimal_year == 2026.0
    import datetime

    assert _geomag_fn(52.2, 0.12, date=datetime.date(2026, 1, 1)) == a
    with pytest.warns(ModelValidityWarning, match="outside WMM2025"):
        assert not _geomag_fn(52.2, 0.12, date="2031-01-01").valid
    for kw, frag in (
        (dict(lat_deg=90.5, lon_deg=0), "latitude"),
        (dict(lat_deg=float("nan"), lon_deg=0), "latitude"),
        (dict(lat_deg=0, lon_deg=0, alt_km=900), "altitude"),
        (dict(lat_deg=0, lon_deg=0, date="2026-02-30"), "YYYY-MM-DD"),
        (dict(lat_deg=0, lon_deg=0, date="26/01/01"), "YYYY-MM-DD"),
    ):
        with pytest.raises(ecompass.InputError, match=frag):
            _geomag_fn(**kw)


@pytest.mark.parametrize(
    "date", ["20260101", "2026-W01-1", "2026-1-01", "2026-01-1", "\u0662\u0660\u0662\u0666-01-01"]
)
def test_geomag_dates_are_yyyy_mm_dd_alone_on_every_python(date):
    # Python 3.11's date.fromisoformat also reads the basic and week forms;
    # 3.10's does not: the accepted dates must not depend on the version.
    with pytest.raises(ecompass.InputError, match="YYYY-MM-DD"):
        _geomag_fn(0, 0, date=date)


def test_geomag_without_pygeomag_is_one_clear_error(monkeypatch):
    import builtins

    import ecompass.geomag as _mod  # noqa: F401 (the module, for its cache)

    mod = __import__("sys").modules["ecompass.geomag"]
    monkeypatch.setattr(mod, "_MODEL_CACHE", [])
    real_import = builtins.__import__

    def no_pygeomag(name, *a, **kw):
        if name == "pygeomag":
            raise ImportError(name)
        return real_import(name, *a, **kw)

    monkeypatch.setattr(builtins, "__import__", no_pygeomag)
    with pytest.raises(ecompass.InputError, match=r"pip install 'ecompass\[geo\]'"):
        _geomag_fn(10, 10, date=2026.0)


def test_cli_location_sets_field_and_declination(capsys, tmp_path):
    out, head = tmp_path / "s.csv", tmp_path / "h.csv"
    g = _geomag_fn(52.2, 0.12, date="2026-06-01")
    assert (
        run(
            [
                "simulate",
                "--frame",
                "ned",
                "--n",
                50,
                "--location",
                "52.2,0.12",
                "--date",
                "2026-06-01",
                "-o",
                out,
            ],
            capsys,
        )[0]
        == 0
    )
    sim = np.genfromtxt(out, delimiter=",", names=True)
    mag = np.stack([sim["mag_x_ut"], sim["mag_y_ut"], sim["mag_z_ut"]], axis=1)
    acc = np.stack([sim["accel_x_g"], sim["accel_y_g"], sim["accel_z_g"]], axis=1)
    assert np.allclose(np.linalg.norm(mag, axis=1), g.field_ut, rtol=1e-5)
    dip = np.degrees(
        np.arcsin(
            np.sum(mag * acc, axis=1) / (np.linalg.norm(mag, axis=1) * np.linalg.norm(acc, axis=1))
        )
    )
    assert np.allclose(dip, g.inclination_deg, atol=1e-3)
    assert (
        run(
            [
                "heading",
                "--frame",
                "ned",
                "--location",
                "52.2,0.12",
                "--date",
                "2026-06-01",
                out,
                "-o",
                head,
            ],
            capsys,
        )[0]
        == 0
    )
    h = np.genfromtxt(head, delimiter=",", names=True)
    diff = (h["true_heading_deg"] - h["heading_deg"] - g.declination_deg + 180) % 360 - 180
    assert np.max(np.abs(diff)) < 1e-3


def test_cli_date_outside_validity_warns_one_line(capsys, tmp_path):
    code, _, err = run(
        [
            "simulate",
            "--frame",
            "ned",
            "--n",
            3,
            "--location",
            "10,10",
            "--date",
            "2031-01-01",
            "-o",
            tmp_path / "o.csv",
        ],
        capsys,
    )
    assert code == 0 and len(err.splitlines()) == 1 and "outside WMM2025" in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["simulate", "--frame", "ned", "--n", 3, "--location", "91,0"], "latitude"),
        (["simulate", "--frame", "ned", "--n", 3, "--location", "-90.5,0"], "latitude"),
        (
            ["simulate", "--frame", "ned", "--n", 3, "--location", "52,0", "--date", "2026-13-01"],
            "--date",
        ),
        (["simulate", "--frame", "ned", "--n", 3, "--location", "52"], "LAT,LON"),
        (["simulate", "--frame", "ned", "--n", 3, "--date", "2026-01-01"], "--location"),
        (["simulate", "--frame", "ned", "--n", 3, "--location", "52,0,900"], "altitude"),
    ],
)
def test_cli_refuses_bad_locations(argv, fragment, capsys, tmp_path):
    out = tmp_path / "o.csv"
    assert_refused(run([*argv, "-o", out], capsys), fragment)
    assert not out.exists()


# ---- motion as time series ----


def _triad(u, v, ru, rv):
    """Rotations R (reference -> body) with R ru = u, R rv ~ v (double, independent)."""

    def basis(a, b):
        e1 = a / np.linalg.norm(a, axis=-1, keepdims=True)
        e2 = np.cross(a, b)
        e2 /= np.linalg.norm(e2, axis=-1, keepdims=True)
        return np.stack([e1, e2, np.cross(e1, e2)], -1)

    return basis(u, v) @ np.swapaxes(
        basis(np.broadcast_to(ru, u.shape), np.broadcast_to(rv, v.shape)), -1, -2
    )


def _angle_of(m):
    """Rotation angles, deg, through atan2 (arccos of the trace turns float32
    rounding of 1e-7 into 0.02 deg near zero)."""
    v = np.stack(
        [m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]], -1
    )
    return np.degrees(np.arctan2(np.linalg.norm(v, axis=-1), np.trace(m, axis1=-2, axis2=-1) - 1))


@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
@pytest.mark.parametrize("kind", motion.KINDS)
def test_angular_rate_matches_the_orientation_sequence(kind, frame):
    tr = motion.trajectory(kind, duration_s=40, odr_hz=50, seed=3, frame=frame)
    sim = ecompass.simulate(
        frame, roll_deg=tr.roll_deg, pitch_deg=tr.pitch_deg, yaw_deg=tr.yaw_deg, inclination_deg=50
    )
    g = np.array([0, 0, 1.0]) if frame != "win8" else np.array([0, 0, -1.0])
    c, s = math.cos(math.radians(50)), math.sin(math.radians(50))
    b = np.array([c, 0, s]) if frame == "ned" else np.array([0, c, -s])
    r = _triad(sim.accel_g.astype(float), sim.mag_ut.astype(float) / 50, g, b)
    # the simulated orientations are the trajectory's rotations (float32 readings)
    assert np.max(_angle_of(r @ np.swapaxes(tr.rotation, -1, -2))) < 0.01
    # finite differences of the simulated readings: R_{k+1} R_k^T = exp(-[w dt]x)
    step = r[1:] @ np.swapaxes(r[:-1], -1, -2)
    w = (
        np.stack(
            [
                step[:, 1, 2] - step[:, 2, 1],
                step[:, 2, 0] - step[:, 0, 2],
                step[:, 0, 1] - step[:, 1, 0],
            ],
            -1,
        )
        / 2
        * tr.odr_hz
    )
    err = np.degrees(w) - tr.rate_dps[:-1]
    # small-angle sin(|w| dt) ~ |w| dt: relative (|w| dt)^2 / 6, plus float32 noise
    bound = 0.05 + np.abs(tr.rate_dps[:-1]) * (np.radians(np.abs(tr.rate_dps[:-1])) / 50) ** 2 / 3
    assert np.all(np.abs(err) <= bound), np.max(np.abs(err))
    assert np.array_equal(tr.t_s, np.arange(len(tr)) / 50.0)


def test_vehicle_never_upside_down_and_handheld_tilt():
    for seed in range(5):
        v = motion.trajectory("vehicle", duration_s=120, odr_hz=20, seed=seed)
        assert np.degrees(np.arccos(v.rotation[:, 2, 2])).max() < 10.0
        h = motion.trajectory("handheld", duration_s=120, odr_hz=20, seed=seed)
        tilt = np.degrees(np.arccos(h.rotation[:, 2, 2]))
        assert 40.0 < tilt.max() <= 75.0  # "tilt up to about 75 deg"
        assert np.ptp(np.unwrap(np.radians(h.yaw_deg))) > 0.5  # it turns


def test_calibration_dance_covers_the_sphere():
    tr = motion.trajectory("calibration-dance", duration_s=60, odr_hz=25, seed=4)
    d = tr.rotation[:, :, 2]  # body direction of the reference vertical
    # 24 equal-area regions: 4 bands equal in z, 6 longitude sectors
    band = np.minimum(((d[:, 2] + 1) / 0.5).astype(int), 3)
    sector = np.minimum(((np.arctan2(d[:, 1], d[:, 0]) + np.pi) / (np.pi / 3)).astype(int), 5)
    assert len(set(zip(band, sector, strict=True))) >= 0.9 * 24


def test_six_pose_holds_each_axis_down():
    hold, odr = 3.0, 50
    tr = motion.trajectory("six-pose", duration_s=6 * (hold + 1), odr_hz=odr, seed=0, hold_s=hold)
    d = tr.rotation[:, :, 2]
    for axis in np.vstack([np.eye(3), -np.eye(3)]):
        held = np.degrees(np.arccos(np.clip(d @ axis, -1, 1))) < 1.0
        assert held.sum() >= hold * odr
    # the turns are turns: at most 180 deg in 1 s, no jump between samples
    # (x down to x up is 180 deg: its axis must not come out as zero, with
    # the device jumping over in one sample at the end of the turn)
    steps = _angle_of(tr.rotation[1:] @ np.swapaxes(tr.rotation[:-1], -1, -2))
    assert steps.max() <= 180.0 / odr + 0.01
    turned = np.degrees(np.arccos(np.clip(d[:-1] @ [1, 0, 0], -1, 1)))
    assert np.ptp(turned[: int(2 * (hold + 1) * odr)]) > 179.0  # x down, then x up


def test_motion_is_deterministic_per_seed_and_refuses_bad_input():
    a = motion.trajectory("handheld", duration_s=10, odr_hz=50, seed=8)
    b = motion.trajectory("handheld", duration_s=10, odr_hz=50, seed=8)
    c = motion.trajectory("handheld", duration_s=10, odr_hz=50, seed=9)
    assert np.array_equal(a.roll_deg, b.roll_deg) and np.array_equal(a.rate_dps, b.rate_dps)
    assert not np.array_equal(a.roll_deg, c.roll_deg)
    for kw, frag in (
        (dict(kind="handheld", duration_s=0.01, odr_hz=50), "too short"),
        (dict(kind="six-pose", duration_s=5, odr_hz=50), "too short"),
        (dict(kind="walk", duration_s=5, odr_hz=50), "unknown kind"),
        (dict(kind="vehicle", duration_s=5, odr_hz=float("nan")), "odr_hz"),
        (dict(kind="vehicle", duration_s=-1, odr_hz=10), "duration_s"),
    ):
        with pytest.raises(ecompass.InputError, match=frag):
            motion.trajectory(**kw)


def test_cli_motion_writes_time_and_the_trajectory(capsys, tmp_path):
    out = tmp_path / "m.csv"
    assert (
        run(
            [
                "simulate",
                "--frame",
                "android",
                "--motion",
                "vehicle",
                "--duration-s",
                30,
                "--odr-hz",
                10,
                "--seed",
                5,
                "-o",
                out,
            ],
            capsys,
        )[0]
        == 0
    )
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data.dtype.names[0] == "t_s"
    assert np.allclose(data["t_s"], np.arange(301) / 10.0)
    tr = motion.trajectory("vehicle", duration_s=30, odr_hz=10, seed=5, frame="android")
    assert np.allclose(data["yaw_deg"], tr.yaw_deg.astype(np.float32), atol=1e-4)
    head = tmp_path / "h.csv"
    assert run(["heading", "--frame", "android", out, "-o", head], capsys)[0] == 0


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--motion", "handheld", "--duration-s", "0.001"], "too short"),
        (["--motion", "six-pose", "--duration-s", "5"], "too short"),
        (["--motion", "walk"], "--motion"),
        (["--motion", "vehicle", "--duration-s", "nan"], "--duration-s"),
        (["--motion", "vehicle", "--n", "5"], "not allowed"),
        # a duration is no rate (the message once said "a finite rate > 0 Hz")
        (
            ["--motion", "vehicle", "--duration-s", "-1"],
            "--duration-s: expected a finite number > 0",
        ),
        (["--motion", "six-pose", "--hold-s", "0"], "--hold-s: expected a finite number > 0"),
    ],
)
def test_cli_refuses_bad_motion(extra, fragment, capsys, tmp_path):
    out = tmp_path / "o.csv"
    argv = ["simulate", "--frame", "ned", *extra, "-o", out]
    assert_refused(run(argv, capsys), fragment)
    assert not out.exists()


# ---- expected-from-noise heading figure ----


def _mc_heading_rms(sa, sm, field, dip, pitch, yaw, n=20000, seed=1, roll=10.0):
    z = np.zeros(n)
    yaws = z + yaw if yaw is not None else np.random.default_rng(seed).uniform(0, 360, n)
    s = ecompass.simulate(
        "ned",
        roll_deg=z + roll,
        pitch_deg=z + pitch,
        yaw_deg=yaws,
        field_ut=field,
        inclination_deg=dip,
        accel_noise_g=sa,
        mag_noise_ut=sm,
        seed=seed,
    )
    a = ecompass.attitude("ned", s.accel_g, s.mag_ut)
    err = (np.asarray(a.heading_deg, float) - yaws + 180) % 360 - 180
    return float(np.sqrt(np.mean(err**2)))


@pytest.mark.parametrize(
    "sa, sm, field, dip, pitch, yaw",
    [
        (0.003, 0.0, 50, 66, 0, 30),  # accelerometer alone, level: sigma_a tan(delta)
        (0.0, 0.3, 50, 66, 0, 30),  # magnetometer alone: sigma_m / (B cos delta)
        (0.003, 0.0, 50, 66, 40, 0),  # tilt towards north adds to tan(delta)
        (0.003, 0.0, 50, 66, 40, 180),  # and subtracts facing south
        (0.003, 0.3, 50, 66, 30, 90),  # the TOML example, tilted
        (0.003, 0.3, 50, 66, 30, None),  # averaged over headings
        (0.01, 0.5, 25, -30, -50, 250),  # southern hemisphere, weak field
    ],
)
def test_expected_from_noise_matches_monte_carlo(sa, sm, field, dip, pitch, yaw):
    expect = expected_heading_rms_deg(
        sa, sm, field_ut=field, inclination_deg=dip, axis_elevation_deg=pitch, heading_deg=yaw
    )
    got = _mc_heading_rms(sa, sm, field, dip, pitch, yaw)
    assert abs(got / expect - 1) < 0.10, (got, expect)


def test_expected_from_noise_refuses_bad_input():
    for kw in (
        dict(accel_noise_g=-1, mag_noise_ut=0),
        dict(accel_noise_g=float("nan"), mag_noise_ut=0),
        dict(accel_noise_g=0, mag_noise_ut=0, inclination_deg=90),
    ):
        args = dict(field_ut=50, inclination_deg=60)
        args.update(kw)
        with pytest.raises(ecompass.InputError):
            expected_heading_rms_deg(args.pop("accel_noise_g"), args.pop("mag_noise_ut"), **args)


def test_disturbances_are_added_as_defined_and_flagged():
    tr = motion.trajectory("vehicle", duration_s=30, odr_hz=10, seed=2)
    plain = motion.simulate(tr)
    D = motion.Disturbance
    sim = motion.simulate(
        tr,
        disturbances=[
            D("linear", 5.0, (0.3, 0.0, 0.0), duration_s=2.0),
            D("transient", 10.0, (0.0, 20.0, 0.0), duration_s=4.0),
            D("hard-iron-step", 20.0, (5.0, -3.0, 1.0)),
        ],
    )
    t = tr.t_s
    rt = np.swapaxes(tr.rotation, -1, -2)  # body -> reference
    dacc = np.einsum("nij,nj->ni", rt, sim.accel_g.astype(float) - plain.accel_g)
    lin = (t >= 5) & (t <= 7)
    assert np.allclose(dacc[lin], [0.3, 0, 0], atol=1e-6) and np.allclose(dacc[~lin], 0, atol=1e-6)
    dmag = sim.mag_ut.astype(float) - plain.mag_ut
    step = t >= 20
    transient_ref = np.einsum("nij,nj->ni", rt, dmag - np.where(step[:, None], [5.0, -3.0, 1.0], 0))
    prof = np.where((t >= 10) & (t <= 14), 0.5 - 0.5 * np.cos(2 * np.pi * (t - 10) / 4), 0)
    assert np.allclose(transient_ref, prof[:, None] * [0, 20.0, 0], atol=1e-4)
    expect = (
        (lin * motion.LINEAR_ACCEL)
        | ((prof != 0) * motion.MAG_TRANSIENT)
        | (step * motion.HARD_IRON_STEP)
    )
    assert np.array_equal(sim.disturbed, expect.astype(np.uint8))
    assert np.array_equal(sim.mag_counts, np.rint(sim.mag_ut * np.float32(10)).astype(np.int16))
    with pytest.raises(ecompass.InputError, match="unknown kind"):
        motion.simulate(tr, disturbances=[D("quake", 1.0, (0, 0, 0))])
    with pytest.raises(ecompass.InputError, match="vector"):
        motion.simulate(tr, disturbances=[D("linear", 1.0, (0, float("nan"), 0))])


def test_validation_reports_the_noise_implied_heading_figure():
    from ecompass.scenarios import default_suite
    from ecompass.validate import Thresholds, validate

    suite = [s for s in default_suite() if s.name.endswith("-tilt60-noisy")]
    assert len(suite) == 3  # android's too: its heading axis is x, its azimuth psi + 90
    report = validate(suite=suite, kinds=("ecompass",))
    for r in report.results:
        # measured (the project's eCompass) against the first-order figure: within 10 %
        assert 0.9 < r.metrics["heading_rms_ratio"] < 1.1, r.metrics
    tight = validate(
        suite=suite, kinds=("ecompass",), thresholds=Thresholds(max_heading_rms_ratio=0.5)
    )
    assert not tight.passed and all("heading_rms_ratio" in r.failures[0] for r in tight.results)


def test_heading_axis_of_each_frame():
    """budget.heading_axis against an independent TRIAD: NED's heading is the
    azimuth of body x, Windows 8's of y (-y upside down), Android's of x
    minus 90 deg; the elevation is the axis' up component."""
    from ecompass.budget import heading_axis

    c, sn = math.cos(math.radians(50)), math.sin(math.radians(50))
    for frame, g, b, north, east in (
        ("ned", [0, 0, 1.0], [c, 0, sn], 0, 1),  # NED: x north, y east, z down
        ("win8", [0, 0, -1.0], [0, c, -sn], 1, 0),  # ENU: x east, y north, z up
        ("android", [0, 0, 1.0], [0, c, -sn], 1, 0),
    ):  # ENU, acceleration-positive
        s = ecompass.simulate(frame, n=4000, seed=1, orientations="uniform")
        rot = _triad(s.accel_g.astype(float), s.mag_ut.astype(float) / 50, np.array(g), np.array(b))
        up_ref = np.array([0, 0, -1.0]) if frame == "ned" else np.array([0, 0, 1.0])
        elev, az = heading_axis(frame, s.accel_g, s.heading_deg)
        body = np.swapaxes(rot, -1, -2)  # columns: the body axes in the reference frame
        # each sample's (elevation, azimuth) is that of one signed body axis
        hit = np.zeros(len(s), bool)
        for axis in range(3):
            for sign in (1.0, -1.0):
                v = sign * body[:, :, axis]
                vaz = np.degrees(np.arctan2(v[:, east], v[:, north])) % 360
                ve = np.degrees(np.arcsin(np.clip(v @ up_ref, -1, 1)))
                hit |= (np.abs((vaz - az + 180) % 360 - 180) < 0.01) & (np.abs(ve - elev) < 0.01)
        keep = np.abs(elev) < 50  # azimuths well defined
        assert keep.mean() > 0.5 and hit[keep].all(), frame


def _mc_frame(frame, sa, sm, angles=None, n=20000, seed=2):
    """Measured heading RMS and the per-sample first-order figure's RMS."""
    from ecompass.budget import expected_per_sample_deg

    kw = dict(field_ut=45.0, inclination_deg=62.0, seed=seed)
    if angles is None:  # tilts up to about 60 deg, all headings
        truth = ecompass.simulate(frame, n=n, orientations="uniform", **kw)
        tilt = np.degrees(np.arccos(np.clip(abs(truth.accel_g[:, 2]), 0, 1)))
        sel = tilt < 60
        r, p, y = truth.roll_deg[sel], truth.pitch_deg[sel], truth.yaw_deg[sel]
    else:
        r, p, y = (np.full(n, a, np.float32) for a in angles)
    clean = ecompass.simulate(frame, roll_deg=r, pitch_deg=p, yaw_deg=y, **kw)
    noisy = ecompass.simulate(
        frame, roll_deg=r, pitch_deg=p, yaw_deg=y, accel_noise_g=sa, mag_noise_ut=sm, **kw
    )
    att = ecompass.attitude(frame, noisy.accel_g, noisy.mag_ut)
    err = (np.asarray(att.heading_deg, float) - clean.heading_deg + 180) % 360 - 180
    per = expected_per_sample_deg(
        frame, clean.accel_g, clean.heading_deg, sa, sm, field_ut=45.0, inclination_deg=62.0
    )
    return float(np.sqrt(np.mean(err**2))), float(np.sqrt(np.mean(per**2)))


@pytest.mark.parametrize(
    "frame, angles",
    [
        ("android", (35.0, 10.0, 270.0)),  # x 35 deg up, pointing north: tan(theta) adds
        ("android", (-35.0, 10.0, 270.0)),  # x 35 deg down: it subtracts
        ("android", (20.0, 150.0, 30.0)),  # upside down
        ("android", None),
        ("ned", (10.0, 35.0, 0.0)),
        ("ned", None),
        ("win8", (10.0, -35.0, 0.0)),
        ("win8", None),
    ],
)
def test_expected_per_sample_matches_monte_carlo_in_every_frame(frame, angles):
    got, expect = _mc_frame(frame, 0.003, 0.2, angles)
    assert abs(got / expect - 1) < 0.10, (got, expect)


def test_sensor_counts_follow_the_rule_in_c():
    """ecompass.sensors.counts (the core's ec_sensor_counts) against the rule
    written in NumPy: round(float32(v c)) ties to even, clamped, flagged."""
    from ecompass import sensors

    rng = np.random.default_rng(5)
    v = np.concatenate(
        [
            rng.normal(0, 2000, (3000, 3)),
            rng.integers(-8000, 8000, (1000, 3)) / 4 + 0.125,
            [[3276.7, -3276.8, 3276.75], [1e6, -1e6, 0.0]],
        ]
    ).astype(np.float32)
    got, sat = sensors.counts(v, 10.0)
    r = np.rint(v * np.float32(10.0))
    want = np.clip(r, -32768, 32767)
    assert np.array_equal(got, want.astype(np.int16))
    assert np.array_equal(sat, np.any(r != want, axis=1)) and sat.sum() > 10
    with pytest.raises(ecompass.InputError, match="counts_per_unit"):
        sensors.counts(v, 0.0)
