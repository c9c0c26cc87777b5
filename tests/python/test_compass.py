"""The eCompass: round trips from the simulation, and cross-checks against
implementations no one here wrote (SciPy's align_vectors, x-io Fusion)."""

import json

import numpy as np
import pytest
from reference import rotation
from scipy.spatial.transform import Rotation
from vectors import wrap_diff

import ecompass
from ecompass import InputError

FRAMES = ["ned", "android", "win8"]


def geodesic_deg(a, b):
    """Rotation angle between matrices via the Frobenius distance
    |A - B| = 2 sqrt(2) sin(angle / 2), precise for small angles."""
    f = np.linalg.norm(np.asarray(a, np.float64) - np.asarray(b, np.float64), axis=(-2, -1))
    return np.degrees(2 * np.arcsin(np.minimum(f / (2 * np.sqrt(2)), 1.0)))


def singular_margin_deg(frame, roll, pitch):
    """Distance from gimbal lock (middle angle +-90) and, in Windows 8, from
    the roll branch cut at +-90."""
    middle = np.abs(np.asarray(roll if frame == "android" else pitch, np.float64))
    middle = np.where(middle > 90, 180 - middle, middle)
    margin = 90 - middle
    if frame == "win8":
        margin = np.minimum(margin, 90 - np.abs(roll))
    return margin


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("mode", ["euler", "uniform"])
def test_round_trip(frame, mode):
    v, w = (250, -80, 40), [[1.2, 0.05, 0], [0.05, 0.85, 0.03], [0, 0.03, 1.0]]
    sim = ecompass.simulate(
        frame, n=50000, seed=6, orientations=mode, inclination_deg=-58, hard_iron_ut=v, soft_iron=w
    )
    cal = {"hard_iron_ut": v, "inv_soft_iron": np.linalg.inv(w)}
    att = ecompass.attitude(frame, sim.accel_g, sim.mag_ut, calibration=cal)
    assert att.ok.all()
    truth = rotation(frame, sim.roll_deg, sim.pitch_deg, sim.yaw_deg)
    assert geodesic_deg(att.rotation, truth).max() <= 0.01
    assert (
        geodesic_deg(Rotation.from_quat(att.quaternion, scalar_first=True).as_matrix(), truth).max()
        <= 0.01
    )
    assert (att.quaternion[:, 0] >= 0).all()
    np.testing.assert_allclose(att.inclination_deg, -58, atol=0.01)
    np.testing.assert_allclose(att.field_ut, 50, rtol=2e-5)
    far = singular_margin_deg(frame, sim.roll_deg, sim.pitch_deg) > 1.0
    assert far.mean() > 0.9
    for name in ("roll_deg", "pitch_deg", "yaw_deg", "heading_deg"):
        err = wrap_diff(getattr(att, name)[far], getattr(sim, name)[far])
        assert err.max() <= 0.01, name


@pytest.mark.parametrize("frame", FRAMES)
def test_output_ranges(frame):
    sim = ecompass.simulate(frame, n=20000, seed=1, orientations="uniform")
    att = ecompass.attitude(frame, sim.accel_g, sim.mag_ut)
    roll_hi, pitch_hi = (180, 90) if frame == "ned" else (90, 180)
    assert (att.roll_deg >= -roll_hi).all() and (att.roll_deg <= roll_hi).all()
    assert (att.pitch_deg >= -pitch_hi).all() and (att.pitch_deg <= pitch_hi).all()
    if frame == "ned":
        assert (att.roll_deg < 180).all()
    else:
        assert (att.pitch_deg < 180).all()
    for name in ("yaw_deg", "heading_deg"):
        a = getattr(att, name)
        assert (a >= 0).all() and (a < 360).all()


