"""Steady-state statistics of force histories."""

import numpy as np


def batch_means(values, n_batches=10):
    """Mean of a correlated series and its standard error by non-overlapping batch means.

    Parameters
    ----------
    values : (n,) or (n, k) float
        Samples, equally spaced in time, taken from the steady window only.
    n_batches : int
        Number of batches; each batch should be longer than the correlation time (with 10
        batches over half a plate length of travel each spans about 0.05 L).

    Returns
    -------
    mean : float or (k,) float
    stderr : float or (k,) float
        std(batch means, ddof=1) / sqrt(n_batches); ``nan`` when fewer than 2 batches fit.
    """
    values = np.asarray(values, dtype=float)
    n = values.shape[0]
    mean = values.mean(axis=0)
    nb = min(int(n_batches), n)
    if nb < 2:
        return mean, np.full_like(mean, np.nan)
    size = n // nb
    trimmed = values[n - nb * size:]  # drop the oldest samples so batches are equal
    bm = trimmed.reshape(nb, size, *values.shape[1:]).mean(axis=1)
    return mean, bm.std(axis=0, ddof=1) / np.sqrt(nb)
