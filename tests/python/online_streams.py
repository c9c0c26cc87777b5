"""Motion streams for the online engine's tests and bench/bench_online_latency.py:
smooth random turning at 50 Hz, simulated through ecompass.simulate."""

import numpy as np

import ecompass


def _turned(n, rng, rate_hz, sigma_dps, tau_s):
    """Angles turned (n, 3), deg: each rate an Ornstein-Uhlenbeck process."""
    dt = 1.0 / rate_hz
    a = np.exp(-dt / tau_s)
    rates = np.zeros((n, 3))
    w = rng.normal(0, sigma_dps, 3)
    for k in range(n):
        w = a * w + np.sqrt(1 - a * a) * rng.normal(0, sigma_dps, 3)
        rates[k] = w
    return np.cumsum(rates * dt, axis=0)


def random_walk(n, rng, rate_hz=50.0, sigma_dps=150.0, tau_s=0.5):
    """Smooth random motion at rate_hz: each Euler angle's rate is an
    Ornstein-Uhlenbeck process (RMS sigma_dps, correlation time tau_s), the
    sweeps of a user turning a device over by hand. NED ranges: roll wraps,
    pitch reflects at +-90."""
    ang = _turned(n, rng, rate_hz, sigma_dps, tau_s) + [
        rng.uniform(-180, 180),
        rng.uniform(-60, 60),
        rng.uniform(0, 360),
    ]
    roll, pitch, yaw = ang.T
    pitch = np.abs((pitch + 90) % 360 - 180) - 90  # reflect into [-90, 90]
    return (roll + 180) % 360 - 180, np.clip(pitch, -89.9, 89.9), yaw % 360


def stream(rng, n, v, w, noise=0.5):
    roll, pitch, yaw = random_walk(n, rng)
    return ecompass.simulate(
        "ned",
        roll_deg=roll,
        pitch_deg=pitch,
        yaw_deg=yaw,
        hard_iron_ut=v,
        soft_iron=w,
        mag_noise_ut=noise,
        seed=int(rng.integers(1 << 31)),
    ).mag_ut


def _reflect(x, lim):
    return np.abs((x + lim) % (4 * lim) - 2 * lim) - lim


def handheld_walk(n, rng, rate_hz=50.0, sigma_dps=60.0, tau_s=0.5, lim_deg=55.0):
    """A hand-held device turned about by a user who never turns it over:
    random_walk's motion with roll and pitch reflected into +-55 deg (tilt
    <= 71 deg), yaw free."""
    ang = _turned(n, rng, rate_hz, sigma_dps, tau_s) + [
        rng.uniform(-30, 30),
        rng.uniform(-30, 30),
        rng.uniform(0, 360),
    ]
    return _reflect(ang[:, 0], lim_deg), _reflect(ang[:, 1], lim_deg), ang[:, 2] % 360
