"""The sample selection of homodiff.metrics on a clock that does not start
at 0 (issue 17: the mutation check planted "skip counted from t = 0 instead
of t[0]" and no test failed, since every test's times started at 0).
Values computed by hand."""

import math

import numpy as np
import pytest

from homodiff import metrics

# Hand values are exact decimal fractions; a few sums and one sqrt: a few ulps.
EXACT_RTOL = 1e-14

T = 1000.0 + 0.5 * np.arange(4)       # 1000, 1000.5, 1001, 1001.5 s (exact)
EST = np.array([1.0, 2.0, 3.0, 4.0])
REF = np.array([1.0, 0.0, 3.0, 1.0])  # e = [0, 2, 0, 3], e^2 = [0, 4, 0, 9]


def test_skip_is_counted_from_the_first_sample_time():
    # skip 0.75 s from t[0] = 1000 s: keeps 1001, 1001.5: e^2 = [0, 9] -> 4.5
    assert metrics.sse(EST, REF, t=T, skip=0.75) == pytest.approx(4.5, rel=EXACT_RTOL)
    assert metrics.rmse(EST, REF, t=T, skip=0.75) == pytest.approx(math.sqrt(4.5), rel=EXACT_RTOL)
    assert metrics.max_error(EST, REF, t=T, skip=0.75) == 3.0
    # noise_std of [3, 4] about 3.5: 0.5; total variation |4 - 3| = 1
    assert metrics.noise_std(EST, t=T, skip=0.75) == pytest.approx(0.5, rel=EXACT_RTOL)
    assert metrics.total_variation(EST, t=T, skip=0.75) == 1.0


def test_window_is_on_the_given_clock():
    # [1000.5, 1001]: e^2 = [4, 0] -> 2
    assert metrics.sse(EST, REF, t=T, window=(1000.5, 1001.0)) == pytest.approx(2.0, rel=EXACT_RTOL)
    # window and skip together: [1000, 1001] and t >= 1000.25 -> 1000.5, 1001
    assert metrics.sse(EST, REF, t=T, window=(1000.0, 1001.0), skip=0.25) == pytest.approx(
        2.0, rel=EXACT_RTOL)
    with pytest.raises(ValueError, match="leave no samples"):
        metrics.sse(EST, REF, t=T, window=(0.0, 1.0))