@pytest.mark.parametrize("frame", FRAMES)
def test_agrees_with_scipy_align_vectors_on_noisy_data(frame):
    """align_vectors with an infinite weight on gravity is the same estimator
    (gravity exact, the field fixes the rest), written independently."""
    sim = ecompass.simulate(
        frame, n=300, seed=2, orientations="uniform", accel_noise_g=0.01, mag_noise_ut=0.5
    )
    att = ecompass.attitude(frame, sim.accel_g, sim.mag_ut)
    g_sign = -1.0 if frame == "win8" else 1.0
    down_earth = np.array([0, 0, g_sign])
    d = np.radians(50.0)
    b_earth = (
        np.array([np.cos(d), 0, np.sin(d)])
        if frame == "ned"
        else np.array([0, np.cos(d), -np.sin(d)])
    )
    worst = 0.0
    for i in range(len(sim)):
        rot, _ = Rotation.align_vectors(
            np.vstack([sim.accel_g[i], sim.mag_ut[i]]).astype(np.float64),
            np.vstack([down_earth, b_earth]),
            weights=[np.inf, 1.0],
        )
        worst = max(worst, geodesic_deg(att.rotation[i], rot.as_matrix()))
    assert worst <= 0.01


#: How Fusion's compass maps onto the note's frames (docs/ecompass.md):
#: Fusion expects specific force (-1 g on the down axis at rest in NED, +1 g
#: on up in ENU), and its ENU heading is a counter-clockwise yaw.
#: (Fusion convention name, accel sign, heading sign.)
FUSION_MAP = {
    "ned": ("CONVENTION_NED", -1.0, +1.0),
    "android": ("CONVENTION_ENU", +1.0, -1.0),
    "win8": ("CONVENTION_ENU", -1.0, -1.0),
}


@pytest.mark.parametrize("frame", FRAMES)
def test_agrees_with_x_io_fusion(frame):
    """Fusion's heading is the yaw of a ZYX (yaw, then y, then x) sequence.
    That is NED's and Android's sequence; Windows 8 turns about x before y
    (ZXY), so there the two yaws agree only without roll: test that set,
    noise-free (noise would add roll, most of all near gimbal lock)."""
    imufusion = pytest.importorskip("imufusion")  # only this test needs Fusion
    if frame == "win8":
        rng = np.random.default_rng(3)
        sim = ecompass.simulate(
            frame,
            roll_deg=np.zeros(2000),
            pitch_deg=rng.uniform(-180, 180, 2000),
            yaw_deg=rng.uniform(0, 360, 2000),
        )
    else:
        sim = ecompass.simulate(
            frame, n=2000, seed=3, orientations="uniform", accel_noise_g=0.005, mag_noise_ut=0.3
        )
    att = ecompass.attitude(frame, sim.accel_g, sim.mag_ut)
    convention_name, accel_sign, heading_sign = FUSION_MAP[frame]
    convention = getattr(imufusion, convention_name)
    fusion = np.array(
        [
            imufusion.compass(
                accel_sign * sim.accel_g[i].astype(np.float64),
                sim.mag_ut[i].astype(np.float64),
                convention,
            )
            for i in range(len(sim))
        ]
    )
    far = singular_margin_deg(frame, att.roll_deg, att.pitch_deg) > 1.0
    if frame == "win8":  # roll 0: away from gimbal lock (pitch +-90) only
        far = (
            90
            - np.abs(
                np.where(
                    np.abs(att.pitch_deg) > 90, 180 - np.abs(att.pitch_deg), np.abs(att.pitch_deg)
                )
            )
            > 1.0
        )
        # Table 1: rho = 360 - psi, and Fusion's ENU yaw is -psi there too.
    err = wrap_diff(att.heading_deg[far], np.mod(heading_sign * fusion[far], 360))
    assert far.sum() > 1500
    assert err.max() <= 0.01
    only, status = ecompass.heading(frame, sim.accel_g, sim.mag_ut)  # the heading-only call
    assert (status == 0).all()
    assert wrap_diff(only[far], np.mod(heading_sign * fusion[far], 360)).max() <= 0.01


#: SciPy Euler sequences of R^T (device -> earth, active) per frame, and the
#: order and signs that map them onto (yaw, middle, outer) = our angles.
SCIPY_EULER = {
    "ned": ("ZYX", ("yaw_deg", "pitch_deg", "roll_deg"), (1, 1, 1)),
    "android": ("ZYX", ("yaw_deg", "roll_deg", "pitch_deg"), (-1, -1, -1)),
    "win8": ("ZXY", ("yaw_deg", "pitch_deg", "roll_deg"), (1, 1, 1)),
}


