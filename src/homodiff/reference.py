"""Reference (non-homogeneous) derivative estimators. Work in progress."""

__all__ = ["backward_difference", "diop_weights", "diop_derivative",
           "savgol_causal", "kalman_derivative", "KalmanResult"]


def _todo(*args, **kwargs):
    raise NotImplementedError("homodiff.reference: being written")


backward_difference = diop_weights = diop_derivative = _todo
savgol_causal = kalman_derivative = _todo


class KalmanResult:
    pass
