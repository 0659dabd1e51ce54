"""The seeds' parameters of every method (methods.md, "Parameters used in
the seeds"), the same sets bench/c/bench_core.c times."""
from __future__ import annotations

METHODS = ("bd", "e2d", "implicit", "sides", "sidl", "sidp", "sidmp", "sihd1", "sihd2")
PROJECTOR_METHODS = ("sidp", "sidmp", "sihd1", "sihd2")  # read theta
THETA_TUNED = ("sidmp", "sihd1", "sihd2")  # theta is a parameter of the method
# (sidp is SIDMP with theta = 0, so its tuning keeps theta = 0)

# CRAFT ([S] eq. 16): SIHD-1/SIHD-2 on the cable robot, h = 1 ms.
CRAFT = {"lambda1": 2e4, "lambda2": 1e4, "alpha": 0.81, "theta": 0.9, "mu": 1.0}
# Pneumatic ([P] Table I), stage a / stage b of the cascade, h = 0.2 ms.
PNEU_A = {"lambda1": 1.5, "lambda2": 0.625, "alpha": 0.75, "mu": 1.0}
PNEU_B = {"lambda1": 1.5, "lambda2": 0.625, "alpha": 0.7, "mu": 1.0}
SIDES_AB = {"lambda1": 0.25, "lambda2": 0.025, "alpha": 0.5, "mu": 1.0}


def seed_stages(method: str) -> tuple[dict, dict]:
    """(stage a, stage b) of the cascade with the seed's parameters.

    E2D, SIDL, SIDP, SIDMP, SIDES: [P] Table I (SIDMP theta = 0.5).
    SIHD-1, SIHD-2: the CRAFT set of [S] eq. 16 for both stages ([M] gives
    no separate numbers for the second stage). The implicit scheme has no
    table in the seeds: it gets the CRAFT set (without theta, which it does
    not read). BD: no parameters.
    """
    if method == "bd":
        return {"method": "bd"}, {"method": "bd"}
    if method in ("sihd1", "sihd2"):
        s = {"method": method, **CRAFT}
        return dict(s), dict(s)
    if method == "implicit":
        s = {"method": method, **{k: v for k, v in CRAFT.items() if k != "theta"}}
        return dict(s), dict(s)
    if method == "sides":
        s = {"method": method, **SIDES_AB}
        return dict(s), dict(s)
    a = {"method": method, **PNEU_A}
    b = {"method": method, **PNEU_B}
    if method == "sidmp":
        a["theta"] = b["theta"] = 0.5
    if method == "sidp":
        a["theta"] = b["theta"] = 0.0
    return a, b


def seed_params(method: str) -> dict:
    """Keyword parameters of one (velocity) stage with the seed's values."""
    a, _ = seed_stages(method)
    return {k: v for k, v in a.items() if k != "method"}


def seed_h(method: str) -> float:
    """Sampling period of the seed bench the parameter set comes from."""
    return 1e-3 if method in ("bd", "implicit", "sihd1", "sihd2") else 2e-4