@pytest.mark.parametrize("frame", FRAMES)
def test_euler_angles_agree_with_scipy(frame):
    """SciPy restricts the middle angle to [-90, 90]; so do NED and Android.
    Windows 8 restricts roll instead, so compare where |pitch| < 90."""
    sim = ecompass.simulate(frame, n=5000, seed=12, orientations="uniform")
    att = ecompass.attitude(frame, sim.accel_g, sim.mag_ut)
    seq, names, signs = SCIPY_EULER[frame]
    r_t = np.swapaxes(att.rotation.astype(np.float64), 1, 2)
    ref = Rotation.from_matrix(r_t).as_euler(seq, degrees=True)
    keep = singular_margin_deg(frame, att.roll_deg, att.pitch_deg) > 1.0
    if frame == "win8":
        keep &= np.abs(att.pitch_deg) < 89
    for k, name in enumerate(names):
        err = wrap_diff(getattr(att, name)[keep], signs[k] * ref[keep, k])
        assert err.max() <= 0.01, name


def test_degenerate_samples_get_status_and_nan_and_do_not_spoil_others():
    accel = np.array([[0, 0, 1], [0, 0, 0], [0, 0, 1], [0, 0, 1], [np.nan, 0, 1], [0, 0, 1]], float)
    mag = np.array(
        [[30, 0, 40], [30, 0, 40], [0, 0, 0], [0, 0, 45], [30, 0, 40], [30, 5, np.inf]], float
    )
    att = ecompass.attitude("ned", accel, mag)
    assert list(att.status_names) == [
        "ok",
        "free_fall",
        "no_field",
        "field_parallel",
        "nonfinite",
        "nonfinite",
    ]
    assert att.ok[0] and att.heading_deg[0] == 0
    bad = ~att.ok
    for name in ("roll_deg", "pitch_deg", "yaw_deg", "heading_deg", "inclination_deg", "field_ut"):
        assert np.isnan(getattr(att, name)[bad]).all(), name
    assert np.isnan(att.rotation[bad]).all() and np.isnan(att.quaternion[bad]).all()


@pytest.mark.parametrize("frame", FRAMES)
def test_heading_only_equals_the_full_solve(frame):
    sim = ecompass.simulate(frame, n=3000, seed=8, orientations="uniform", mag_noise_ut=0.3)
    cal = {
        "hard_iron_ut": [5.0, -3.0, 2.0],
        "inv_soft_iron": [[1.1, 0.02, 0], [0.02, 0.9, 0], [0, 0, 1]],
    }
    for c in (None, cal):
        att = ecompass.attitude(frame, sim.accel_g, sim.mag_ut, calibration=c)
        h, status = ecompass.heading(frame, sim.accel_g, sim.mag_ut, calibration=c)
        assert h.dtype == np.float32 and (status == att.status).all()
        assert wrap_diff(h, att.heading_deg).max() <= 1e-4
        assert ((h >= 0) & (h < 360)).all()
    accel = np.array([[0, 0, 1], [0, 0, 0], [0, 0, 1], [0, 0, 1], [np.nan, 0, 1], [0, 0, 1]], float)
    mag = np.array(
        [[30, 0, 40], [30, 0, 40], [0, 0, 0], [0, 0, 45], [30, 0, 40], [30, 5, np.inf]], float
    )
    h, status = ecompass.heading(frame, accel, mag)
    assert list(status) == list(ecompass.attitude(frame, accel, mag).status) == [0, 1, 2, 3, 4, 4]
    assert np.isfinite(h[0]) and np.isnan(h[1:]).all()
    h1, s1 = ecompass.heading(frame, accel[0], mag[0])
    assert np.ndim(h1) == 0 and s1 == 0 and h1 == h[0]


