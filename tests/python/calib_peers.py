"""Independent float64 peers of the magnetic calibration, and the scenario
helpers that tests and ``bench/bench_calibrate.py`` share.

Nothing here calls ``ecompass.calibrate``: the peers are written from the
published formulas (cited at each one) with NumPy/SciPy only, so that they
can judge the project's own fit. The PyPI ``magcal`` package is imported
lazily, only by :func:`magcal_fit`.

Conventions (the note's eq. 25 and docs/references.md section 2):

    Bp = W R B_r + V                  (simulated raw reading, uT)
    Bc = W^-1 (Bp - V)                (calibrated reading, |Bc| = B)

Every fit returns ``(V, inv_soft_iron, B)``: V (3,) in uT, W^-1 (3, 3)
symmetric with det W^-1 = 1, and the field strength B in uT, so that
``|W^-1 (Bp - V)| ~ B``. A fit that cannot produce such a triple raises
``ValueError`` (the benchmark counts that as a failure).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

import ecompass

Fit = tuple[np.ndarray, np.ndarray, float]

COVERAGES = ("full", "cap90", "cap60", "cap30", "flat", "handheld", "vehicle")
#: Half-angle (deg) of the field-direction caps.
CAP_HALF_ANGLE_DEG = {"cap90": 90.0, "cap60": 60.0, "cap30": 30.0}
#: Largest tilt (deg) of the tilt-limited kinds: angle between gravity in the
#: device frame and gravity when the device lies flat (roll = pitch = 0).
TILT_MAX_DEG = {"handheld": 75.0, "vehicle": 15.0}


# --------------------------------------------------------------------------
# Small linear-algebra helpers
# --------------------------------------------------------------------------


def _sym_from6(p: np.ndarray) -> np.ndarray:
    """Symmetric 3x3 from (m11, m22, m33, m12, m13, m23)."""
    a, b, c, d, e, f = p
    return np.array([[a, d, e], [d, b, f], [e, f, c]], dtype=np.float64)


def _sym6(m: np.ndarray) -> np.ndarray:
    return np.array([m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]], dtype=np.float64)


def _sqrt_spd(m: np.ndarray) -> np.ndarray:
    """Symmetric (principal) square root of a symmetric positive-definite
    matrix, by its eigen-decomposition Q diag(l) Q^T -> Q diag(sqrt l) Q^T.
    Raises ValueError when ``m`` is not positive definite (no ellipsoid)."""
    m = 0.5 * (m + m.T)
    lam, q = np.linalg.eigh(m)
    if not (np.all(np.isfinite(lam)) and lam[0] > 0.0):
        raise ValueError(f"quadric is not an ellipsoid (eigenvalues {lam})")
    return (q * np.sqrt(lam)) @ q.T


def _normalise(m: np.ndarray) -> tuple[np.ndarray, float]:
    """Split a matrix M with |M (b - V)| = 1 on the ellipsoid into
    (W^-1, B) with det W^-1 = 1 and |W^-1 (b - V)| = B:
    W^-1 = M / det(M)^(1/3), B = 1 / det(M)^(1/3) (docs/references.md section 2:
    "normalised so that det W^-1 = 1; the scale goes into B")."""
    det = float(np.linalg.det(m))
    if not (np.isfinite(det) and det > 0.0):
        raise ValueError(f"ellipsoid matrix has det {det}")
    s = np.cbrt(det)
    return m / s, 1.0 / s


def _as_samples(mag_ut, minimum: int) -> np.ndarray:
    b = np.asarray(mag_ut, dtype=np.float64)
    if b.ndim != 2 or b.shape[1] != 3:
        raise ValueError(f"mag_ut must be (n, 3), got shape {b.shape}")
    if b.shape[0] < minimum:
        raise ValueError(f"need at least {minimum} samples, got {b.shape[0]}")
    if not np.all(np.isfinite(b)):
        raise ValueError("mag_ut must be finite")
    return b


# --------------------------------------------------------------------------
# Peer 0: the 4-element linear sphere fit (start value only)
# --------------------------------------------------------------------------


def sphere_fit(mag_ut) -> Fit:
    """Linear least-squares sphere: |Bp - V|^2 = B^2 is linear in
    (V, B^2 - |V|^2): Bp.Bp = 2 Bp.V + (B^2 - V.V) (NXP AN4246;
    docs/references.md section 2, 4 elements). Returns W^-1 = I."""
    b = _as_samples(mag_ut, 4)
    design = np.column_stack([2.0 * b, np.ones(len(b))])
    sol, *_ = np.linalg.lstsq(design, np.einsum("ij,ij->i", b, b), rcond=None)
    v = sol[:3]
    b2 = sol[3] + v @ v
    if not (np.isfinite(b2) and b2 > 0):
        raise ValueError("sphere fit gave a non-positive B^2")
    return v, np.eye(3), float(np.sqrt(b2))


# --------------------------------------------------------------------------
# Peer 1: the textbook algebraic ellipsoid fit ("right-hand side = 1")
# --------------------------------------------------------------------------


def textbook_ellipsoid_fit(mag_ut) -> Fit:
    """Unconstrained algebraic ellipsoid fit with the constant normalised to 1.

    Formulation: the general quadric without constant term,

        a x^2 + b y^2 + c z^2 + 2d xy + 2e xz + 2f yz + 2g x + 2h y + 2i z = 1,

    i.e. x^T A x + 2 g^T x = 1 with A symmetric, solved for its 9
    coefficients by ordinary least squares on the raw, uncentred data. This
    is the common textbook/tutorial form (the one of Y. Petrov's widely
    reused MATLAB ``ellipsoid_fit``, whose 9-parameter option fixes the
    right-hand side to 1; many magnetometer tutorials use the same). It is
    NOT the Li & Griffiths (2004) fit, which keeps the constant term and
    imposes the ellipsoid constraint 4J - I^2 = 1 through a generalised
    eigenproblem. Written here from the algebra below, not copied.

    Completing the square: with V = -A^-1 g,
        (x - V)^T A (x - V) = 1 + V^T A V =: k,
    so M = sqrtm(A / k) maps the ellipsoid onto the unit sphere (A / k must
    be positive definite; A itself is negative definite when the origin is
    outside the ellipsoid, and then k < 0 too); W^-1 and B
    follow by normalising det W^-1 = 1 (see :func:`_normalise`).

    Known weakness (kept on purpose: it is what the textbook form does):
    fixing the right-hand side to 1 assumes the constant term of the quadric
    is far from 0, i.e. that the origin is well inside or outside the
    ellipsoid. When |V| ~ B the ellipsoid passes through (near) the origin,
    the true coefficients diverge and the fit becomes ill-conditioned
    (docs/references.md section 3).
    """
    b = _as_samples(mag_ut, 9)
    x, y, z = b.T
    design = np.column_stack(
        [x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y, 2 * z]
    )
    p, *_ = np.linalg.lstsq(design, np.ones(len(b)), rcond=None)
    if not np.all(np.isfinite(p)):
        raise ValueError("textbook fit: non-finite coefficients")
    a = _sym_from6(p[:6])
    g = p[6:9]
    try:
        v = -np.linalg.solve(a, g)
    except np.linalg.LinAlgError as exc:
        raise ValueError(f"textbook fit: singular quadric ({exc})") from None
    k = 1.0 + v @ a @ v
    if not (np.isfinite(k) and k != 0.0):
        raise ValueError(f"textbook fit: k = {k} (degenerate quadric)")
    # A and k are both negative when the origin lies outside the ellipsoid
    # (|W^-1 V| > B, the usual case with hard iron): A / k is what must be
    # positive definite.
    winv, field = _normalise(_sqrt_spd(a / k))
    return v, winv, float(field)


# --------------------------------------------------------------------------
# Peer 2: geometric (orthogonal-in-the-calibrated-space) least squares
# --------------------------------------------------------------------------


def _geo_residuals(p: np.ndarray, b: np.ndarray) -> np.ndarray:
    ell = _sym_from6(p[:6])
    u = (b - p[6:9]) @ ell  # rows L (b_i - V), L symmetric
    return np.sqrt(np.einsum("ij,ij->i", u, u)) - 1.0


def _geo_jacobian(p: np.ndarray, b: np.ndarray) -> np.ndarray:
    """d r_i / d p for r_i = |L d_i| - 1, d_i = b_i - V, u_i = L d_i,
    n_i = u_i / |u_i|: dr/dL_jk = n_j d_k (both (j,k) and (k,j) for an
    off-diagonal parameter of the symmetric L), dr/dV = -L n."""
    ell = _sym_from6(p[:6])
    d = b - p[6:9]
    u = d @ ell
    nrm = np.sqrt(np.einsum("ij,ij->i", u, u))
    nrm = np.where(nrm > 0, nrm, 1.0)
    nh = u / nrm[:, None]
    jac = np.empty((len(b), 9))
    jac[:, 0] = nh[:, 0] * d[:, 0]
    jac[:, 1] = nh[:, 1] * d[:, 1]
    jac[:, 2] = nh[:, 2] * d[:, 2]
    jac[:, 3] = nh[:, 0] * d[:, 1] + nh[:, 1] * d[:, 0]
    jac[:, 4] = nh[:, 0] * d[:, 2] + nh[:, 2] * d[:, 0]
    jac[:, 5] = nh[:, 1] * d[:, 2] + nh[:, 2] * d[:, 1]
    jac[:, 6:9] = -nh @ ell
    return jac


def scipy_geometric_fit(mag_ut, x0=None, method: str = "lm") -> Fit:
    """Geometric ellipsoid fit with ``scipy.optimize.least_squares``.

    Minimises sum_i (|L (b_i - V)| - 1)^2 over L symmetric (6 parameters)
    and V (3): the radial distance of each calibrated sample from the unit
    sphere. This is the usual non-linear "geometric" calibration residual
    (the |T (h - b)| = 1 sensor-frame model of Vasconcelos, Elkaim,
    Silvestre, Oliveira and Cardeira, IEEE Trans. Aerosp. Electron. Syst.
    47(2), 2011; ArduPilot's CompassCalibrator minimises the same radial
    residual, radius - |S (m + OFS)|, in its own parametrisation).

    Start: ``x0`` if given (a (V, W^-1, B) triple or the 9-vector
    (L11, L22, L33, L12, L13, L23, Vx, Vy, Vz)), else the textbook fit,
    else (if that fails) the linear sphere fit. Method 'lm' (MINPACK) with
    the analytic Jacobian when N >= 9, else 'trf'. No bounds and no prior
    on B: on partial coverage this fit can collapse (large V, tiny W^-1,
    near-zero residual; docs/references.md section 3), which is the point of
    having it as a peer.

    L is sign-ambiguous (|L d| = ||L| d| for symmetric L = Q diag(l) Q^T,
    |L| = Q diag(|l|) Q^T), so the result is folded to |L| before the
    normalisation W^-1 = L / det(L)^(1/3), B = 1 / det(L)^(1/3), which keeps
    |W^-1 (b - V)| = B.
    """
    from scipy.optimize import least_squares

    b = _as_samples(mag_ut, 4)
    if x0 is None:
        try:
            v0, winv0, b0 = textbook_ellipsoid_fit(b)
        except (ValueError, np.linalg.LinAlgError):
            v0, winv0, b0 = sphere_fit(b)
        p0 = np.concatenate([_sym6(winv0 / b0), v0])
    elif isinstance(x0, (tuple, list)) and len(x0) == 3:
        v0, winv0, b0 = x0
        p0 = np.concatenate(
            [_sym6(np.asarray(winv0, np.float64) / float(b0)), np.asarray(v0, np.float64)]
        )
    else:
        p0 = np.asarray(x0, dtype=np.float64).reshape(9)
    if not np.all(np.isfinite(p0)):
        raise ValueError("geometric fit: non-finite start")
    meth = method if len(b) >= 9 else "trf"
    res = least_squares(
        _geo_residuals, p0, jac=_geo_jacobian, args=(b,), method=meth, x_scale="jac"
    )
    p = res.x
    if not np.all(np.isfinite(p)):
        raise ValueError("geometric fit: non-finite solution")
    lam, q = np.linalg.eigh(_sym_from6(p[:6]))
    lam = np.abs(lam)
    if not lam.min() > 1e-12 * lam.max():
        raise ValueError("geometric fit: degenerate L")
    winv, field = _normalise((q * lam) @ q.T)
    return p[6:9].copy(), winv, float(field)


# --------------------------------------------------------------------------
# Peer 2b: the companion software's 10-element eigen fit, any normalisation
# --------------------------------------------------------------------------


def eigen_fit10(mag_ut, centre, scale: float, cross_factor: float = 1.0) -> Fit:
    """The 10-element algebraic fit of docs/references.md section 2 for a
    given normalisation: the monomials x^2 y^2 z^2 xy xz yz (times
    ``cross_factor``) x y z 1 of p = (b - centre) / scale, the unit-norm
    right singular vector of the smallest singular value (the eigenvector of
    the scatter matrix's smallest eigenvalue), then the ellipsoid's centre
    and M = sqrtm(A / k), (p - c)^T A (p - c) = k, normalised to det 1.
    The answer depends on (centre, scale): that is the point."""
    b = _as_samples(mag_ut, 10)
    centre = np.asarray(centre, np.float64)
    p = (b - centre) / scale
    x, y, z = p.T
    d = np.column_stack(
        [
            x * x,
            y * y,
            z * z,
            cross_factor * x * y,
            cross_factor * x * z,
            cross_factor * y * z,
            x,
            y,
            z,
            np.ones(len(p)),
        ]
    )
    q = np.linalg.svd(d, full_matrices=False)[2][-1]
    a = _sym_from6(np.concatenate([q[:3], cross_factor * q[3:6] / 2]))
    g, h = q[6:9], q[9]
    if np.trace(a) < 0:  # the singular vector's sign is arbitrary
        a, g, h = -a, -g, -h
    try:
        c = np.linalg.solve(a, -g / 2)
    except np.linalg.LinAlgError as exc:
        raise ValueError(f"eigen fit: singular quadric ({exc})") from None
    k = c @ a @ c - h
    winv, field = _normalise(_sqrt_spd(a / k) / scale)
    return centre + scale * c, winv, float(field)


def companion_fit10(mag_ut) -> Fit:
    """The companion software's normalisation (NXP Sensor Fusion's
    10-element eigen fit): centred on the first sample, scaled by
    1 / DEFAULTB = 1 / 50 uT, cross monomials 2xy 2xz 2yz."""
    b = _as_samples(mag_ut, 10)
    return eigen_fit10(b, b[0], 50.0, 2.0)


# --------------------------------------------------------------------------
# Peer 3: the PyPI ``magcal`` 1.0.1 package
# --------------------------------------------------------------------------


def magcal_fit(mag_ut) -> Fit:
    """Adapter for PyPI ``magcal`` (1.0.1, ``magcal.core.MagnetometerCalibrator``).

    What the package does (read from its source, core.py): ``ellipsoid_fit``
    sets the centre to the data MEAN, fits the 6-term quadric
    x^T A x = 1 to the centred data by least squares (no linear terms, so
    the centre is never refined), and returns ``center`` and
    ``transform_matrix`` T = E diag(sqrt|l|) E^T from ``np.linalg.eig(A)``.
    Its ``apply_calibration`` computes  calibrated = T (raw - center),
    whose norm is ~1 (unit sphere, not uT).

    Mapping onto Bc = W^-1 (Bp - V), |Bc| = B:
        V    = center
        W^-1 = T / det(T)^(1/3)       (det 1)
        B    = 1 / det(T)^(1/3)
    so that W^-1 (Bp - V) = B * T (Bp - center).

    We call ``ellipsoid_fit`` directly: the package's ``calibrate()`` refuses
    fewer than 500 samples and prints a report, and the benchmark goes down
    to N = 10. The fit itself is the package's, unchanged.
    """
    from magcal.core import MagnetometerCalibrator  # lazy: pulls matplotlib, pyserial

    b = _as_samples(mag_ut, 6)
    cal = MagnetometerCalibrator()
    out = cal.ellipsoid_fit(b)
    t = np.asarray(out["transform_matrix"])
    if np.iscomplexobj(t):
        if np.max(np.abs(t.imag)) > 1e-9 * max(1.0, np.max(np.abs(t.real))):
            raise ValueError("magcal: complex transform matrix")
        t = t.real
    t = t.astype(np.float64)
    v = np.asarray(out["center"], dtype=np.float64).reshape(3)
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ValueError("magcal: non-finite result")
    winv, field = _normalise(t)
    return v, winv, float(field)


# --------------------------------------------------------------------------
# Scenarios on top of ecompass.simulate
# --------------------------------------------------------------------------


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**63))


def random_distortion(
    rng: np.random.Generator, v_max_ut: float, w_scale: float = 0.3, w_offdiag: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """A random hard iron V (uT) and symmetric soft iron W.

    V: direction uniform on the sphere (normalised Gaussian), |V| uniform in
    [0, v_max_ut] (so |V| ~ B occurs whenever v_max_ut >= B; not uniform in
    the ball). W: diagonal 1 + U(-w_scale, w_scale), off-diagonals
    U(-w_offdiag, w_offdiag), mirrored (symmetric: a rotational part is not
    observable, docs/references.md section 3); redrawn until positive definite.
    Both are rounded to float32, the simulator's precision, so the returned
    truth is exactly what ``ecompass.simulate`` applies.
    """
    d = rng.standard_normal(3)
    d /= np.linalg.norm(d)
    v = d * rng.uniform(0.0, v_max_ut)
    for _ in range(1000):
        w = np.diag(1.0 + rng.uniform(-w_scale, w_scale, 3))
        off = rng.uniform(-w_offdiag, w_offdiag, 3)
        w[0, 1] = w[1, 0] = off[0]
        w[0, 2] = w[2, 0] = off[1]
        w[1, 2] = w[2, 1] = off[2]
        w = w.astype(np.float32).astype(np.float64)
        if np.linalg.eigvalsh(w)[0] > 0.05:
            break
    else:
        raise ValueError("random_distortion: could not draw a positive-definite W")
    return v.astype(np.float32).astype(np.float64), w


def _unit_sim(frame: str, n: int, rng, inclination_deg: float):
    """Haar-uniform orientations with B = 1, V = 0, W = I: mag_ut is the
    noise-free body-frame field direction and accel_g the gravity reading."""
    return ecompass.simulate(
        frame,
        n=n,
        seed=_seed(rng),
        orientations="uniform",
        field_ut=1.0,
        inclination_deg=inclination_deg,
    )


def reference_axes(frame: str = "ned", inclination_deg: float = 50.0):
    """(field direction, gravity reading) in the device frame at
    roll = pitch = yaw = 0: the fixed axes of the caps and of the tilt."""
    s = ecompass.simulate(
        frame,
        roll_deg=0.0,
        pitch_deg=0.0,
        yaw_deg=0.0,
        field_ut=1.0,
        inclination_deg=inclination_deg,
    )
    f = s.mag_ut[0].astype(np.float64)
    g = s.accel_g[0].astype(np.float64)
    return f / np.linalg.norm(f), g / np.linalg.norm(g)


def _angle_deg(vecs: np.ndarray, axis: np.ndarray) -> np.ndarray:
    v = np.asarray(vecs, np.float64)
    c = (v @ axis) / np.linalg.norm(v, axis=1)
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def field_angle_deg(frame, roll, pitch, yaw, inclination_deg: float = 50.0, axis=None):
    """Angle (deg) between the noise-free body-frame field direction of each
    orientation and the cap axis (default: the field at the zero pose)."""
    if axis is None:
        axis = reference_axes(frame, inclination_deg)[0]
    s = ecompass.simulate(
        frame,
        roll_deg=roll,
        pitch_deg=pitch,
        yaw_deg=yaw,
        field_ut=1.0,
        inclination_deg=inclination_deg,
    )
    return _angle_deg(s.mag_ut, np.asarray(axis, np.float64))


def tilt_deg(frame, roll, pitch, yaw):
    """Tilt (deg): angle between the gravity reading and the flat one."""
    g0 = reference_axes(frame)[1]
    s = ecompass.simulate(frame, roll_deg=roll, pitch_deg=pitch, yaw_deg=yaw)
    return _angle_deg(s.accel_g, g0)


def _rejection(frame, n, rng, inclination_deg, accept_fraction, predicate):
    """First n Haar-uniform orientations whose simulation passes
    ``predicate(sim) -> bool mask``: Haar measure restricted to the set."""
    parts, have = [], 0
    while have < n:
        batch = int(np.ceil((n - have) / accept_fraction * 1.3)) + 32
        s = _unit_sim(frame, batch, rng, inclination_deg)
        m = predicate(s)
        parts.append(np.column_stack([s.roll_deg[m], s.pitch_deg[m], s.yaw_deg[m]]))
        have += int(m.sum())
    ang = np.concatenate(parts)[:n].astype(np.float64)
    return ang[:, 0].copy(), ang[:, 1].copy(), ang[:, 2].copy()


def orientations(
    kind: str,
    n: int,
    rng: np.random.Generator,
    frame: str = "ned",
    *,
    inclination_deg: float = 50.0,
    axis: Sequence[float] | None = None,
):
    """(roll, pitch, yaw) arrays (deg, float64 holding float32 values) of n
    orientations of the given kind, in ``frame``'s Euler convention.

    full      Haar-uniform (``ecompass.simulate(..., orientations='uniform')``).
    capXX     Haar-uniform restricted to orientations whose noise-free
              body-frame FIELD direction lies within XX deg (the cap's
              half-angle) of a fixed axis: cap90 = a hemisphere, cap60 = a
              quarter of the sphere's area ((1 - cos 60)/2), cap30 = 6.7 %.
              The axis defaults to the body-frame field direction at
              roll = pitch = yaw = 0 (flat, pointing north); the field
              direction is uniform over the cap, yaw/tilt follow.
              Rejection sampling on Haar draws.
    flat      roll = pitch = 0, yaw uniform in [0, 360): a yaw-only turn
              (the field directions trace one circle at the inclination).
    handheld  Haar-uniform restricted to tilt <= 75 deg (tilt: angle between
              gravity in the device and gravity when flat), any yaw: never
              upside down.
    vehicle   Haar-uniform restricted to tilt < 15 deg, any yaw.
    """
    kind = kind.lower()
    if n < 0:
        raise ValueError("n must be >= 0")
    if kind == "full":
        s = _unit_sim(frame, n, rng, inclination_deg)
        return (
            s.roll_deg.astype(np.float64),
            s.pitch_deg.astype(np.float64),
            s.yaw_deg.astype(np.float64),
        )
    if kind == "flat":
        yaw = rng.uniform(0.0, 360.0, n).astype(np.float32).astype(np.float64)
        return np.zeros(n), np.zeros(n), yaw
    if kind in CAP_HALF_ANGLE_DEG:
        half = CAP_HALF_ANGLE_DEG[kind]
        ax = (
            reference_axes(frame, inclination_deg)[0]
            if axis is None
            else np.asarray(axis, np.float64) / np.linalg.norm(axis)
        )
        frac = (1.0 - np.cos(np.radians(half))) / 2.0
        return _rejection(
            frame, n, rng, inclination_deg, frac, lambda s: _angle_deg(s.mag_ut, ax) <= half
        )
    if kind in TILT_MAX_DEG:
        tmax = TILT_MAX_DEG[kind]
        g0 = reference_axes(frame, inclination_deg)[1]
        frac = (1.0 - np.cos(np.radians(tmax))) / 2.0
        # handheld: tilt <= 75; vehicle: tilt < 15 (strict, as specified)
        if kind == "vehicle":
            pred = lambda s: _angle_deg(s.accel_g, g0) < tmax  # noqa: E731
        else:
            pred = lambda s: _angle_deg(s.accel_g, g0) <= tmax  # noqa: E731
        return _rejection(frame, n, rng, inclination_deg, frac, pred)
    raise ValueError(f"unknown orientation kind {kind!r}; expected one of {COVERAGES}")


@dataclass(frozen=True)
class Scenario:
    """One simulated calibration data set and its truth."""

    mag_ut: np.ndarray  # (n, 3) float64 (float32 values from the simulator)
    hard_iron_ut: np.ndarray  # V, (3,)
    soft_iron: np.ndarray  # W, (3, 3) symmetric
    field_ut: float
    inclination_deg: float
    frame: str
    kind: str
    accel_g: np.ndarray | None = None  # (n, 3) the accelerometer readings taken with them


def scenario(
    kind: str,
    n: int,
    rng: np.random.Generator,
    *,
    v_max_ut: float,
    noise_ut: float = 0.0,
    frame: str = "ned",
    field_ut: float = 50.0,
    inclination_deg: float = 50.0,
    w_scale: float = 0.3,
    w_offdiag: float = 0.1,
    accel_noise_g: float = 0.005,
) -> Scenario:
    """Draw a distortion, n orientations of ``kind`` and simulate Bp = W R B_r + V
    plus white noise (sigma ``noise_ut`` per axis)."""
    v, w = random_distortion(rng, v_max_ut, w_scale, w_offdiag)
    roll, pitch, yaw = orientations(kind, n, rng, frame, inclination_deg=inclination_deg)
    s = ecompass.simulate(
        frame,
        roll_deg=roll,
        pitch_deg=pitch,
        yaw_deg=yaw,
        seed=_seed(rng),
        field_ut=field_ut,
        inclination_deg=inclination_deg,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=noise_ut,
        accel_noise_g=accel_noise_g,
    )
    return Scenario(
        mag_ut=s.mag_ut.astype(np.float64),
        hard_iron_ut=v,
        soft_iron=w,
        field_ut=field_ut,
        inclination_deg=inclination_deg,
        frame=frame,
        kind=kind,
        accel_g=s.accel_g.astype(np.float64),
    )


# --------------------------------------------------------------------------
# Error measures
# --------------------------------------------------------------------------


def wrap_deg(d) -> np.ndarray:
    """|d| wrapped to [0, 180]."""
    d = np.abs(np.asarray(d, np.float64)) % 360.0
    return np.minimum(d, 360.0 - d)


def _away_from_gimbal_lock(frame: str, roll, pitch, margin_deg: float = 1.0) -> np.ndarray:
    """True where the middle Euler angle (NED / Windows 8 pitch, Android
    roll; docs/references.md section 1) is more than ``margin_deg`` from +-90."""
    mid = np.abs(np.asarray(roll if frame == "android" else pitch, np.float64))
    mid = np.where(mid > 90.0, 180.0 - mid, mid)
    return np.abs(mid - 90.0) > margin_deg


def heading_errors_deg(
    frame,
    v_true,
    w_true,
    v_est,
    winv_est,
    rng,
    n: int = 1000,
    field_ut: float = 50.0,
    inclination_deg: float = 50.0,
) -> np.ndarray:
    """Per-sample wrapped heading errors (deg) of an estimated calibration
    on n independent Haar orientations (noise-free, exact tilt), samples
    within 1 deg of gimbal lock removed. Samples the eCompass cannot solve
    with the estimated calibration (status != ok) count as 180 deg."""
    v_est = np.asarray(v_est, np.float64).reshape(3)
    winv_est = np.asarray(winv_est, np.float64).reshape(3, 3)
    s = ecompass.simulate(
        frame,
        n=n,
        seed=_seed(rng),
        orientations="uniform",
        field_ut=field_ut,
        inclination_deg=inclination_deg,
        hard_iron_ut=v_true,
        soft_iron=w_true,
    )
    keep = _away_from_gimbal_lock(frame, s.roll_deg, s.pitch_deg)
    if not (np.all(np.isfinite(v_est)) and np.all(np.isfinite(winv_est))):
        return np.full(int(keep.sum()), 180.0)
    bc = (s.mag_ut.astype(np.float64) - v_est) @ winv_est.T
    with np.errstate(over="ignore", invalid="ignore"):
        att = ecompass.attitude(frame, s.accel_g, bc.astype(np.float32))
    err = wrap_deg(att.heading_deg.astype(np.float64) - s.heading_deg)
    err = np.where((np.asarray(att.status) == 0) & np.isfinite(err), err, 180.0)
    return err[keep]


def heading_rms_deg(
    frame,
    V_true,
    W_true,
    V_est,
    Winv_est,
    rng,
    n: int = 1000,
    field_ut: float = 50.0,
    inclination_deg: float = 50.0,
) -> float:
    """RMS heading error (deg) of the estimated calibration (V_est, Winv_est)
    when the TRUE distortion is (V_true, W_true): see
    :func:`heading_errors_deg`. Compared with the simulation's own
    ``heading_deg`` (its convention, e.g. 360 - psi in Windows 8)."""
    e = heading_errors_deg(
        frame, V_true, W_true, V_est, Winv_est, rng, n, field_ut, inclination_deg
    )
    return float(np.sqrt(np.mean(e * e)))


def soft_iron_error(Winv_est, W_true) -> float:
    """|| P / det(P)^(1/3) - I ||_F with P = Winv_est W_true: 0 when the
    estimate inverts W up to scale; a rotation or shear shows up."""
    p = np.asarray(Winv_est, np.float64) @ np.asarray(W_true, np.float64)
    det = np.linalg.det(p)
    if not (np.isfinite(det) and det != 0.0):
        return float("inf")
    return float(np.linalg.norm(p / np.cbrt(det) - np.eye(3)))


def hard_iron_error(V_est, V_true) -> float:
    """|V_est - V_true| (uT)."""
    return float(np.linalg.norm(np.asarray(V_est, np.float64) - np.asarray(V_true, np.float64)))
