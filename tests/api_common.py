"""What the API tests (test_api.py, test_out.py) share: gains that keep
every method bounded on the test signals (CRAFT values of [S] eq. 16 scaled
to h = 1/1024 s; SIDES at alpha = 0.5 as in [P] Table I), the test signal,
bitwise equality."""

import numpy as np

H = 1.0 / 1024.0  # dyadic: h * k is exact, so t = h * k reproduces h exactly
GAINS = {
    "bd": {},
    "e2d": dict(lambda1=20.0, lambda2=100.0, alpha=0.75),
    "implicit": dict(lambda1=2e4, lambda2=1e4, alpha=0.81),
    "sides": dict(lambda1=50.0, lambda2=400.0, alpha=0.5),
    "sidl": dict(lambda1=1.5, lambda2=0.625, alpha=0.75),
    "sidp": dict(lambda1=2e4, lambda2=1e4, alpha=0.81),
    "sidmp": dict(lambda1=2e4, lambda2=1e4, alpha=0.81, theta=0.5),
    "sihd1": dict(lambda1=2e4, lambda2=1e4, alpha=0.81, theta=0.9),
    "sihd2": dict(lambda1=2e4, lambda2=1e4, alpha=0.81, theta=0.9),
}


def signal(n=600, channels=(), seed=0, nan_at=(), h=H):
    """A sine plus small noise, with optional NaN samples."""
    rng = np.random.default_rng(seed)
    t = h * np.arange(n)
    y = np.sin(2 * np.pi * 1.5 * t) + 1e-3 * rng.standard_normal(channels + (n,))
    for k in nan_at:
        y[..., k] = np.nan
    return y


def same(a, b):
    """Bitwise equality of float arrays (NaN equal NaN), dtype and shape included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