def test_single_sample_gives_scalars_and_counts_match_floats():
    sim = ecompass.simulate("win8", n=200, seed=4, orientations="uniform")
    one = ecompass.attitude("win8", sim.accel_g[0], sim.mag_ut[0])
    assert np.ndim(one.heading_deg) == 0 and one.rotation.shape == (3, 3)
    assert one.quaternion.shape == (4,)
    counts = ecompass.attitude(
        "win8", sim.accel_counts, sim.mag_counts, counts_per_g=4096, counts_per_ut=10
    )
    floats = ecompass.attitude("win8", sim.accel_counts / 4096.0, sim.mag_counts / 10.0)
    np.testing.assert_array_equal(counts.rotation, floats.rotation)
    # Quantisation to 0.1 uT and 1/4096 g leaves a small heading error.
    assert wrap_diff(counts.heading_deg, sim.heading_deg).max() < 0.5


def test_calibration_from_json_and_declination(tmp_path):
    v, w = np.array([40.0, -25.0, 60.0]), np.diag([1.3, 0.9, 1.1])
    sim = ecompass.simulate("ned", n=100, seed=5, hard_iron_ut=v, soft_iron=w)
    path = tmp_path / "cal.json"
    path.write_text(
        json.dumps(
            {"hard_iron_ut": v.tolist(), "inv_soft_iron": np.linalg.inv(w).tolist(), "model": 7}
        )
    )
    att = ecompass.attitude(
        "ned", sim.accel_g, sim.mag_ut, calibration=str(path), declination_deg=-12.5
    )
    assert wrap_diff(att.heading_deg, sim.heading_deg).max() < 0.01
    expect = np.mod(att.heading_deg.astype(np.float64) - 12.5, 360)
    assert wrap_diff(att.true_heading_deg, expect).max() < 1e-4
    assert (att.true_heading_deg < 360).all() and (att.true_heading_deg >= 0).all()
    raw = ecompass.attitude("ned", sim.accel_g, sim.mag_ut)
    assert wrap_diff(raw.heading_deg, sim.heading_deg).max() > 1.0  # calibration mattered


def test_tilt_only():
    sim = ecompass.simulate("android", roll_deg=[35, -10], pitch_deg=[-150, 20], yaw_deg=[10, 300])
    roll, pitch, status = ecompass.tilt("android", sim.accel_g)
    np.testing.assert_allclose(roll, [35, -10], atol=0.01)
    np.testing.assert_allclose(pitch, [-150, 20], atol=0.01)
    assert (status == 0).all()
    r, p, s = ecompass.tilt("android", [0, 0, 0])
    assert np.isnan(r) and np.isnan(p) and ecompass.STATUS_NAMES[s] == "free_fall"


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(frame="xyz", accel=[0, 0, 1], mag=[1, 0, 1]), "unknown frame"),
        (dict(frame="ned", accel=[0, 1], mag=[1, 0, 1]), "accel: expected shape"),
        (dict(frame="ned", accel=[[0, 0, 1]] * 2, mag=[[1, 0, 1]] * 3), "differ in shape"),
        (
            dict(
                frame="ned", accel=[0, 0, 1], mag=[1, 0, 1], calibration={"hard_iron_ut": [0, 0, 0]}
            ),
            "inv_soft_iron",
        ),
        (
            dict(
                frame="ned",
                accel=[0, 0, 1],
                mag=[1, 0, 1],
                calibration={"hard_iron_ut": [0, 0], "inv_soft_iron": np.eye(3)},
            ),
            "hard_iron_ut",
        ),
        (
            dict(
                frame="ned",
                accel=[0, 0, 1],
                mag=[1, 0, 1],
                calibration={"hard_iron_ut": [0, 0, 0], "inv_soft_iron": np.zeros((3, 3))},
            ),
            "singular",
        ),
        (
            dict(frame="ned", accel=[0, 0, 1], mag=[1, 0, 1], calibration="/nonexistent.json"),
            "no such file",
        ),
        (dict(frame="ned", accel=[0, 0, 1], mag=[1, 0, 1], declination_deg="east"), "declination"),
        (dict(frame="ned", accel=[0, 0, 1], mag=[1, 0, 1], counts_per_g=0), "counts"),
    ],
)
def test_bad_input(kwargs, fragment):
    frame = kwargs.pop("frame")
    with pytest.raises(InputError) as info:
        ecompass.attitude(frame, **kwargs)
    assert fragment in str(info.value)
