"""Gains shared by the API tests (test_api.py, test_out.py): every method
bounded on the test signals (CRAFT values of [S] eq. 16 scaled to
h = 1/1024 s; SIDES at alpha = 0.5 as in [P] Table I)."""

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
