"""Error metrics of the seeds. Work in progress."""

__all__ = ["sse", "rmse", "max_error", "noise_std", "best_lag",
           "total_variation"]


def _todo(*args, **kwargs):
    raise NotImplementedError("homodiff.metrics: being written")


sse = rmse = max_error = noise_std = best_lag = total_variation = _todo
